"""The evidence behind the refused linearly implicit creep block (bench/rail_space_rosenbrock.py,
BENCHMARKS.md section 13, vehicle_fmu/README.md "Integration").

The prototype's W-method is ROS34PW2 (Rang and Angermann 2005), and its figures are only evidence if
its tableau is right. The default test checks its order, 3 for any Jacobian approximation, on a
nonlinear oscillator against a tight solve_ivp reference. The slow test reruns the verdict on the
linearised car over 50 ms against the matrix exponential. With the creep block's Jacobian at 3
substeps (12 right-hand sides) the W-method's errors are more than 10 times RK4's at the C core's 5
substeps (20). It also reruns the hunting bogie's check (wheelset[1].y to 1e-6 of its peak over 0.6 s,
tests/rail/test_polach.py). RK4 at vv_substeps' 3 substeps passes it, and the W-method fails it at the 2
substeps its suspension alone would need.
"""

from __future__ import annotations

import pytest

from bench import rail_space_rosenbrock as proto


def test_the_prototypes_w_method_is_third_order_for_any_jacobian():
    orders = dict(proto.order_check())
    # observed 2.92 (J = 0), 2.86 (a wrong fixed J), 3.01 (exact J); a second-order tableau gives ~2
    assert set(orders) == {"J = 0", "J fixed, wrong", "J exact"}
    for name, order in orders.items():
        assert 2.7 < order < 3.3, (name, order)


@pytest.mark.slow
def test_the_creep_block_w_method_at_3_substeps_is_less_accurate_than_rk4_at_5(monkeypatch):
    monkeypatch.setattr(proto, "T_END", 0.05)
    car = proto.linear_car(70.0)
    rk4 = proto.rk4(car["A"], 5)
    ros = proto.ros(car["A"], car["jac"], 3)
    for release, outputs in (("lateral", "creep"), ("vertical", "contact")):
        e_rk4 = proto.error(car, release, outputs, rk4)
        e_ros = proto.error(car, release, outputs, ros)
        # measured over 50 ms: creep 2.8e-5 against 1.0e-3, contacts 1.5e-5 against 2.4e-3
        assert e_rk4 < 1e-4, (release, e_rk4)
        assert e_ros > 10 * e_rk4, (release, e_ros, e_rk4)


@pytest.mark.slow
def test_the_creep_block_w_method_fails_the_hunting_bogies_exact_solution_check():
    rows = proto.bogie_rows()
    rk4 = dict(rows)["RK4, 3 substeps (vv_substeps)"]
    ros = dict(rows)["ROS34PW2, creep-block J, 2 substeps (the suspension at 0.15)"]
    assert rk4 < 1e-8, rk4                                  # measured 4.0e-9
    assert ros > 1e-5, ros                                  # measured 2.3e-5: the product's check is 1e-6
