"""AxisModel's rate hook: ``u_rate`` makes plan() the third-order plan; without it nothing changes."""

import math

import pytest

from tmc_mujoco.core.axis import AxisModel, MinTimePlan
from tmc_mujoco.core.jerk import RateLimitedPlan
from tmc_mujoco.errors import InvalidParameter


def test_double_integrator_rest_to_rest_by_hand():
    # a = 0, the bound never reached: jerk +J, -J, +J for t1, 2*t1, t1 with D = 2*J*t1^3, so T = 4*(D/(2J))^(1/3)
    axis = AxisModel(0.0, 2.0, 10.0, u_rate=1.0)
    plan = axis.plan((0.0, 0.0), 1.0)
    assert isinstance(plan, RateLimitedPlan)
    t1 = (1.0 / (2.0 * 2.0)) ** (1.0 / 3.0)
    assert 2.0 * t1 < 20.0  # the peak acceleration J*t1 stays below b*u_max: the case is the hand-solved one
    assert plan.duration == pytest.approx(4.0 * t1, rel=1e-12)


def test_start_input_reaches_the_planner():
    # at rest on the target with a nonzero input the move is not empty: the input has to ramp back to the hold
    axis = AxisModel(0.0, 1.0, 5.0, u_rate=2.0)
    plan = axis.plan((0.0, 0.0), 0.0, u0=1.0)
    assert plan.u0 == 1.0 and plan.control_at(0.0) == 1.0
    assert plan.duration > 1.0 / 2.0  # at least the time to ramp the input from 1 to 0 at rate 2
    assert axis.plan((0.0, 0.0), 0.0).duration == 0.0


def test_without_rate_the_second_order_plan():
    axis = AxisModel(-0.8, 1.0, 1.0, -0.6)
    plan = axis.plan((0.1, 0.2), 1.0)
    assert isinstance(plan, MinTimePlan)
    assert axis.u_rate is None
    assert plan.duration == AxisModel(-0.8, 1.0, 1.0, -0.6).plan((0.1, 0.2), 1.0, u0=0.0).duration


def test_a_start_input_needs_a_rate():
    with pytest.raises(InvalidParameter, match=r"^u0 = 0.5: a start input needs u_rate"):
        AxisModel(-0.8, 1.0, 1.0).plan((0.0, 0.0), 1.0, u0=0.5)


@pytest.mark.parametrize("rate", [0.0, -1.0, math.nan, math.inf])
def test_rate_refused(rate):
    with pytest.raises(InvalidParameter, match="u_rate"):
        AxisModel(-0.8, 1.0, 1.0, u_rate=rate)


def test_friction_refused_by_the_planner():
    axis = AxisModel(-0.8, 1.0, 1.0, coulomb=0.1, u_rate=4.0)
    with pytest.raises(InvalidParameter, match="rate-limited plans need a frictionless axis"):
        axis.plan((0.0, 0.0), 1.0)


def test_u0_outside_bounds_refused():
    with pytest.raises(InvalidParameter, match=r"u0 = 2.0 must lie in \[u_min, u_max\]"):
        AxisModel(-0.8, 1.0, 1.0, u_rate=4.0).plan((0.0, 0.0), 1.0, u0=2.0)


@pytest.mark.parametrize("kw", [{}, {"a_scale": 2.0}, {"bound_scale": 0.5}])
def test_scaled_keeps_the_rate(kw):
    axis = AxisModel(-0.8, 1.0, 1.0, -0.6, v_max=0.5, u_rate=4.0)
    assert axis.scaled(**kw).u_rate == 4.0
    assert AxisModel(-0.8, 1.0, 1.0, -0.6, u_rate=4.0).scaled(**kw).u_rate == 4.0


def test_cap_and_asymmetric_bounds_through_the_hook():
    axis = AxisModel(-0.8, 1.0, 1.0, -0.6, v_max=0.5, u_rate=4.0)
    plan = axis.plan((0.0, 0.0), 1.0)
    assert plan.v_max == 0.5
    t = [i * plan.duration / 200 for i in range(201)]
    assert max(abs(plan.state_at(t)[:, 1])) <= 0.5 * (1 + 1e-12)
    assert plan.state_at(plan.duration) == pytest.approx([1.0, 0.0], abs=1e-12)
