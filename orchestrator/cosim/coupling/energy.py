"""Interface energy of the bridge-vehicle contacts (docs/coupling.md): which connections, and the limit.

Per contact the compiled loop (``loop/native/cosim_energy.c``) sums the power ``Fz * w_dot`` each side saw
over the run: the bridge with its own force input (value + h * slope over the interval)
and its settled contact velocity ``contact[k].duz``; the vehicle with its settled
force output and the elastic contact velocity of the surface polynomial it was given
(``duz + h * dduz`` at the end of the interval: how both vehicle backends read
``uz, duz, dduz``, vehicle_fmu/native/fmi/vehicle_model.c), or, where the vehicle declares
``contact[k].duz_used`` (implicit contacts), that output after the step. The residual is
``|W_bridge - W_vehicle| / integral |P_bridge|``: small (falling with h) where the
coupling converges, of order one where the exchange itself creates energy. A contact
is the connection into a bridge input ``contact[k].Fz`` together with the connection of
that bridge's ``contact[k].duz`` back into the same FMU (and ``contact[k].dduz``, if
connected); a system without such pairs has no energy check.

May import: numpy and :mod:`orchestrator.cosim.system`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from orchestrator.cosim.system import Assembly

#: Default limit of the relative energy residual of any contact ([coupling] energy_limit); 0 turns it off.
ENERGY_LIMIT = 0.1
#: Time (s) a contact must have been loaded before its residual is checked during the run
#: ([coupling] energy_warmup_time); the end of a run checks every loaded contact whatever its time.
ENERGY_WARMUP_TIME = 0.1
_FZ = re.compile(r"^contact\[(\d+)\]\.Fz$")


@dataclass(frozen=True)
class EnergyCheck:
    """The settable limit of the interface energy residual (see the module docstring).

    Parameters
    ----------
    limit : float
        Largest accepted ``|W_bridge - W_vehicle| / integral |P_bridge|`` of any contact
        (>= 0; 0: not checked, still computed and reported).
    warmup_time : float
        Time in s a contact must have carried a load (the sum of the exchange intervals
        since it was first loaded) before it is checked during the run: its first steps on
        the deck have no history to extrapolate from and its sums are still small. A time,
        not a count of steps, so that a coarse step cannot outrun it; the end of every run
        checks every loaded contact again (:func:`final_failure`).
    error_limit : float
        Largest accepted local error estimate of an interval (``[coupling] error_limit``;
        0, the default: reported, not checked). The estimate: every connection's settled
        value against its extrapolation from the three before, relative to its largest
        magnitude so far; it is large where a contact lifts off or a force jumps, which
        is why it is not checked by default.
    """

    limit: float = ENERGY_LIMIT
    warmup_time: float = ENERGY_WARMUP_TIME
    error_limit: float = 0.0


def energy_contacts(assembly: Assembly) -> tuple[np.ndarray, tuple[str, ...]]:
    """The energy table ``[n][3]`` (fz, duz, dduz or -1 connection indices) and the contacts' names."""
    conns = assembly.connections
    by_source = {(c.source.instance, c.source.variable.name, c.target.instance): j for j, c in enumerate(conns)}
    rows, names = [], []
    for j, c in enumerate(conns):
        m = _FZ.match(c.target.variable.name)
        if m is None:
            continue
        bridge, vehicle, k = c.target.instance, c.source.instance, m.group(1)
        duz = by_source.get((bridge, f"contact[{k}].duz", vehicle))
        if duz is None:
            continue
        dduz = by_source.get((bridge, f"contact[{k}].dduz", vehicle), -1)
        rows.append((j, duz, dduz))
        names.append(f"{assembly.names[bridge]}.contact[{k}]")
    return np.asarray(rows, dtype=np.int32).reshape(-1, 3), tuple(names)


