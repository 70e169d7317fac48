"""The bridge FMU's contact compliance over the next interval (stiff contacts: docs/interface.md,
"Contact compliance of the bridge").

Build option ``compliance = True`` of :func:`bridge_fmu.build.build_bridge_fmu` (modal
route, both backends; not a ``[bridge]`` key: the orchestrator asks for it when
``[coupling] contacts = "implicit"``). It appends to the port table, after every other
variable (so the value references of a bridge without it are unchanged):

* the parameter ``compliance_step`` (s, fixed, start 0: no compliance computed, the
  outputs stay 0), the interval length H the compliance is for;
* the outputs ``contact[k].C[l]`` (m/N) for k, l = 1 .. n_contacts, row-major: k (the
  deflected contact) outer, l (the loaded contact) inner, so ``contact[k].C[l]`` is at
  value reference ``first + (k - 1) n + (l - 1)``;
* the free end values ``contact[k].uz_end`` (m), k = 1 .. n, then ``contact[k].duz_end``
  (m/s), k = 1 .. n, then the velocity compliance ``contact[k].Cv[l]`` (m/(N.s)), then the
  start-value compliances ``contact[k].C0[l]`` (m/N) and ``contact[k].Cv0[l]`` (m/(N.s)), each
  row-major like C (:func:`end_ports`).

``C_kl = d uz_k(t + H) / d Fz_l(t + H)``: the derivative of the bridge's own step map
over the next interval of length H, for ``Fz_l`` linear over [t, t + H] from its value
at t (held) to its end value, every other input held, at the positions the bridge will
use at t + H, ``s' = s + v H + a H^2 / 2`` (s where the outputs are evaluated: the s
inputs, or after a step the predicted positions until s is set). With the exact modal
step ``q(t + H) = ... + c1q p1``, ``p1 = Phi(s')^T Fz(t + H)`` and ``uz_k = Phi(s'_k) q``:

    C = Phi(s') diag(c1q(H)) Phi(s')^T

(uz up, Fz on the bridge up: C is symmetric positive semi-definite; a contact off the
deck at s' has a zero row and column).

The free end values are the same step with every force held at the value the modes
follow (``f_eval``: ``Fz + dFz h`` of the last step, before the first step the Fz set;
Fx likewise): ``q_H, q'_H`` from ``p0 = Phi(s)^T f_eval``, ``p1 = Phi(s')^T f_eval``, then
``uz_end = Phi(s') q_H`` and ``duz_end = Phi(s') q'_H + v' Phi'(s') q_H`` with
``v' = v + a H``; and ``Cv = d duz(t + H) / d Fz(t + H)`` for the ramp of C:

    Cv_kl = Phi_k(s') diag(c1v) Phi_l(s')^T + v'_k Phi'_k(s') diag(c1q) Phi_l(s')^T

and for the force at the START of the ramp (its end held), with the loaded contact l at s:

    C0_kl  = Phi_k(s') diag(c0q) Phi_l(s)^T
    Cv0_kl = Phi_k(s') diag(c0v) Phi_l(s)^T + v'_k Phi'_k(s') diag(c0q) Phi_l(s)^T

So a step of length H from the start force ``f_eval + dF0`` to the end force ``f_eval + dF``
gives, once the master has set ``v = v + a H``, exactly ``uz = uz_end + C0 dF0 + C dF`` and
``duz = duz_end + Cv0 dF0 + Cv dF`` (a held force: C0 + C, Cv0 + Cv). The vehicle uses them
to solve its contacts implicitly (docs/coupling.md, docs/interface.md).
"""

from __future__ import annotations

from collections.abc import Sequence

from vbi_common.errors import Problem, ScenarioError
from vbi_common.fmu_ports import Port

#: The parameter's name.
COMPLIANCE_STEP = "compliance_step"
#: The unit of ``contact[k].Cv[l]``.
VELOCITY_COMPLIANCE_UNIT = "m/(N.s)"


def compliance_name(k: int, l: int) -> str:  # noqa: E741
    """The output ``contact[k].C[l]`` (1-based contacts)."""
    return f"contact[{k}].C[{l}]"


def uz_end_name(k: int) -> str:
    """The output ``contact[k].uz_end`` (1-based)."""
    return f"contact[{k}].uz_end"


def duz_end_name(k: int) -> str:
    """The output ``contact[k].duz_end`` (1-based)."""
    return f"contact[{k}].duz_end"


