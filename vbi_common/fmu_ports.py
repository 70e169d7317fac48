"""Port tables and a numpy-backed pythonfmu slave base (runs inside our FMUs).

This module is copied into every FMU we build, next to the slave script, so it may
import only the standard library, numpy and pythonfmu.

A port table is the single source of truth for an FMU's variables: the builder writes
it to ``resources/ports.json``, the slave registers exactly those variables in that
order (so value reference = position), and the packager adds units, descriptions and
``ModelStructure`` dependencies to ``modelDescription.xml`` from the same table.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

PORTS_FILE = "ports.json"


@dataclass(frozen=True)
class Port:
    """One FMI 2.0 scalar variable.

    Parameters
    ----------
    name : str
        Structured FMI name, e.g. ``contact[1].uz``.
    causality : str
        ``input``, ``output``, ``parameter`` or ``local``.
    unit : str
        SI unit symbol (``m``, ``m/s``, ``N``, ``1`` for dimensionless).
    description : str
        One line for tool users.
    type : str
        ``Real``, ``Integer`` or ``Boolean``.
    variability : str
        ``continuous``, ``discrete``, ``fixed`` or ``tunable``.
    start : float, optional
        Start value (required for inputs and parameters).
    depends_on : tuple of str
        For outputs: the inputs they depend on directly (direct feedthrough).
    initial_depends_on : tuple of str, optional
        For outputs: what they depend on before the first step (``InitialUnknowns``),
        when that differs from ``depends_on``.
    """

    name: str
    causality: str
    unit: str = "1"
    description: str = ""
    type: str = "Real"
    variability: str = "continuous"
    start: float | None = None
    depends_on: tuple = field(default_factory=tuple)
    initial_depends_on: tuple | None = None

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["depends_on"] = list(self.depends_on)
        if self.initial_depends_on is not None:
            d["initial_depends_on"] = list(self.initial_depends_on)
        return d

    @staticmethod
    def from_dict(d: dict[str, Any]) -> Port:
        d = dict(d)
        d["depends_on"] = tuple(d.get("depends_on", ()))
        if d.get("initial_depends_on") is not None:
            d["initial_depends_on"] = tuple(d["initial_depends_on"])
        return Port(**d)


def write_ports(path: str, ports: Sequence[Port]) -> None:
    with open(path, "w", encoding="utf-8") as f:
        json.dump([p.to_dict() for p in ports], f, indent=1)


def read_ports(path: str) -> list[Port]:
    with open(path, encoding="utf-8") as f:
        return [Port.from_dict(d) for d in json.load(f)]


class ArraySlave:
    """Mixin for a pythonfmu ``Fmi2Slave``: every Real variable lives in one array.

    Subclasses call :meth:`_init_ports` in ``__init__``, implement
    :meth:`_compute_outputs` (fill ``self.values`` at output positions from the
    state and the current inputs) and list their numpy state in ``_state_attrs``.
    Reading outputs triggers ``_compute_outputs`` only when an input or the state
    changed since the last read, so a master that reads every output once per step
    pays for one evaluation.
    """

    _state_attrs: Sequence[str] = ()

    def _init_ports(self, resources: str) -> None:
        from pythonfmu.enums import Fmi2Causality, Fmi2Variability
        from pythonfmu.variables import Boolean, Integer, Real

        self.ports = read_ports(os.path.join(resources, PORTS_FILE))
        self.port_index = {p.name: i for i, p in enumerate(self.ports)}
        self.values = np.zeros(len(self.ports))
        for i, p in enumerate(self.ports):
            if p.start is not None:
                self.values[i] = p.start
        self._dirty = True
        kinds = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
        for i, p in enumerate(self.ports):
            kw = dict(causality=getattr(Fmi2Causality, p.causality),
                      variability=getattr(Fmi2Variability, p.variability),
                      description=p.description or None,
                      getter=self._make_getter(i, p.type),
                      setter=None if p.causality == "output" else self._make_setter(i))
            self.register_variable(kinds[p.type](p.name, **kw), nested=False)

    def _make_getter(self, i: int, kind: str):
        cast = {"Real": float, "Integer": int, "Boolean": bool}[kind]

        def get():
            if self._dirty:
                self._compute_outputs()
                self._dirty = False
            return cast(self.values[i])
        return get

    def _make_setter(self, i: int):
        def set_(v):
            self.values[i] = v
            self._dirty = True
        return set_

    # Fast paths: one numpy gather/scatter per call instead of a lambda per variable.
    def get_real(self, vrs: list[int]) -> list[float]:
        if self._dirty:
            self._compute_outputs()
            self._dirty = False
        return self.values[vrs].tolist()

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        self.values[vrs] = values
        self._dirty = True

    def _compute_outputs(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def _mark_dirty(self) -> None:
        self._dirty = True

    # Full state for fmi2GetFMUstate/SetFMUstate and serialisation (JSON of floats
    # written with repr, so a round trip is bit-exact).
    def _get_fmu_state(self) -> dict[str, Any]:
        state: dict[str, Any] = {"values": self.values.tolist()}
        for name in self._state_attrs:
            v = getattr(self, name)
            state[name] = v.tolist() if isinstance(v, np.ndarray) else v
        return state

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        self.values = np.array(state["values"], dtype=float)
        for name in self._state_attrs:
            cur = getattr(self, name)
            v = state[name]
            setattr(self, name, np.array(v, dtype=float) if isinstance(cur, np.ndarray) else v)
        self._dirty = True


class ContactSlave(ArraySlave):
    """:class:`ArraySlave` of a bridge loaded by moving contacts (the three bridge slaves).

    :meth:`_init_contacts` finds the value positions of the ``contact[k].*`` ports
    (``i_s``, ``i_v``, ``i_F``, ``i_dF``, ``i_uz``, ``i_duz``, ``i_dduz``) and starts
    ``s_eval``, where the outputs are evaluated: the s inputs, and after a step the
    positions s + v h the step predicted, until the master sets s again (a master that
    reads outputs straight after the step then sees them at the new time).
    """

    def _columns(self, fmt: str, count: int) -> np.ndarray:
        """Value positions of the ports ``fmt.format(k + 1)``, k = 0 .. count - 1."""
        return np.array([self.port_index[fmt.format(k + 1)] for k in range(count)], dtype=int)

    def _init_contacts(self, n_contacts: int) -> None:
        cols = self._columns
        self.i_s, self.i_v = cols("contact[{}].s", n_contacts), cols("contact[{}].v", n_contacts)
        self.i_F, self.i_dF = cols("contact[{}].Fz", n_contacts), cols("contact[{}].dFz", n_contacts)
        self.i_uz, self.i_duz = cols("contact[{}].uz", n_contacts), cols("contact[{}].duz", n_contacts)
        self.i_dduz = cols("contact[{}].dduz", n_contacts)
        self.s_eval = self.values[self.i_s].copy()
        # value position -> contact whose s it is (-1: not an s input)
        self._s_contact = np.full(self.values.size, -1, dtype=int)
        self._s_contact[self.i_s] = np.arange(n_contacts)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        super().set_real(vrs, values)
        vrs = np.asarray(vrs, dtype=int)
        k = self._s_contact[vrs]
        hit = k >= 0
        if hit.any():
            self.s_eval[k[hit]] = self.values[vrs[hit]]
