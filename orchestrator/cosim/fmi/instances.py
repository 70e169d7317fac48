"""FMU instances for runs: fresh for one run, or kept and reset across the runs of a sweep.

:class:`InstancePool` hands out instantiated :class:`~orchestrator.cosim.fmi.adapter.FmuAdapter`
objects. With ``keep=False`` (one run) every instance is new and freed at the end.
With ``keep=True`` (a sweep worker) an instance that finished a run cleanly goes back
to the pool and is handed out again after ``fmi2Reset``, which the FMI 2.0 standard
defines as the state right after instantiation; an instance of a failed run is freed,
never reused. Instances are matched by FMU file (path, size and modification time:
a rebuilt file gets new instances) and instance name, which goes into
``fmi2Instantiate`` and the error messages.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from orchestrator.cosim.fmi.adapter import FmuAdapter
from orchestrator.cosim.fmi.fmu_info import FmuInfo

#: The resolved path of each FMU path seen (resolving takes some 0.1 ms; the stat below sees a rebuild).
_RESOLVED: dict[str, str] = {}


def _key(info: FmuInfo, name: str) -> tuple[str, int, int, str]:
    given = str(info.path)
    path = _RESOLVED.get(given)
    if path is None:
        if len(_RESOLVED) >= 4096:   # a process that runs many temporary FMU files (SSP packages)
            _RESOLVED.clear()
        path = _RESOLVED[given] = str(Path(given).resolve())
    st = os.stat(path)
    return path, st.st_size, st.st_mtime_ns, name


class InstancePool:
    """Instantiated FMUs, reused across runs when ``keep`` is set.

    Parameters
    ----------
    keep : bool
        Keep the instances of successful runs for the next run (reset first).
    max_idle : int
        At most this many kept instances; the least recently used are freed beyond.
    """

    def __init__(self, keep: bool = True, max_idle: int = 16):
        self.keep = keep
        self.max_idle = max_idle
        # insertion-ordered: the least recently released first, freed first past max_idle
        self._idle: dict[tuple[str, int, int, str], list[FmuAdapter]] = {}
        self._keys: dict[int, tuple[str, int, int, str]] = {}
        self.created = 0
        self.reused = 0
        #: the runner's masters over kept instances, restarted by the next run of the same plan and times
        self.loops: dict[tuple, object] = {}

    def acquire(self, info: FmuInfo, name: str, time: float | None = None) -> FmuAdapter:
        """An instance of ``info`` named ``name``: a kept one after ``fmi2Reset``, or a new one."""
        key = _key(info, name)
        idle = self._idle.get(key)
        if idle:
            adapter = idle.pop()
            adapter.time = time
            try:
                adapter.reset()
            except Exception:
                adapter.free()
                raise
            adapter.info = info
            self.reused += 1
        else:
            adapter = FmuAdapter(info, name)
            adapter.time = time
            try:
                adapter.instantiate()
            except Exception:
                adapter.free()
                raise
            self.created += 1
        self._keys[id(adapter)] = key
        return adapter

    def release(self, adapters: Iterable[FmuAdapter], reusable: bool) -> None:
        """Give instances back: kept when ``keep`` and ``reusable``, else freed."""
        for adapter in adapters:
            key = self._keys.pop(id(adapter), None)
            if self.keep and reusable and key is not None:
                self._idle[key] = self._idle.pop(key, []) + [adapter]
            else:
                adapter.free()
        while len(self) > self.max_idle:
            oldest = next(iter(self._idle))
            self._idle[oldest].pop(0).free()
            if not self._idle[oldest]:
                del self._idle[oldest]

    def close(self) -> None:
        """Free every kept instance."""
        self.loops.clear()
        for idle in self._idle.values():
            for adapter in idle:
                adapter.free()
        self._idle.clear()

    def __len__(self) -> int:
        return sum(len(v) for v in self._idle.values())
