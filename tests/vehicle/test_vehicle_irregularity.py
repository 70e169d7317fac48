"""Tier 1: irregularity profiles against their definitions."""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch

from vehicle_fmu.vehicle_kernels.irregularity import build as irr

ISO_C = [{"type": "iso8608", "class": "C", "min_frequency": 0.0078, "max_frequency": 4.0, "harmonics": 1000}]


def harmonic_sum_on_grid(prof, n: int, ds: float, block: int = 1000) -> np.ndarray:
    """sum_i a_i cos(k_i s + phi_i) at s = j ds, j < n, by the angle sum over blocks of ``block`` points:
    cos(k (s0 + m ds) + phi) = Re(exp(i k m ds) exp(i (k s0 + phi))), one matrix product for all the
    blocks (the direct sum, 1e8 cosines here, took 4 s)."""
    k = 2 * np.pi * prof.frequencies
    rotation = np.exp(1j * np.outer(np.arange(block) * ds, k))                      # (block, N)
    starts = np.arange(0, n, block) * ds
    at_starts = prof.amplitudes[:, None] * np.exp(1j * (np.outer(k, starts) + prof.phases[:, None]))
    return (rotation @ at_starts).real.T.ravel()[:n]


def class_c_10km(seed):
    prof = irr.build_profile(ISO_C, seed=seed)
    ds = 0.1  # Nyquist 5 cycles/m, above the 4 cycles/m band edge
    s = np.arange(0.0, 10_000.0, ds)
    r = harmonic_sum_on_grid(prof, s.size, ds)
    # the profile's own direct sum where the phases are smallest and largest: the same numbers
    # (phases up to k s = 2.5e5 rad carry 3e-11 rad of rounding in either sum)
    for part in (slice(0, 2048), slice(-2048, None)):
        exact = prof.exact(s[part], slope=False)[0]
        assert np.abs(r[part] - exact).max() <= 1e-9 * np.abs(exact).max()
    return prof, s, r, ds


# seeds 3 and 5 are other draws through the same code as seed 7, run with --run-slow
@pytest.mark.parametrize("seed", [7, pytest.param(3, marks=pytest.mark.slow), pytest.param(5, marks=pytest.mark.slow)])
def test_iso8608_welch_psd_at_octave_centres(seed):
    _, s, r, ds = class_c_10km(seed)
    n, p = welch(r, fs=1 / ds, nperseg=2 ** 14, detrend="constant")
    g0 = 256e-6
    for m in range(-7, 2):  # octave-band centres 2^(m + 1/2): 0.011 .. 2.83 cycles/m
        c = 2.0 ** (m + 0.5)
        band = (n >= c * 2 ** (-1 / 6)) & (n <= c * 2 ** (1 / 6))  # the third-octave around the centre
        assert band.sum() >= 3
        measured = p[band].mean()
        expected = (g0 * (n[band] / 0.1) ** -2).mean()
        assert measured == pytest.approx(expected, rel=0.30), f"centre {c:.4g} cycles/m"


def test_same_seed_same_profile_other_seed_other_profile():
    s = np.arange(0.0, 500.0, 0.1)
    r = irr.build_profile(ISO_C, seed=7).exact(s, slope=False)[0]
    again = irr.build_profile(ISO_C, seed=7)
    assert np.array_equal(again.exact(s, slope=False)[0], r)
    other = irr.build_profile([{"type": "iso8608", "class": "C"}], seed=8)
    assert not np.allclose(other.exact(s, slope=False)[0], r)


def test_tabulated_harmonic_matches_direct_sum():
    prof = irr.random_profile("iso8608", "B", seed=1)
    s = np.linspace(-20.0, 40.0, 3001)  # spans block boundaries
    r_exact, d_exact = prof.exact(s)
    r, d = prof.evaluate(s)
    assert np.abs(r - r_exact).max() < 1e-5 * np.abs(r_exact).max()
    assert np.abs(d - d_exact).max() < 1e-4 * np.abs(d_exact).max()
    # slope consistent with the height (central difference)
    h = 1e-4
    fd = (prof.exact(s + h)[0] - prof.exact(s - h)[0]) / (2 * h)
    assert d_exact == pytest.approx(fd, rel=1e-5, abs=1e-8)


@pytest.mark.parametrize("spectrum,cls", [("fra", 4), ("german", None), ("iso8608", "A")])
def test_harmonic_variance_equals_integral_of_psd(spectrum, cls):
    spec = irr.SPECTRA[spectrum]
    prof = irr.random_profile(spectrum, cls, seed=3)
    expected = quad(lambda n: float(spec.psd(np.array(n), cls)), spec.min_frequency, spec.max_frequency,
                    limit=400, epsrel=1e-12)[0]
    assert 0.5 * np.sum(prof.amplitudes ** 2) == pytest.approx(expected, rel=1e-9)
    cells = irr.frequency_cells(spec.min_frequency, spec.max_frequency, 1000)
    assert cells[0] == spec.min_frequency and cells[-1] == spec.max_frequency
    assert np.all(np.diff(cells)[:-1] >= 1e-3 * (1 - 1e-12))
    assert np.all((prof.frequencies > cells[:-1]) & (prof.frequencies < cells[1:]))


