"""Track irregularity profiles r(s) along a path: random spectra, shapes, measured data.

A profile is evaluated at the path coordinate of each contact, on and off the
bridge; it returns the height (m, z up) and the slope dr/ds, from which the vertical
rate seen by a contact moving at v is ``dr/ds * v``.

Random profiles are sums of harmonics (the spectral representation method):
``r(s) = sum_i A_i cos(2 pi n_i s + phi_i)``, ``A_i^2 / 2`` = the one-sided
displacement PSD ``G`` (m^3, m^2 per cycle/m) integrated over cell i; the cells are
logarithmic but at least 1e-3 cycles/m wide, frequencies ``n_i`` are jittered in
the middle half of their cell and phases uniform, both drawn from
``numpy.random.Generator(PCG64(SeedSequence([seed, component])))`` so a seed gives
the same profile on every machine.

Spectra (methods as data, :data:`SPECTRA`):

* ``iso8608``: ``G(n) = G0 (n / 0.1)^-2``, G0 by class A..H (REFERENCES.md R4).
* ``fra``: FRA classes 1..6 after Fryba (1996),
  ``S(n) = A n2^2 (n^2 + n1^2) / (n^4 (n^2 + n2^2))`` with n, n1 = 0.0233,
  n2 = 0.131 in cycles/m and A in m^3 as listed (R4 gives 1e-8 m^3 units); taken as
  one-sided in cycles/m.
* ``german``: low-disturbance spectrum in angular wavenumber Omega (rad/m),
  ``S(Omega) = A_v Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2))``, one-sided
  in rad/m, converted with ``G(n) = 2 pi S(2 pi n)``.

Tyre-patch smoothing replaces r by its moving average over the patch length L:
exact for harmonics (amplitude factor sinc(n L)), through the antiderivative for
shapes and tabulated data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Mapping, Sequence, Tuple

import numpy as np

ISO8608_CLASSES: Dict[str, float] = {  # G_d(n0 = 0.1 cycles/m), m^3
    "A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6,
    "E": 4096e-6, "F": 16384e-6, "G": 65536e-6, "H": 262144e-6,
}
FRA_CLASSES: Dict[int, float] = {1: 15.53e-8, 2: 8.85e-8, 3: 4.92e-8, 4: 2.75e-8, 5: 1.57e-8, 6: 0.98e-8}
FRA_N1, FRA_N2 = 0.0233, 0.131           # cycles/m
GERMAN_AV, GERMAN_OC, GERMAN_OR = 4.032e-7, 0.8246, 0.0206  # m^2 rad/m, rad/m, rad/m


def iso8608_psd(n: np.ndarray, road_class: str) -> np.ndarray:
    """ISO 8608 displacement PSD, m^3, at spatial frequency n (cycles/m)."""
    return ISO8608_CLASSES[road_class] * (np.asarray(n) / 0.1) ** -2


def fra_psd(n: np.ndarray, track_class: int) -> np.ndarray:
    """FRA vertical track irregularity PSD, m^3, at n (cycles/m)."""
    n = np.asarray(n, dtype=float)
    return FRA_CLASSES[int(track_class)] * FRA_N2 ** 2 * (n ** 2 + FRA_N1 ** 2) / (n ** 4 * (n ** 2 + FRA_N2 ** 2))


def german_psd(n: np.ndarray, _unused=None) -> np.ndarray:
    """German low-disturbance vertical PSD converted to m^3 per cycle/m, at n (cycles/m)."""
    om = 2 * np.pi * np.asarray(n, dtype=float)
    s_om = GERMAN_AV * GERMAN_OC ** 2 / ((om ** 2 + GERMAN_OR ** 2) * (om ** 2 + GERMAN_OC ** 2))
    return 2 * np.pi * s_om


@dataclass(frozen=True)
class Spectrum:
    """A named PSD with its class parameter key and default band (cycles/m)."""

    psd: Callable[[np.ndarray, Any], np.ndarray]
    class_key: str | None
    min_frequency: float
    max_frequency: float


SPECTRA: Dict[str, Spectrum] = {
    "iso8608": Spectrum(iso8608_psd, "class", 0.0078, 4.0),
    "fra": Spectrum(fra_psd, "class", 0.01, 1.0),
    "german": Spectrum(german_psd, None, 0.01, 1.0),
}


class Profile:
    """Base class: ``evaluate(s) -> (r, dr/ds)``, ``curvature(s)``, ``integral(s)``, ``smoothed(L)``."""

    def evaluate(self, s: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        """Height r (m, z up) and slope dr/ds at path coordinates ``s`` (m), same shape as s."""
        raise NotImplementedError

    def integral(self, s: np.ndarray) -> np.ndarray:  # pragma: no cover
        """An antiderivative of r, m^2 (for the tyre-patch average)."""
        raise NotImplementedError

    def curvature(self, s: np.ndarray) -> np.ndarray:
        """Second derivative d2r/ds2, 1/m (0 across kinks and steps: their impulses are dropped)."""
        return np.zeros_like(np.asarray(s, dtype=float))

    def smoothed(self, patch_length: float) -> "Profile":
        """The moving average over a tyre patch of ``patch_length`` m (itself if 0)."""
        return self if patch_length <= 0 else PatchAverage(self, patch_length)


class Flat(Profile):
    """A smooth track, r = 0."""

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        return np.zeros_like(s), np.zeros_like(s)

    def integral(self, s):
        return np.zeros_like(np.asarray(s, dtype=float))

    def smoothed(self, patch_length):
        return self


@dataclass(frozen=True)
class Step(Profile):
    """Height ``height`` (m) for s >= ``position`` (m). Its slope is 0 (the Dirac
    impulse is dropped): use tyre-patch smoothing for a physical step."""

    position: float
    height: float

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        return np.where(s >= self.position, self.height, 0.0), np.zeros_like(s)

    def integral(self, s):
        s = np.asarray(s, dtype=float)
        return self.height * np.maximum(s - self.position, 0.0)


@dataclass(frozen=True)
class Ramp(Profile):
    """Linear rise of ``height`` (m) from ``start`` to ``end`` (m), then level."""

    start: float
    end: float
    height: float

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        L = self.end - self.start
        u = np.clip((s - self.start) / L, 0.0, 1.0)
        slope = np.where((s >= self.start) & (s < self.end), self.height / L, 0.0)
        return self.height * u, slope

    def integral(self, s):
        s = np.asarray(s, dtype=float)
        L = self.end - self.start
        u = np.clip((s - self.start) / L, 0.0, 1.0)
        return self.height * (0.5 * L * u ** 2 + np.maximum(s - self.end, 0.0))


@dataclass(frozen=True)
class CosineBump(Profile):
    """``r = height/2 (1 - cos(2 pi (s - start)/length))`` on [start, start + length]."""

    start: float
    length: float
    height: float

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi / self.length
        inside = (s >= self.start) & (s <= self.start + self.length)
        ph = k * (s - self.start)
        return (np.where(inside, 0.5 * self.height * (1 - np.cos(ph)), 0.0),
                np.where(inside, 0.5 * self.height * k * np.sin(ph), 0.0))

    def curvature(self, s):
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi / self.length
        inside = (s >= self.start) & (s <= self.start + self.length)
        return np.where(inside, 0.5 * self.height * k * k * np.cos(k * (s - self.start)), 0.0)

    def integral(self, s):
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi / self.length
        u = np.clip(s - self.start, 0.0, self.length)
        return 0.5 * self.height * (u - np.sin(k * u) / k)


@dataclass(frozen=True)
class Sine(Profile):
    """``r = amplitude sin(2 pi (s - start)/wavelength + phase)`` on [start, end]."""

    amplitude: float
    wavelength: float
    phase: float = 0.0
    start: float = -np.inf
    end: float = np.inf

    def _phase(self, s):
        s0 = 0.0 if np.isinf(self.start) else self.start
        return 2 * np.pi * (s - s0) / self.wavelength + self.phase

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi / self.wavelength
        inside = (s >= self.start) & (s <= self.end)
        ph = self._phase(s)
        return (np.where(inside, self.amplitude * np.sin(ph), 0.0),
                np.where(inside, self.amplitude * k * np.cos(ph), 0.0))

    def curvature(self, s):
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi / self.wavelength
        inside = (s >= self.start) & (s <= self.end)
        return np.where(inside, -self.amplitude * k * k * np.sin(self._phase(s)), 0.0)

    def integral(self, s):
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi / self.wavelength
        u = np.clip(s, self.start, self.end)
        lo = 0.0 if np.isinf(self.start) else -self.amplitude / k * np.cos(self._phase(self.start))
        return -self.amplitude / k * np.cos(self._phase(u)) - lo


class Tabulated(Profile):
    """Measured profile: cubic Hermite through (s_i, z_i) with finite-difference
    slopes; holds the end values outside the data.

    Parameters
    ----------
    s, z : array_like, shape (m,)
        Strictly increasing path coordinates (m) and heights (m).
    slopes : array_like, optional
        dz/ds at the knots (default: central differences).
    """

    def __init__(self, s, z, slopes=None):
        self.s = np.asarray(s, dtype=float)
        self.z = np.asarray(z, dtype=float)
        self.m = np.gradient(self.z, self.s) if slopes is None else np.asarray(slopes, dtype=float)
        h = np.diff(self.s)
        seg = h * (self.z[:-1] + self.z[1:]) / 2 + h ** 2 * (self.m[:-1] - self.m[1:]) / 12
        self._cum = np.concatenate([[0.0], np.cumsum(seg)])

    def _locate(self, s):
        s = np.asarray(s, dtype=float)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.s) - 2)
        h = self.s[i + 1] - self.s[i]
        t = np.clip((s - self.s[i]) / h, 0.0, 1.0)
        return s, i, h, t

    def evaluate(self, s):
        s, i, h, t = self._locate(s)
        z0, z1, m0, m1 = self.z[i], self.z[i + 1], self.m[i] * h, self.m[i + 1] * h
        t2, t3 = t * t, t * t * t
        r = (2 * t3 - 3 * t2 + 1) * z0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * z1 + (t3 - t2) * m1
        dr = ((6 * t2 - 6 * t) * z0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * z1 + (3 * t2 - 2 * t) * m1) / h
        outside = (s < self.s[0]) | (s > self.s[-1])
        return r, np.where(outside, 0.0, dr)

    def curvature(self, s):
        s, i, h, t = self._locate(s)
        z0, z1, m0, m1 = self.z[i], self.z[i + 1], self.m[i] * h, self.m[i + 1] * h
        c = ((12 * t - 6) * z0 + (6 * t - 4) * m0 + (6 - 12 * t) * z1 + (6 * t - 2) * m1) / (h * h)
        return np.where((s < self.s[0]) | (s > self.s[-1]), 0.0, c)

    def integral(self, s):
        s, i, h, t = self._locate(s)
        z0, z1, m0, m1 = self.z[i], self.z[i + 1], self.m[i] * h, self.m[i + 1] * h
        t2, t3, t4 = t * t, t ** 3, t ** 4
        part = h * ((t - t3 + t4 / 2) * z0 + (t2 / 2 - 2 * t3 / 3 + t4 / 4) * m0
                    + (t3 - t4 / 2) * z1 + (-t3 / 3 + t4 / 4) * m1)
        inner = self._cum[i] + part
        return (inner + np.where(s < self.s[0], (s - self.s[0]) * self.z[0], 0.0)
                + np.where(s > self.s[-1], (s - self.s[-1]) * self.z[-1], 0.0))


class Harmonic(Profile):
    """Sum of harmonics ``sum A_i cos(2 pi n_i s + phi_i)``.

    Evaluated through a lazily filled table (blocks of knots spaced 1/32 of the
    shortest wavelength, exact values and slopes at the knots, cubic Hermite
    between: relative error < 4e-6); the table is a pure function of s, so it does
    not belong to the simulation state.

    Parameters
    ----------
    amplitudes : ndarray, shape (N,)
        m.
    frequencies : ndarray, shape (N,)
        Spatial frequencies, cycles/m.
    phases : ndarray, shape (N,)
        rad.
    """

    BLOCK = 2048

    def __init__(self, amplitudes, frequencies, phases):
        self.amplitudes = np.asarray(amplitudes, dtype=float)
        self.frequencies = np.asarray(frequencies, dtype=float)
        self.phases = np.asarray(phases, dtype=float)
        self.ds = 1.0 / (32.0 * float(self.frequencies.max())) if self.frequencies.size else 1.0
        self._blocks: Dict[int, Tabulated] = {}

    def exact(self, s, slope: bool = True) -> Tuple[np.ndarray, np.ndarray | None]:
        """Direct summation, (r, dr/ds), for arrays of moderate size (slope None if not asked)."""
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi * self.frequencies
        out_r = np.empty(s.shape)
        out_d = np.empty(s.shape)
        flat_s, fr, fd = s.ravel(), out_r.ravel(), out_d.ravel()
        for j in range(0, flat_s.size, 4096):
            ph = np.outer(flat_s[j:j + 4096], k) + self.phases
            fr[j:j + 4096] = np.cos(ph) @ self.amplitudes
            if slope:
                fd[j:j + 4096] = -np.sin(ph) @ (self.amplitudes * k)
        return out_r, (out_d if slope else None)

    def _block(self, b: int) -> Tabulated:
        tab = self._blocks.get(b)
        if tab is None:
            knots = (b * self.BLOCK + np.arange(self.BLOCK + 1)) * self.ds
            r, d = self.exact(knots)
            tab = self._blocks[b] = Tabulated(knots, r, d)
        return tab

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        blocks = np.floor(s / (self.ds * self.BLOCK)).astype(int)
        if blocks.size and np.all(blocks == blocks.flat[0]):
            return self._block(int(blocks.flat[0])).evaluate(s)
        r, d = np.empty(s.shape), np.empty(s.shape)
        for b in np.unique(blocks):
            sel = blocks == b
            r[sel], d[sel] = self._block(int(b)).evaluate(s[sel])
        return r, d

    def curvature(self, s):
        s = np.asarray(s, dtype=float)
        blocks = np.floor(s / (self.ds * self.BLOCK)).astype(int)
        out = np.empty(s.shape)
        for b in np.unique(blocks):
            sel = blocks == b
            out[sel] = self._block(int(b)).curvature(s[sel])
        return out

    def integral(self, s):
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi * self.frequencies
        return np.sin(np.multiply.outer(s, k) + self.phases) @ (self.amplitudes / k)

    def smoothed(self, patch_length):
        if patch_length <= 0:
            return self
        return Harmonic(self.amplitudes * np.sinc(self.frequencies * patch_length), self.frequencies, self.phases)


class Sum(Profile):
    """The sum of several profiles (e.g. a bump on a random road)."""

    def __init__(self, parts: Sequence[Profile]):
        self.parts = list(parts)

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        r, d = np.zeros(s.shape), np.zeros(s.shape)
        for p in self.parts:
            pr, pd = p.evaluate(s)
            r += pr
            d += pd
        return r, d

    def curvature(self, s):
        return sum(p.curvature(s) for p in self.parts)

    def integral(self, s):
        return sum(p.integral(s) for p in self.parts)

    def smoothed(self, patch_length):
        return Sum([p.smoothed(patch_length) for p in self.parts])


class PatchAverage(Profile):
    """Moving average of ``base`` over a tyre patch of ``length`` m centred on s."""

    def __init__(self, base: Profile, length: float):
        self.base, self.length = base, float(length)

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        h = 0.5 * self.length
        r = (self.base.integral(s + h) - self.base.integral(s - h)) / self.length
        d = (self.base.evaluate(s + h)[0] - self.base.evaluate(s - h)[0]) / self.length
        return r, d

    def curvature(self, s):
        s = np.asarray(s, dtype=float)
        h = 0.5 * self.length
        return (self.base.evaluate(s + h)[1] - self.base.evaluate(s - h)[1]) / self.length

    def integral(self, s):  # pragma: no cover - a second smoothing is not offered
        raise NotImplementedError("a patch average cannot be smoothed again")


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


def random_profile(spectrum: str, class_value, seed: int, component: int = 0,
                   min_frequency: float | None = None, max_frequency: float | None = None,
                   n_harmonics: int = 1000, min_spacing: float = 1e-3) -> Harmonic:
    """Harmonic superposition of a spectrum of :data:`SPECTRA` (see module docstring).

    Parameters
    ----------
    spectrum : str
        Key of :data:`SPECTRA`.
    class_value
        Class letter (ISO 8608) or number (FRA); ignored by ``german``.
    seed : int
        Random seed (>= 0).
    component : int
        Index of this random component in the profile (separate streams).
    min_frequency, max_frequency : float, optional
        Band in cycles/m (default from the spectrum).
    n_harmonics : int
        Number of logarithmic cells over the band (fewer where ``min_spacing`` rules).
    min_spacing : float
        Narrowest cell, cycles/m (:func:`frequency_cells`).

    Each harmonic carries the PSD integrated over its cell; its frequency is drawn
    in the middle half of the cell, its phase uniformly.
    """
    spec = SPECTRA[spectrum]
    lo = spec.min_frequency if min_frequency is None else min_frequency
    hi = spec.max_frequency if max_frequency is None else max_frequency
    edges = frequency_cells(lo, hi, n_harmonics, min_spacing)
    m = len(edges) - 1
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), int(component)])))
    width = np.diff(edges)
    n = edges[:-1] + (0.25 + 0.5 * rng.uniform(0.0, 1.0, m)) * width
    phases = rng.uniform(0.0, 2 * np.pi, m)
    # the PSD integrated over each cell: Simpson's rule on 64 log-spaced intervals
    f = edges[:-1, None] * (edges[1:] / edges[:-1])[:, None] ** np.linspace(0.0, 1.0, 65)[None, :]
    u = np.log(f)
    g = spec.psd(f, class_value) * f          # integrate G dn = G n d(ln n)
    du = u[:, 1] - u[:, 0]
    power = du / 3 * (g[:, 0] + g[:, -1] + 4 * g[:, 1:-1:2].sum(axis=1) + 2 * g[:, 2:-1:2].sum(axis=1))
    return Harmonic(np.sqrt(2.0 * power), n, phases)


def build_profile(components: Sequence[Mapping], seed: int, patch_length: float = 0.0) -> Profile:
    """Profile from JSON-able component descriptions (as written into the FMU).

    Each component is a mapping with ``type`` in ``iso8608``, ``fra``, ``german``,
    ``step``, ``ramp``, ``cosine_bump``, ``sine``, ``table`` and its parameters (see
    :mod:`vehicle_fmu.spec`). Random components are numbered in order for their
    random streams.
    """
    parts: List[Profile] = []
    n_random = 0
    for c in components:
        t = c["type"]
        if t in SPECTRA:
            parts.append(random_profile(t, c.get("class"), seed, n_random, c.get("min_frequency"),
                                        c.get("max_frequency"), int(c.get("harmonics", 1000))))
            n_random += 1
        elif t == "step":
            parts.append(Step(c["position"], c["height"]))
        elif t == "ramp":
            parts.append(Ramp(c["start"], c["end"], c["height"]))
        elif t == "cosine_bump":
            parts.append(CosineBump(c["start"], c["length"], c["height"]))
        elif t == "sine":
            parts.append(Sine(c["amplitude"], c["wavelength"], c.get("phase", 0.0),
                              c.get("start", -np.inf), c.get("end", np.inf)))
        elif t == "table":
            parts.append(Tabulated(c["s"], c["z"]))
        else:
            raise ValueError(f"unknown irregularity type {t!r}")
    if not parts:
        return Flat()
    profile: Profile = parts[0] if len(parts) == 1 else Sum(parts)
    return profile.smoothed(patch_length)
