"""Random harmonic profiles: the seeded generator and the tabulated evaluation.

This is the reference of what the native vehicle runtime (``vehicle_fmu/native/
vv_harmonics.c``) implements alike, so that one seed gives the same profile in both
backends (the seed is an FMU parameter: the harmonics are drawn at initialisation).

Generator (splitmix64, Steele, Lea & Flood 2014; all arithmetic modulo 2^64)::

    mix(z)   = z ^= z >> 30; z *= 0xBF58476D1CE4E5B9; z ^= z >> 27;
               z *= 0x94D049BB133111EB; z ^= z >> 31
    state0   = mix(mix(seed) + stream)          stream = index of the random component
    x_j      = mix(state0 + j * 0x9E3779B97F4A7C15),  j = 1, 2, ...
    u_j      = (x_j >> 11) * 2^-53                uniform in [0, 1)

A component of ``m`` frequency cells ``[lo_i, lo_i + width_i)`` takes ``u_1 .. u_m``
for the frequencies and ``u_(m+1) .. u_2m`` for the phases::

    n_i   = lo_i + (0.25 + 0.5 u_i) width_i         (the middle half of the cell)
    phi_i = 2 pi u_(m+i)

The amplitudes do not depend on the seed (``sqrt(2 P_i)``, P_i the PSD integrated
over the cell, :func:`cell_amplitudes`), so the build writes them into the FMU.

Table: ``r(s) = sum_i A_i cos(k_i s + phi_i)``, ``k_i = 2 pi n_i``, is evaluated by
cubic Hermite interpolation between knots ``s_j = j ds``, ``ds = 1 / (32 max n_i)``,
filled lazily in blocks of :data:`BLOCK` knots (block b: ``j = b BLOCK .. (b + 1)
BLOCK``). Knot values: at every :data:`ANCHOR`-th knot each harmonic's phasor
``(cos, sin)(k_i s_j + phi_i)`` is evaluated exactly, then advanced knot by knot by
the rotation ``(cos, sin)(k_i ds)``::

    c' = c cw - s sw,    s' = s cw + c sw

and ``r_j = sum_i A_i c``, ``r'_j = -sum_i A_i k_i s``. The rotation error is below
1e-14 of each amplitude; the table's interpolation error below 4e-6 of r.
"""

from __future__ import annotations

import numpy as np

MASK = (1 << 64) - 1
GOLDEN_GAMMA = 0x9E3779B97F4A7C15
BLOCK = 2048
ANCHOR = 64
TWO_PI = 2 * np.pi


def splitmix64_mix(z: int) -> int:
    """The splitmix64 output function of a 64-bit integer (Python int, exact)."""
    z &= MASK
    z ^= z >> 30
    z = (z * 0xBF58476D1CE4E5B9) & MASK
    z ^= z >> 27
    z = (z * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def stream_state(seed: int, stream: int) -> int:
    """Initial state of the random stream of component ``stream`` for ``seed`` (>= 0)."""
    if seed < 0 or stream < 0:
        raise ValueError(f"seed and stream must be >= 0, got seed {seed!r}, stream {stream!r}")
    return splitmix64_mix((splitmix64_mix(seed) + stream) & MASK)


def uniforms(seed: int, stream: int, count: int) -> np.ndarray:
    """``u_1 .. u_count`` of the stream, shape (count,), in [0, 1)."""
    s0 = np.uint64(stream_state(seed, stream))
    j = np.arange(1, count + 1, dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = s0 + j * np.uint64(GOLDEN_GAMMA)          # wraps modulo 2^64
        z ^= z >> np.uint64(30)
        z *= np.uint64(0xBF58476D1CE4E5B9)
        z ^= z >> np.uint64(27)
        z *= np.uint64(0x94D049BB133111EB)
        z ^= z >> np.uint64(31)
    return (z >> np.uint64(11)).astype(np.float64) * 2.0 ** -53


def draw_harmonics(cell_lo: np.ndarray, cell_width: np.ndarray, seed: int,
                   stream: int) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (cycles/m) and phases (rad) of one random component, shape (m,) each."""
    m = len(cell_lo)
    u = uniforms(seed, stream, 2 * m)
    return cell_lo + (0.25 + 0.5 * u[:m]) * cell_width, TWO_PI * u[m:]


def frequency_cells(min_frequency: float, max_frequency: float, n_harmonics: int,
                    min_spacing: float = 1e-3) -> np.ndarray:
    """Edges of the frequency cells, cycles/m: logarithmic (``n_harmonics`` cells over
    the band) but never narrower than ``min_spacing``.

    Cells finer than a record can resolve add no realism, and their random phases
    make the low-frequency power of a finite record scatter (neighbours closer than
    1/length beat coherently over the whole record); 1e-3 cycles/m keeps the lowest
    ISO octave of a 10 km record within about +-20 %.
    """
    q = (max_frequency / min_frequency) ** (1.0 / n_harmonics)
    edges = [min_frequency]
    while edges[-1] < max_frequency * (1 - 1e-12):
        edges.append(min(max_frequency, edges[-1] + max(edges[-1] * (q - 1.0), min_spacing)))
    return np.array(edges)


def cell_amplitudes(edges: np.ndarray, psd) -> np.ndarray:
    """``sqrt(2 P_i)``, P_i = integral of ``psd(n)`` (m^3) over cell i (Simpson's rule on
    64 log-spaced intervals), m, shape (len(edges) - 1,)."""
    f = edges[:-1, None] * (edges[1:] / edges[:-1])[:, None] ** np.linspace(0.0, 1.0, 65)[None, :]
    u = np.log(f)
    g = psd(f) * f          # integrate G dn = G n d(ln n)
    du = u[:, 1] - u[:, 0]
    power = du / 3 * (g[:, 0] + g[:, -1] + 4 * g[:, 1:-1:2].sum(axis=1) + 2 * g[:, 2:-1:2].sum(axis=1))
    return np.sqrt(2.0 * power)


def knot_spacing(frequencies: np.ndarray) -> float:
    """Table knot spacing ds, m: 1/32 of the shortest wavelength."""
    return 1.0 / (32.0 * float(frequencies.max())) if frequencies.size else 1.0


def block_table(amplitudes: np.ndarray, frequencies: np.ndarray, phases: np.ndarray, ds: float,
                b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knots (m), heights (m) and slopes of table block ``b``, shape (BLOCK + 1,) each."""
    knots = (b * BLOCK + np.arange(BLOCK + 1)) * ds
    k = TWO_PI * frequencies
    cw, sw = np.cos(k * ds), np.sin(k * ds)
    anchors = np.arange(0, BLOCK + 1, ANCHOR)
    ph = np.multiply.outer(knots[anchors], k) + phases
    c, s = np.cos(ph), np.sin(ph)
    cos_t = np.empty((BLOCK + 1, k.size))
    sin_t = np.empty((BLOCK + 1, k.size))
    cos_t[-1], sin_t[-1] = c[-1], s[-1]
    c, s = c[:-1], s[:-1]
    for m in range(ANCHOR):
        rows = anchors[:-1] + m
        cos_t[rows], sin_t[rows] = c, s
        c, s = c * cw - s * sw, s * cw + c * sw
    return knots, cos_t @ amplitudes, -(sin_t @ (amplitudes * k))