def test_fra_and_german_spectra_formulas():
    n = 0.05
    A = 2.75e-8
    fra = A * 0.131 ** 2 * (n ** 2 + 0.0233 ** 2) / (n ** 4 * (n ** 2 + 0.131 ** 2))
    assert irr.fra_psd(np.array(n), 4) == pytest.approx(fra, rel=1e-12)
    om = 2 * np.pi * n
    ger = 4.032e-7 * 0.8246 ** 2 / ((om ** 2 + 0.0206 ** 2) * (om ** 2 + 0.8246 ** 2))
    assert irr.german_psd(np.array(n)) == pytest.approx(2 * np.pi * ger, rel=1e-12)
    assert irr.iso8608_psd(np.array(0.2), "D") == pytest.approx(1024e-6 / 4, rel=1e-12)


SHAPES = [
    irr.Step(2.0, 0.01),
    irr.Ramp(8.333, 12.5, 0.01),
    irr.CosineBump(3.0, 1.5, 0.02),
    irr.Sine(0.004, 2.0, 0.3, start=1.0, end=9.0),
    irr.Tabulated([0.0, 1.0, 2.5, 4.0, 6.0], [0.0, 0.003, -0.002, 0.004, 0.001]),
]


def test_shape_values():
    s = np.array([0.0, 3.0, 3.375, 3.75, 4.5, 5.0])
    r, d = irr.CosineBump(3.0, 1.5, 0.02).evaluate(s)
    assert r == pytest.approx([0, 0, 0.01, 0.02, 0, 0], abs=1e-15)
    assert d[2] == pytest.approx(0.01 * 2 * np.pi / 1.5)
    r, d = irr.Ramp(8.333, 12.5, 0.01).evaluate(np.array([0.0, 10.4165, 20.0]))
    assert r == pytest.approx([0.0, 0.005, 0.01]) and d[1] == pytest.approx(0.01 / 4.167)
    r, _ = irr.Step(2.0, 0.01).evaluate(np.array([1.999, 2.0]))
    assert list(r) == [0.0, 0.01]
    tab = SHAPES[-1]
    assert tab.evaluate(np.array([0.0, 2.5, 6.0, 9.0]))[0] == pytest.approx([0.0, -0.002, 0.001, 0.001])


@pytest.mark.parametrize("shape", SHAPES, ids=lambda p: type(p).__name__)
def test_slope_and_integral_consistent(shape):
    s = np.linspace(-1.0, 11.0, 241) + 1e-3
    r, d = shape.evaluate(s)
    h = 1e-6
    smooth = np.abs(shape.evaluate(s + h)[0] - shape.evaluate(s - h)[0]) < 1e-4  # away from a step
    fd = (shape.evaluate(s + h)[0] - shape.evaluate(s - h)[0]) / (2 * h)
    assert d[smooth] == pytest.approx(fd[smooth], rel=1e-5, abs=1e-9)
    for a, b in [(-1.0, 0.7), (0.7, 5.3), (5.3, 11.0)]:
        val = quad(lambda u: float(shape.evaluate(np.array(u))[0]), a, b, limit=200,
                   points=[1.0, 2.0, 3.0, 4.5, 8.333, 9.0])[0]
        assert shape.integral(np.array(b)) - shape.integral(np.array(a)) == pytest.approx(val, rel=1e-7, abs=1e-12)


@pytest.mark.parametrize("shape", SHAPES, ids=lambda p: type(p).__name__)
def test_tyre_patch_smoothing_is_the_moving_average(shape):
    L = 0.3
    sm = shape.smoothed(L)
    for s in (1.9, 2.05, 3.2, 4.0, 8.4, 9.0):
        avg = quad(lambda u: float(shape.evaluate(np.array(u))[0]), s - L / 2, s + L / 2, limit=200,
                   points=[2.0, 3.0, 4.5, 8.333, 1.0, 9.0])[0] / L
        assert float(sm.evaluate(np.array(s))[0]) == pytest.approx(avg, rel=1e-7, abs=1e-12)


def test_harmonic_smoothing_is_the_moving_average():
    prof = irr.random_profile("iso8608", "C", seed=2, max_frequency=4.0, n_harmonics=200)
    L = 0.25
    sm = prof.smoothed(L)
    s = np.array([1.0, 17.3, 123.4])
    avg = [quad(lambda u: float(prof.exact(np.array([u]))[0][0]), x - L / 2, x + L / 2, limit=200)[0] / L for x in s]
    assert sm.exact(s)[0] == pytest.approx(avg, rel=1e-6)