def vehicle_velocity_ports(assembly: Assembly, energy_conn: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Per contact whose vehicle declares ``contact[k].duz_used`` (the surface velocity its contact law
    used, the implicit contacts): (contact, vehicle instance, its value reference, and that of
    ``contact[k].work_error`` or -1). ``work_error`` is the work the contact force's variation within
    the interval did on the deck surface (bridge sign, J), which the held interval mean leaves out:
    added to the vehicle's work, it is what makes the residual of an implicit contact measurable."""
    out = []
    for e, (fz, _, _) in enumerate(energy_conn):
        src = assembly.connections[int(fz)].source
        m = re.match(r"^(.*)\.Fz$", src.variable.name)
        variables = assembly.infos[src.instance].variables
        var = variables.get(f"{m.group(1)}.duz_used") if m else None
        if var is not None and var.causality == "output" and var.type == "Real":
            work = variables.get(f"{m.group(1)}.work_error")
            ok = work is not None and work.causality == "output" and work.type == "Real"
            out.append((e, src.instance, var.value_reference, work.value_reference if ok else -1))
    return out


def energy_message(name: str, time: float, residual: float, limit: float, net: float, step: float) -> str:
    """The failure message: when, which contact, and what to change."""
    return (f"interface energy residual of {name} is {residual:.3g} (limit {limit:g}; the two sides' work differs "
            f"by {net:.4g} J): the coupling is not resolving this contact at exchange step {step:g} s, and the "
            "results are not to be trusted. Use a smaller [coupling] step (well below the contact's own period "
            "2 pi sqrt(m / k)), or a softer contact stiffness; raise [coupling] energy_limit (0 turns the check off) "
            "only if you know why the two sides' work differs")


def final_failure(names: tuple[str, ...], energy: np.ndarray, limit: float) -> tuple[int, float, float] | None:
    """The end-of-run check: the first contact whose final residual exceeds ``limit``, as
    (contact index, residual, work difference J); None when every loaded contact is within it
    (or the check is off, ``limit`` 0). ``energy`` is the loop's sums (contacts, 6)."""
    if not limit > 0.0:
        return None
    for e in range(len(names)):
        wb, wv, a = (float(x) for x in energy[e, :3])
        if a > 0.0 and not abs(wb - wv) / a <= limit:
            return e, abs(wb - wv) / a, wb - wv
    return None


#: The results.csv column of the total residual; per contact ``coupling.energy_residual[NAME]``.
TOTAL_COLUMN = "coupling.energy_residual"


#: The results.csv column of the largest local error estimate since the previous row.
ERROR_COLUMN = "coupling.error_estimate"


def energy_series(names: tuple[str, ...], rows: np.ndarray, errors: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The recorded residuals (``LoopBuffers.energy_rows[:rows]``) and error estimates as results.csv columns."""
    if not names:
        return {}
    out = {} if errors is None else {ERROR_COLUMN: errors.copy()}
    out.update({f"{TOTAL_COLUMN}[{n}]": rows[:, e].copy() for e, n in enumerate(names)})
    out[TOTAL_COLUMN] = rows[:, len(names)].copy()
    return out


def coupling_summary(names: tuple[str, ...], energy: np.ndarray, steps: int, h: float,
                     limit: float, error: tuple[float, float, int] = (0.0, 0.0, -1),
                     connections: tuple[str, ...] = ()) -> dict[str, object]:
    """summary.json's ``"coupling"``: the energy residual in total and per contact, the steps."""
    def rel(wb: float, wv: float, a: float) -> float | None:
        return float(abs(wb - wv) / a) if a > 0.0 else None

    sums = energy[:, :3].tolist()      # Python floats, the same values as float() of each (one call)
    per = {n: {"energy_residual_rel": rel(*sums[e]), "work_bridge_J": sums[e][0], "work_vehicle_J": sums[e][1],
               "work_abs_J": sums[e][2]} for e, n in enumerate(names)}
    total = rel(float(energy[:, 0].sum()), float(energy[:, 1].sum()), float(energy[:, 2].sum())) if names else None
    return {"energy_residual_rel": total, "energy_limit": limit, "contacts": per,
            "error_estimate_max": error[0] if error[2] >= 0 else (0.0 if steps >= 3 else None),
            "error_estimate_max_time": error[1] if error[2] >= 0 else None,
            "error_estimate_max_connection": connections[error[2]] if 0 <= error[2] < len(connections) else None,
            "steps": steps, "rejected_steps": 0,
            "min_step": h if steps else None, "max_step": h if steps else None}


__all__ = ["ENERGY_LIMIT", "ENERGY_WARMUP_TIME", "final_failure", "EnergyCheck", "TOTAL_COLUMN", "coupling_summary",
           "energy_contacts", "energy_message", "energy_series", "vehicle_velocity_ports"]
