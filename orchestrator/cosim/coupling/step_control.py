"""Adaptive exchange steps (``[coupling] step = "auto"``): the settings the compiled loop runs with.

The step controller runs in the compiled loop (``loop/native/cosim_adaptive.c``, whose header
says what one interval does: the local error estimate of every connection, the PI
controller, rejection with state rollback, intervals cut onto the output times;
docs/coupling_error.md has the argument). This module holds what the Python side
passes to it and reads back: the options of a scenario (:class:`StepControl`), the
loop's settings (:func:`adaptive_run`), the output times (:func:`output_times`) and the
step statistics (:class:`StepStats`). The per-connection tables the estimate needs are
part of the plan (:func:`orchestrator.cosim.coupling.plan.adaptive_tables`).

May import: numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The first interval is this fraction of min(max_step, output_interval) (no history yet: order 0).
FIRST_FRACTION = 0.125


@dataclass(frozen=True)
class StepControl:
    """``[coupling] step = "auto"``: relative tolerance of the local error per interval, step bounds (s)."""

    tolerance: float = 1e-3
    min_step: float = 1e-5
    max_step: float = 1e-2


@dataclass(frozen=True)
class AdaptiveRun:
    """What the loop needs of a run with adaptive steps (VbiCosim.adaptive .. n_outputs)."""

    tolerance: float
    min_step: float
    h_first: float
    output_interval: float
    t_stop: float
    n_outputs: int
    rollback: bool


@dataclass(frozen=True)
class StepStats:
    """Progress of an adaptive run: time, done, rejected, over tolerance, shortest and longest accepted step."""

    t: float
    done: bool
    rejected: int
    over_tolerance: int
    h_min: float
    h_max: float


def output_times(t0: float, t_stop: float, interval: float, tol: float = 1e-9) -> np.ndarray:
    """The recorded times: t0, t0 + k interval below t_stop, and t_stop exactly (len = n_outputs + 1)."""
    k = (t_stop - t0) / interval
    n = int(round(k)) if abs(k - round(k)) <= tol * max(1.0, abs(k)) and round(k) >= 1 else math.ceil(k)
    return np.array([t0] + [t0 + j * interval for j in range(1, n)] + [t_stop])


def adaptive_run(control: Any, t0: float, t_stop: float, output_interval: float | None, rollback: bool) -> AdaptiveRun:
    """The loop's settings for a step control (anything with tolerance, min_step, max_step)."""
    oi = float(output_interval) if output_interval is not None else float(control.max_step)
    first = min(float(control.max_step), oi) * FIRST_FRACTION
    first = min(max(first, float(control.min_step)), float(control.max_step))
    return AdaptiveRun(float(control.tolerance), float(control.min_step), first, oi, float(t_stop),
                       len(output_times(t0, t_stop, oi)) - 1, bool(rollback))


__all__ = ["AdaptiveRun", "StepControl", "StepStats", "adaptive_run", "output_times"]
