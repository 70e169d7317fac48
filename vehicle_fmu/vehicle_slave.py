"""The vehicle FMU: a thin pythonfmu adapter over ``vehicle_kernels.stepping.runtime``.

Ports (docs/interface.md, "Ports of the vehicle FMU"): outputs ``contact[k].s/v/Fz`` (and ``.Fx`` with
horizontal forces), inputs ``contact[k].uz/duz/dduz``;
extra outputs: wheel loads, irregularity under each contact, lift-off flags, DOF
displacements (from the flat-road static equilibrium), velocities and
accelerations, suspension forces. Parameters ``speed``, ``start``,
``acceleration``, ``irregularity.seed``.

Outputs right after a step are at the step's end time with the surface that the
interval's inputs describe there (``uz + duz h + dduz h^2/2``); once the master sets
new inputs they describe the surface at the current time.
"""

import json
import os

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from fmu_ports import ArraySlave
from vehicle_kernels.irregularity.build import build_contact_profiles
from vehicle_kernels.model import VehicleModel
from vehicle_kernels.naming import CONTACT_INPUTS, contact_name, dof_port_names, suspension_port_names
from vehicle_kernels.stepping.implicit import BridgeResponse, surface_end
from vehicle_kernels.stepping.runtime import Motion, VehicleRuntime

DATA_FILE = "vehicle.json"