def velocity_compliance_name(k: int, l: int) -> str:  # noqa: E741
    """The output ``contact[k].Cv[l]`` (1-based contacts)."""
    return f"contact[{k}].Cv[{l}]"


def start_compliance_name(k: int, l: int) -> str:  # noqa: E741
    """The output ``contact[k].C0[l]`` (1-based contacts): d uz_k(t + H) / d Fz_l(t)."""
    return f"contact[{k}].C0[{l}]"


def start_velocity_compliance_name(k: int, l: int) -> str:  # noqa: E741
    """The output ``contact[k].Cv0[l]`` (1-based contacts): d duz_k(t + H) / d Fz_l(t)."""
    return f"contact[{k}].Cv0[{l}]"


def compliance_ports(contact_paths: Sequence[int], route: str = "modal", source=None) -> list[Port]:
    """The ports the option adds (appended after :func:`bridge_fmu.ports.bridge_ports`).

    Raises
    ------
    ScenarioError
        ``route`` is not ``modal`` (the full-order and OpenSees routes have no closed-form
        step map to differentiate).
    """
    if route != "modal":
        raise ScenarioError(Problem("bridge.route", f"the contact compliance (coupling.contacts = \"implicit\") "
                                    f"needs route = \"modal\"; got route = {route!r}"), source)
    n = len(contact_paths)
    ports = [Port(COMPLIANCE_STEP, "parameter", "s", "interval length H of the contact compliance outputs "
                  "contact[k].C[l] (0: not computed, they stay 0)", variability="fixed", start=0.0)]
    for k in range(1, n + 1):
        for l in range(1, n + 1):  # noqa: E741
            deps = tuple(f"contact[{c}].{q}" for c in sorted({k, l}) for q in ("s", "v", "a"))
            ports.append(Port(compliance_name(k, l), "output", "m/N",
                              f"d contact[{k}].uz(t+H) / d contact[{l}].Fz(t+H) over the next interval "
                              f"H = compliance_step (Fz ramped from its value at t)", depends_on=deps))
    return ports + end_ports(n)


def end_ports(n: int) -> list[Port]:
    """The free end values and the other compliances (appended after the C outputs):
    ``contact[k].uz_end`` (k = 1 .. n), ``contact[k].duz_end`` (k = 1 .. n), then row-major
    ``contact[k].Cv[l]``, ``contact[k].C0[l]``, ``contact[k].Cv0[l]``. The free step loads every
    contact at s and s' with the forces the modes follow, so uz_end and duz_end depend on every
    contact's s, v, a (before the first step also on the Fz inputs, as dduz)."""
    motion = tuple(f"contact[{c}].{q}" for c in range(1, n + 1) for q in ("s", "v", "a"))
    forces = tuple(f"contact[{c}].Fz" for c in range(1, n + 1))
    ports = [Port(uz_end_name(k), "output", "m", f"contact[{k}].uz at t+H (H = compliance_step) after a step with "
                  f"every force held, at s + v H + a H^2/2", depends_on=motion, initial_depends_on=motion + forces)
             for k in range(1, n + 1)]
    ports += [Port(duz_end_name(k), "output", "m/s", f"total time derivative of contact[{k}].uz at t+H after the "
                   f"held-force step (speed v + a H)", depends_on=motion, initial_depends_on=motion + forces)
              for k in range(1, n + 1)]
    pairs = [(k, l) for k in range(1, n + 1) for l in range(1, n + 1)]  # noqa: E741
    for k, l in pairs:  # noqa: E741
        deps = tuple(f"contact[{c}].{q}" for c in sorted({k, l}) for q in ("s", "v", "a"))
        ports.append(Port(velocity_compliance_name(k, l), "output", VELOCITY_COMPLIANCE_UNIT,
                          f"d contact[{k}].duz(t+H) / d contact[{l}].Fz(t+H) over the next interval "
                          f"H = compliance_step (Fz ramped from its value at t)", depends_on=deps))
    for name, unit, what in ((start_compliance_name, "m/N", "uz"),
                             (start_velocity_compliance_name, VELOCITY_COMPLIANCE_UNIT, "duz")):
        for k, l in pairs:  # noqa: E741
            deps = tuple(dict.fromkeys((f"contact[{k}].s", f"contact[{k}].v", f"contact[{k}].a", f"contact[{l}].s")))
            ports.append(Port(name(k, l), "output", unit,
                              f"d contact[{k}].{what}(t+H) / d contact[{l}].Fz(t) over the next interval "
                              f"H = compliance_step (the ramp's start value, its end held)", depends_on=deps))
    return ports
