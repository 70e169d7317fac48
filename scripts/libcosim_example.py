"""Worked example: couple the vbi-cosim vehicle and bridge FMUs in libcosim (libcosimpy).

    python scripts/libcosim_example.py VbiBridge.fmu VbiVehicle.fmu [--step 1e-3] [--stop 1.0] [--csv out.csv]

Needs only ``pip install libcosimpy numpy`` (not vbi-cosim). Connects, for every
contact k, vehicle ``contact[k].s, .v, .Fz`` to the bridge inputs of the same name
and bridge ``contact[k].uz, .duz, .dduz`` back to the vehicle, runs libcosim's
fixed-step algorithm, and prints the extreme of each bridge monitor. The bridge's
``contact[k].dFz`` stays unconnected at its start value 0: a zero-order hold of the
force over each step (see docs/fmu_guide.md).

libcosim's fixed-step algorithm is a Jacobi scheme: all FMUs step from t_n to
t_n + h on the inputs they received at t_n, then every connection copies the outputs
(read right after the step) to the inputs. Before the first step it copies once.
"""

from __future__ import annotations

import argparse
import re
import sys

import numpy as np


def run_coupled(bridge_fmu: str, vehicle_fmu: str, step: float, stop: float) -> dict:
    """Run the coupled system in libcosim.

    Returns {"time": array of t_1 .. t_N (s), "<instance>.<variable>": array, ...} for every
    bridge monitor output and every vehicle contact force, read after each step.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    step_ns = int(round(step * 1e9))               # libcosim counts time in nanoseconds
    execution = CosimExecution.from_step_size(step_size=step_ns)
    bridge = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(bridge_fmu), instance_name="bridge"))
    vehicle = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(vehicle_fmu), instance_name="vehicle"))
    vb = {v.name.decode(): v.reference for v in execution.slave_variables(bridge)}
    vv = {v.name.decode(): v.reference for v in execution.slave_variables(vehicle)}

    n_contacts = len([n for n in vb if re.fullmatch(r"contact\[\d+\]\.s", n)])
    for k in range(1, n_contacts + 1):
        for port in ("s", "v", "Fz"):                 # vehicle -> bridge
            name = f"contact[{k}].{port}"
            if execution.connect_real_variables(vehicle, vv[name], bridge, vb[name]) != 0:
                raise RuntimeError(f"libcosim refused the connection vehicle.{name} -> bridge.{name}")
        for port in ("uz", "duz", "dduz"):            # bridge -> vehicle
            name = f"contact[{k}].{port}"
            if execution.connect_real_variables(bridge, vb[name], vehicle, vv[name]) != 0:
                raise RuntimeError(f"libcosim refused the connection bridge.{name} -> vehicle.{name}")

    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    monitors = [n for n in vb if n.startswith("monitor.")]
    forces = [f"contact[{k}].Fz" for k in range(1, n_contacts + 1)]
    n_steps = int(round(stop / step))
    out = {"time": step * np.arange(1, n_steps + 1)}
    rows_b = np.empty((n_steps, len(monitors)))
    rows_v = np.empty((n_steps, len(forces)))
    for n in range(n_steps):
        if not execution.step():
            raise RuntimeError(f"libcosim step failed at t = {n * step} s: {execution.status()}")
        rows_b[n] = observer.last_real_values(bridge, [vb[m] for m in monitors])
        rows_v[n] = observer.last_real_values(vehicle, [vv[f] for f in forces])
    out.update({f"bridge.{m}": rows_b[:, i] for i, m in enumerate(monitors)})
    out.update({f"vehicle.{f}": rows_v[:, i] for i, f in enumerate(forces)})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Couple the vbi-cosim vehicle and bridge FMUs in libcosim.")
    parser.add_argument("bridge_fmu")
    parser.add_argument("vehicle_fmu")
    parser.add_argument("--step", type=float, default=1e-3, help="exchange step, s (default 1e-3)")
    parser.add_argument("--stop", type=float, default=1.0, help="stop time, s (default 1.0)")
    parser.add_argument("--csv", help="write the histories to this CSV file")
    args = parser.parse_args(argv)
    res = run_coupled(args.bridge_fmu, args.vehicle_fmu, args.step, args.stop)
    for name, values in res.items():
        if name.startswith("bridge.monitor.") and name.endswith(".uz"):
            i = int(np.argmin(values))
            print(f"{name}: min {values[i]:.6g} m at t = {res['time'][i]:.4f} s")
    if args.csv:
        names = list(res)
        np.savetxt(args.csv, np.column_stack([res[n] for n in names]), delimiter=",",
                   header=",".join(names), comments="", fmt="%.17g")
    return 0


if __name__ == "__main__":
    sys.exit(main())