class VbiVehicle(ArraySlave, Fmi2Slave):
    author = "vbi-cosim"
    description = "vehicle for vehicle-bridge interaction"

    _state_attrs = ("x", "xd", "_time", "_tau", "_start_time")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_ports(self.resources)
        with open(os.path.join(self.resources, DATA_FILE), encoding="utf-8") as f:
            self.data = json.load(f)
        self.model = VehicleModel.from_json(json.dumps(self.data["model"]))
        nc = self.model.n_contacts
        pi = self.port_index

        def idx(names):
            return np.array([pi[n] for n in names], dtype=int)

        ks = range(1, nc + 1)
        self._in = {w: idx([contact_name(k, w) for k in ks]) for w in CONTACT_INPUTS}
        self._out = {w: idx([contact_name(k, w) for k in ks])
                     for w in ("s", "v", "a", "Fz", "wheel_load", "r", "lifted")}
        self._fx = idx([contact_name(k, "Fx") for k in ks]) if self.data.get("horizontal_forces") else None
        dof_ports = [dof_port_names(n) for n in self.model.dof_names]
        self._dof = idx([p[0] for p in dof_ports])
        self._dof_rate = idx([p[1] for p in dof_ports])
        self._dof_acc = idx([p[2] for p in dof_ports])
        self._susp = idx(suspension_port_names(self.model.suspension_names))
        self.implicit = bool(self.data.get("implicit_contacts"))
        if self.implicit:   # implicit contacts: the bridge's response over the interval in, the velocity used out
            self._in_end = {w: idx([contact_name(k, w) for k in ks]) for w in ("uz_end", "duz_end")}
            self._in_mat = {w: np.array([[pi[contact_name(k, f"{w}[{l}]")] for l in ks] for k in ks], dtype=int)
                            for w in ("C", "C0", "Cv", "Cv0")}
            self._out_used = idx([contact_name(k, "duz_used") for k in ks])
            self._out_work = idx([contact_name(k, "work_error") for k in ks])
            self._state_attrs = self._state_attrs + ("F_held", "dF_guess", "end_surface", "_after_step", "work_error")
        self._start_time = 0.0
        self._seed_built = None
        self._in_init = False
        self._configure()

    # --- set-up -------------------------------------------------------------------
    def _param(self, name):
        return float(self.values[self.port_index[name]])

    def _configure(self):
        """(Re)build the runtime from the parameters and start from static equilibrium."""
        seed = int(self._param("irregularity.seed"))
        if seed != self._seed_built:
            self.profile = build_contact_profiles(self.data["irregularity"], seed, self.data["patch_length"],
                                                  self.data["contact_paths"], self.data["irregularity_tracks"])
            self._seed_built = seed
        motion = Motion(self._param("speed"), self._param("start"), self._param("acceleration"))
        rt = getattr(self, "runtime", None)
        if rt is None or rt.motion != motion or rt.profile is not self.profile:
            rt = VehicleRuntime(self.model, self.profile, motion, self.data["max_substep"],
                                self.data["profile_frequency"])
        self.runtime: VehicleRuntime = rt
        self.x, self.xd = self.runtime.initial_state(self.values[self._in["uz"]])
        self._time = 0.0
        self._tau = 0.0
        if self.implicit:           # the force the bridge is given before the first step: the static one
            v = self.values
            o = self.runtime.outputs(self.x, self.xd, 0.0, 0.0,
                                     v[self._in["uz"]], v[self._in["duz"]], v[self._in["dduz"]])
            self.F_held = np.array(o["load"], dtype=float)
            self.dF_guess = np.zeros(self.model.n_contacts)
            self.end_surface = np.zeros((3, self.model.n_contacts))
            self.work_error = np.zeros(self.model.n_contacts)
            self._after_step = 0.0
        self._dirty = True

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._start_time = float(start_time)

    def enter_initialization_mode(self):
        self._in_init = True

    def exit_initialization_mode(self):
        self._in_init = False
        self._configure()

    # --- ports --------------------------------------------------------------------
    def set_real(self, vrs, values):
        super().set_real(vrs, values)
        self._tau = 0.0
        if self.implicit:
            self._after_step = 0.0

    def _compute_outputs(self):
        if self._in_init:  # parameters and uz may have changed: the start state follows them
            self._configure()
        v = self.values
        if self.implicit and self._after_step:  # the deck's end state of the step just done
            e = self.end_surface
            o = self.runtime.outputs(self.x, self.xd, self._time, 0.0, e[0], e[1], e[2])
        else:
            o = self.runtime.outputs(self.x, self.xd, self._time, self._tau,
                                     v[self._in["uz"]], v[self._in["duz"]], v[self._in["dduz"]])
        v[self._out["s"]] = o["s"]
        v[self._out["v"]] = o["v"]
        v[self._out["a"]] = o["a"]
        v[self._out["Fz"]] = -self.F_held if self.implicit else -o["load"]
        if self.implicit:
            v[self._out_used] = self.end_surface[1] if self._after_step else v[self._in["duz"]]
            v[self._out_work] = self.work_error
        v[self._out["wheel_load"]] = o["load"]
        v[self._out["r"]] = o["r"]
        v[self._out["lifted"]] = o["load"] == 0.0
        v[self._dof] = o["dof"]
        v[self._dof_rate] = o["dof_rate"]
        v[self._dof_acc] = o["dof_acc"]
        v[self._susp] = o["suspension"]
        if self._fx is not None:
            v[self._fx] = o["Fx"]

    def do_step(self, current_time, step_size):
        t = current_time - self._start_time
        if abs(t - self._time) > 1e-9 * max(1.0, abs(t)):
            self.log(f"do_step at t = {current_time!r} s, but the vehicle state is at "
                     f"t = {self._time + self._start_time!r} s", status=Fmi2Status.error)
            return False
        v = self.values
        if self.implicit:
            return self._step_implicit(current_time, step_size)
        x, xd = self.runtime.step(self.x, self.xd, self._time, step_size,
                                  v[self._in["uz"]], v[self._in["duz"]], v[self._in["dduz"]])
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(xd))):
            self.log(f"vehicle state is not finite after the step from t = {current_time!r} s "
                     f"(h = {step_size!r} s)", status=Fmi2Status.error)
            return False
        self.x, self.xd = x, xd
        self._time = t + step_size
        self._tau = step_size
        self._dirty = True
        return True

    def _step_implicit(self, current_time, step_size):
        v = self.values
        m = {w: v[i] for w, i in self._in_mat.items()}
        resp = BridgeResponse(v[self._in["uz"]], v[self._in["duz"]], v[self._in_end["uz_end"]],
                              v[self._in_end["duz_end"]], m["C"] + m["C0"], m["Cv"] + m["Cv0"])
        x, xd, dF, iterations, work_error = self.runtime.step_implicit(self.x, self.xd, self._time, step_size,
                                                                       resp, self.F_held, self.dF_guess)
        if iterations < 0 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(xd)) and np.all(np.isfinite(dF))):
            self.log(f"implicit contacts: no contact force found for the step from t = {current_time!r} s "
                     f"(h = {step_size!r} s) after the Newton iterations: expected a shorter step",
                     status=Fmi2Status.error)
            return False
        self.x, self.xd = x, xd
        self.F_held = self.F_held + dF
        self.dF_guess = dF
        self.work_error = np.asarray(work_error, dtype=float)
        self.end_surface = np.array(surface_end(resp, step_size, -dF))
        self._after_step = 1.0
        self._time = current_time - self._start_time + step_size
        self._tau = 0.0
        self._dirty = True
        return True
