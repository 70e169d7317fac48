"""Acceptance: a two-mass oscillator split into two FMUs against its analytic solution.

    ground --[k1]-- (m1) --[kc]-- (m2) --[k2]-- ground

FMU "m1" is mass 1 on k1, driven by the force F (with slope dF); FMU "m2" is mass 2
with the coupling spring, driven by the displacement x1 (with slope dx) and returning
the spring force: force/displacement coupling. Both FMUs are exact for inputs linear
in time, so every error left is the master's. Reference: the modal solution of the
undamped 2-DOF system, x(t) = V diag(cos w t) V^-1 x(0).
"""

import numpy as np
import pytest

from orchestrator.cosim.loop.master import IterationOptions
from orchestrator.cosim.runner import Orchestrator, RunOptions
from orchestrator.cosim.system import Connection, FmuInstance, Gradient, Recorded, System

M1, K1, M2, K2, KC = 1.0, 100.0, 2.0, 50.0, 200.0
X10 = 0.01
STEPS = (4e-3, 2e-3, 1e-3, 5e-4)
STOP = 1.0


def analytic(t):
    """Displacements (x1, x2), shape (2, n), of the free vibration from x1 = X10."""
    m = np.diag([M1, M2])
    k = np.array([[K1 + KC, -KC], [-KC, K2 + KC]])
    w2, v = np.linalg.eig(np.linalg.solve(m, k))
    c = np.linalg.solve(v, [X10, 0.0])
    return v @ (c[:, None] * np.cos(np.outer(np.sqrt(w2), t)))


@pytest.fixture(scope="module")
def system(mass_fmu, spring_mass_fmu):
    return System(
        instances=(FmuInstance("m1", mass_fmu, {"m": M1, "k": K1, "x0": X10}),
                   FmuInstance("m2", spring_mass_fmu, {"m": M2, "k": K2, "kc": KC})),
        connections=(Connection("m1.x", "m2.x"), Connection("m2.F", "m1.F")),
        gradients=(Gradient("m1.F", "m1.dF"), Gradient("m2.x", "m2.dx")),
        record=(Recorded("m1.x", "x1"), Recorded("m2.x2", "x2")),
    )


#: The runs without options, by (system, scheme, order, step): several tests hold the same run
#: (e.g. Jacobi with extrapolation 1 at 1 ms) to different claims; it is made once (runs are deterministic).
_RUNS: dict = {}


def error(system, scheme, order, h, **kw):
    key = (id(system), scheme, order, h) if not kw else None
    if key in _RUNS:
        return _RUNS[key][1:]
    result = Orchestrator(system, RunOptions(step=h, stop_time=STOP, scheme=scheme,
                                             extrapolation=order, **kw)).run()
    ref = analytic(result.time)
    err = max(np.max(np.abs(result["x1"] - ref[0])), np.max(np.abs(result["x2"] - ref[1])))
    if key is not None:
        _RUNS[key] = (system, err, result)      # the system kept alive: its id stays its own
    return err, result


def observed_order(system, scheme, order):
    errors = [error(system, scheme, order, h)[0] for h in STEPS]
    slope = np.polyfit(np.log(STEPS), np.log(errors), 1)[0]
    print(f"{scheme} extrapolation {order}: errors {[f'{e:.3e}' for e in errors]}, order {slope:.4f}")
    return slope, errors


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel"])
def test_extrapolation_0_converges_with_order_1(system, scheme):
    slope, _ = observed_order(system, scheme, 0)
    assert slope >= 1.0


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel"])
def test_extrapolation_1_converges_with_order_2(system, scheme):
    slope, _ = observed_order(system, scheme, 1)
    assert slope >= 2.0  # measured 2.0001 (jacobi), 2.0006 (gauss-seidel)


def test_extrapolation_2_converges_with_order_3(system):
    slope, _ = observed_order(system, "jacobi", 2)
    assert slope >= 2.9


def test_gauss_seidel_order_is_derived_when_not_given(system):
    # m1 is declared first and starts the cycle; a given order gives the same result
    err_auto, _ = error(system, "gauss-seidel", 1, 1e-3)
    given = System(system.instances, system.connections, system.gradients, system.record,
                   gauss_seidel_order=("m1", "m2"))
    err_given, _ = error(given, "gauss-seidel", 1, 1e-3)
    assert err_auto == err_given


def test_iterative_coupling_converges_and_beats_explicit(system):
    h = 1e-3
    err_explicit, _ = error(system, "jacobi", 1, h)
    err_iter, result = error(system, "iterative", 2, h,
                             iteration=IterationOptions(tolerance=1e-10, max_iterations=30))
    assert result.residuals.max() <= 1e-10
    assert result.iterations.size == result.steps == 1000
    assert result.iterations.min() >= 2
    print(f"h = 1 ms: explicit (jacobi, extrapolation 1) {err_explicit:.3e}, iterative {err_iter:.3e}, "
          f"ratio {err_explicit / err_iter:.0f}, iterations mean {result.iterations.mean():.2f} "
          f"max {result.iterations.max()}, max residual {result.residuals.max():.2e}")
    assert err_iter * 10 <= err_explicit


def test_iterative_beats_explicit_of_the_same_order(system):
    h = 1e-3
    for order in (1, 2):
        err_explicit, _ = error(system, "jacobi", order, h)
        err_iter, _ = error(system, "iterative", order, h)
        print(f"order {order}: jacobi {err_explicit:.3e}, iterative {err_iter:.3e}, "
              f"ratio {err_explicit / err_iter:.2f}")
        assert err_iter < err_explicit


def test_iteration_limit_stops_the_run(system):
    from vbi_common.errors import SimulationError

    with pytest.raises(SimulationError, match="did not converge in 2 iterations") as info:
        error(system, "iterative", 1, 1e-3, iteration=IterationOptions(tolerance=1e-14, max_iterations=2))
    assert info.value.time == pytest.approx(1e-3)
