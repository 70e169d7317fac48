"""Input extrapolation and interpolation over one exchange interval, as data.

Over the interval ``[t_n, t_n + h]`` an input is seen through a polynomial ``P(θ)``,
``θ = (t - t_n) / h``, fitted to the values its source produced at past
communication points. Two questions are asked of ``P``:

* ``mean`` - its mean over the interval, ``∫₀¹ P dθ``. A plain input of an FMU that
  holds its inputs constant gets this value, which keeps the order of the
  extrapolation (holding the mean of a linear prediction is second order).
* ``start`` and ``slope`` - for an input with a gradient partner (``Fz`` -> ``dFz``)
  or of an FMU that can interpolate inputs, the master sets the value at ``t_n``,
  ``P(0)``, and the slope of the straight line from there that carries the same
  impulse as ``P``: ``2 (mean - P(0)) / h``. For order 0 and 1 this is the secant
  ``(P(1) - P(0)) / h``; for order 2 it keeps the impulse error per interval at
  O(h^4) where the secant would leave O(h^3).
* ``end`` - ``P(1)``, the first estimate of the next value in iterative coupling.

Jacobi (``EXTRAPOLATION``) fits ``P`` to the values at ``θ = 0, -1, -2`` (``y_n``,
``y_{n-1}``, ``y_{n-2}``). In a Gauss-Seidel sweep, a source already advanced
to ``t_{n+1}`` gives ``INTERPOLATION`` weights over ``θ = 1, 0, -1``
(``y_{n+1}``, ``y_n``, ``y_{n-1}``). Order 0 is a zero-order hold: the latest value,
zero slope. A history shorter than the order needs falls back to the highest order
it supports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stencil:
    """Weights of one polynomial predictor over the history of an input.

    Parameters
    ----------
    order : int
        Degree of the fitted polynomial.
    nodes : tuple of float
        Where the history values sit, in units of ``h`` relative to ``t_n``,
        newest first.
    mean : tuple of float
        Weights giving ``∫₀¹ P(θ) dθ``.
    end : tuple of float
        Weights giving ``P(1)``.
    start : tuple of float
        Weights giving ``P(0)``, the value at ``t_n``.
    """

    order: int
    nodes: tuple[float, ...]
    mean: tuple[float, ...]
    end: tuple[float, ...]
    start: tuple[float, ...]

    @property
    def slope(self) -> np.ndarray:
        """Weights giving ``h`` times the impulse-preserving slope, ``2 (mean - P(0))``."""
        return 2.0 * (np.asarray(self.mean) - np.asarray(self.start))


#: Jacobi: history y_n, y_{n-1}, y_{n-2} at θ = 0, -1, -2.
EXTRAPOLATION: dict[int, Stencil] = {
    0: Stencil(0, (0.0,), mean=(1.0,), end=(1.0,), start=(1.0,)),
    1: Stencil(1, (0.0, -1.0), mean=(1.5, -0.5), end=(2.0, -1.0), start=(1.0, 0.0)),
    2: Stencil(2, (0.0, -1.0, -2.0), mean=(23 / 12, -16 / 12, 5 / 12),
               end=(3.0, -3.0, 1.0), start=(1.0, 0.0, 0.0)),
}

#: Gauss-Seidel (source already at t_{n+1}): history y_{n+1}, y_n, y_{n-1} at θ = 1, 0, -1.
#: Order 0 holds the newest value, as a classic Gauss-Seidel sweep does.
INTERPOLATION: dict[int, Stencil] = {
    0: Stencil(0, (1.0,), mean=(1.0,), end=(1.0,), start=(1.0,)),
    1: Stencil(1, (1.0, 0.0), mean=(0.5, 0.5), end=(1.0, 0.0), start=(0.0, 1.0)),
    2: Stencil(2, (1.0, 0.0, -1.0), mean=(5 / 12, 8 / 12, -1 / 12),
               end=(1.0, 0.0, 0.0), start=(0.0, 1.0, 0.0)),
}

MAX_ORDER = 2


def stencil(order: int, available: int, interpolate: bool) -> Stencil:
    """The stencil to use with ``available`` history values.

    Parameters
    ----------
    order : int
        Requested order, 0..2.
    available : int
        How many history values exist (newest first), at least 1.
    interpolate : bool
        True when the newest history value is at ``t_{n+1}`` (Gauss-Seidel).
    """
    table = INTERPOLATION if interpolate else EXTRAPOLATION
    return table[max(0, min(order, available - 1))]
