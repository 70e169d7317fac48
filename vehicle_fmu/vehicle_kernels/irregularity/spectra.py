"""Track and road irregularity spectra (methods as data, :data:`SPECTRA`).

* ``iso8608``: ``G(n) = G0 (n / 0.1)^-2``, G0 by class A..H (REFERENCES.md R4).
* ``fra``: FRA classes 1..6 after Fryba (1996); ``german``: low-disturbance spectrum.
  Units and forms: see :mod:`.build`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

ISO8608_CLASSES: dict[str, float] = {  # G_d(n0 = 0.1 cycles/m), m^3
    "A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6,
    "E": 4096e-6, "F": 16384e-6, "G": 65536e-6, "H": 262144e-6,
}
FRA_CLASSES: dict[int, float] = {1: 15.53e-8, 2: 8.85e-8, 3: 4.92e-8, 4: 2.75e-8, 5: 1.57e-8, 6: 0.98e-8}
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


SPECTRA: dict[str, Spectrum] = {
    "iso8608": Spectrum(iso8608_psd, "class", 0.0078, 4.0),
    "fra": Spectrum(fra_psd, "class", 0.01, 1.0),
    "german": Spectrum(german_psd, None, 0.01, 1.0),
}
