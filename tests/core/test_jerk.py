"""The rate-limited (third-order) planner, core/jerk.py, against references that share no code with it: hand-solved
double-integrator moves, Ruckig's jerk-limited durations (a = 0), the plan's own input integrated by the matrix
exponential of the 3-state plant (every a, caps, moving starts, asymmetric bounds, both signs of b), and a linear
program over piecewise-linear inputs on a grid (damped and unstable axes): nothing faster is feasible, and the grid
optimum lies within 3 steps above T*."""

from __future__ import annotations

import math

import numpy as np
import pytest
from jerk_refs import integrate, lp_feasible, lp_min_steps, ruckig_peak_speed, ruckig_trajectory
from scipy.linalg import expm

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.jerk import plan_rate_limited
from tmc_mujoco.errors import InfeasibleStateError, InvalidParameter


def random_case(rng, a_choice=(-1.0, 0.0, 1.0)):
    """``(model, x0, target, u0, rate, cap)`` over the claimed space: a of every sign, b of both signs, asymmetric
    bounds, caps or none, moving starts and nonzero start inputs."""
    a = float(rng.choice(a_choice)) * float(rng.uniform(0.1, 2.5))
    b = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 2.5))
    model = AxisModel(a, b, float(rng.uniform(0.5, 2.0)), float(-rng.uniform(0.5, 2.0)))
    cap = math.inf if rng.random() < 0.5 else float(rng.uniform(0.2, 1.5))
    v = float(rng.uniform(-1.0, 1.0) * min(cap, 0.4 if a > 0 else 1.5)) if rng.random() < 0.6 else 0.0
    u0 = float(rng.uniform(model.u_min, model.u_max)) * (0.5 if a > 0 else 1.0) if rng.random() < 0.6 else 0.0
    target = float(rng.uniform(-1.0, 1.0)) if rng.random() < 0.3 else 0.0
    return model, (float(rng.uniform(-2.5, 2.5)), v), target, u0, float(rng.uniform(0.3, 5.0)), cap


def plan_case(model, x0, target, u0, rate, cap):
    return plan_rate_limited(model, x0, target, rate, u0=u0, v_max=None if math.isinf(cap) else cap)


def plan_or_none(model, x0, target, u0, rate, cap):
    """The plan, or None where the start is refused (checked against the LP and Ruckig in their own tests)."""
    try:
        return plan_case(model, x0, target, u0, rate, cap)
    except InfeasibleStateError:
        return None


# --- hand-solved double-integrator moves ------------------------------------------------------------------------


def test_rest_to_rest_without_holds_is_four_equal_ramps():
    # c rises to J*tau, falls to -J*tau, rises to 0; the distance is 2*J*tau^3
    plan = plan_rate_limited(AxisModel(0.0, 1.0, 100.0), (-1.0, 0.0), 0.0, u_rate=1.0)
    assert plan.duration == pytest.approx(4.0 * 0.5 ** (1.0 / 3.0), rel=1e-14)
    assert [p.kind for p in plan.phases] == ["ramp"] * 3


def test_rest_to_rest_with_acceleration_holds():
    # A = J = 1: ramps of 1 s, holds of t_a: peak speed 1 + t_a, distance (1 + t_a)(2 + t_a) = 10
    t_a = (-3.0 + math.sqrt(41.0)) / 2.0
    plan = plan_rate_limited(AxisModel(0.0, 1.0, 1.0), (0.0, 0.0), 10.0, u_rate=1.0)
    assert plan.duration == pytest.approx(2.0 * (2.0 + t_a), rel=1e-14)
    assert [p.kind for p in plan.phases] == ["ramp", "hold", "ramp", "hold", "ramp"]


def test_rest_to_rest_with_a_cruise():
    # J = 1, V = 1: 2 s to reach the cap and 2 s to stop, 1 m each; 8 m at the cap
    plan = plan_rate_limited(AxisModel(0.0, 1.0, 10.0), (0.0, 0.0), 10.0, u_rate=1.0, v_max=1.0)
    assert plan.duration == pytest.approx(12.0, rel=1e-14)
    assert [p.kind for p in plan.phases] == ["ramp", "ramp", "cruise", "ramp", "ramp"]


@pytest.mark.parametrize("distance", [1e-300, 1e-30])
def test_hand_solved_tiny_moves(distance):
    # far below the bound (A = 1e6 would need 2e18 m): four ramps, 4*(d/(2J))^(1/3)
    plan = plan_rate_limited(AxisModel(0.0, 1.0, 1e6), (0.0, 0.0), distance, u_rate=1.0)
    assert plan.duration == pytest.approx(4.0 * (distance / 2.0) ** (1.0 / 3.0), rel=1e-13)


@pytest.mark.parametrize("distance", [1e30, 1e100])
def test_hand_solved_long_moves(distance):
    # A = J = 1: ramps of 1 s around holds of t_a, (1 + t_a)(2 + t_a) = d
    t_a = (-3.0 + math.sqrt(1.0 + 4.0 * distance)) / 2.0
    plan = plan_rate_limited(AxisModel(0.0, 1.0, 1.0), (0.0, 0.0), distance, u_rate=1.0)
    assert plan.duration == pytest.approx(2.0 * (2.0 + t_a), rel=1e-13)


@pytest.mark.parametrize("a", [-2.0, 0.0, 1.5])
@pytest.mark.parametrize("b", [0.7, -1.3])
def test_a_start_on_the_last_ramp_takes_that_ramp(a, b):
    # the state tau before rest under the last ramp (rate r), by the matrix exponential run backward: one ramp, tau
    tau, r = 0.6, 1.0 if b > 0 else -1.0
    m = np.zeros((4, 4))
    m[0, 1], m[1, 1], m[1, 2], m[2, 3] = 1.0, a, b, 1.0
    x1, x2, u0, _ = expm(-m * tau) @ np.array([0.0, 0.0, 0.0, r])
    plan = plan_rate_limited(AxisModel(a, b, 1.0), (x1, x2), 0.0, u_rate=1.0, u0=u0)
    assert plan.duration == pytest.approx(tau, rel=1e-9)


# --- Ruckig (a = 0) ----------------------------------------------------------------------------------------------


def _ruckig_agrees(rng, n):
    checked = 0
    for _ in range(n):
        model, x0, target, u0, rate, cap = random_case(rng, (0.0,))
        traj = ruckig_trajectory(x0[0] - target, x0[1], model.b * u0, model.acc_pos, model.acc_neg,
                                 abs(model.b) * rate, cap)
        if math.isfinite(cap) and ruckig_peak_speed(traj, 401) > cap * (1 + 1e-9):
            # Ruckig's best crosses the cap (it brakes back into it): no admissible plan, the planner refuses
            with pytest.raises(InfeasibleStateError, match="keeps"):
                plan_case(model, x0, target, u0, rate, cap)
            continue
        ours = plan_case(model, x0, target, u0, rate, cap).duration
        assert abs(ours - traj.duration) <= 1e-9 * traj.duration, (model, x0, target, u0, rate, cap)
        checked += 1
    return checked


def test_ruckig_jerk_limited_durations():
    pytest.importorskip("ruckig")
    assert _ruckig_agrees(np.random.default_rng(7), 80) > 65


@pytest.mark.slow
def test_ruckig_jerk_limited_durations_sweep():
    pytest.importorskip("ruckig")
    assert _ruckig_agrees(np.random.default_rng(8), 2000) > 1800


# --- the plan's own input through the plant ----------------------------------------------------------------------


def _check_through_plant(plan, model, x0, target, u0, rate, cap):
    """The plan's phases (rates and durations only) run through the plant from the start, and each phase from its
    own start state. An unstable axis run forward amplifies a rounding of the input by ``e^(a*T)`` (a cruise's
    ``u = -a*v/b`` holds the velocity only to an ulp), so the run from the start gets that much more room."""
    durations = [p.duration for p in plan.phases]
    rates = [p.rate for p in plan.phases]
    times = np.linspace(0.0, plan.duration, 61)
    ends, at = integrate(model.a, model.b, x0, u0, rates, durations, list(times))
    # the excursion sets the size of the rounding (a slow rate from a fast start can overshoot by km)
    scale = 1.0 + max(abs(p.x0[0] - target) + abs(p.x0[1]) * p.duration for p in plan.phases)
    tol = 1e-9 * scale + 1e-15 * scale * math.exp(max(model.a, 0.0) * plan.duration)
    assert abs(ends[-1][0] - target) <= tol and abs(ends[-1][1]) <= tol and abs(ends[-1][2]) <= 1e-9
    assert all(abs(r) in (0.0, rate) for r in rates)
    # each phase from its own start reaches the next one's start (the target at rest after the last)
    nexts = [(p.x0[0], p.x0[1], p.u) for p in plan.phases[1:]] + [(target, 0.0, 0.0)]
    for p, nxt in zip(plan.phases, nexts, strict=True):
        end, _ = integrate(model.a, model.b, p.x0, p.u, [p.rate], [p.duration])
        np.testing.assert_allclose(end[0], nxt, atol=1e-9 * scale)
    assert plan.phases[0].x0 == x0 and plan.phases[0].u == u0
    us = np.array([p.u for p in plan.phases])
    assert np.all(us <= model.u_max) and np.all(us >= model.u_min)
    assert np.max(np.abs(at[:, 1])) <= cap * (1 + 1e-9) + tol
    np.testing.assert_allclose(plan.state_at(times), at[:, :2], atol=tol)
    np.testing.assert_allclose(plan.control_at(times[:-1]), at[:-1, 2], atol=1e-9)
    np.testing.assert_allclose(plan.acceleration_at(times[:-1]), model.a * at[:-1, 1] + model.b * at[:-1, 2],
                               atol=10 * tol)
    assert tuple(plan.state_at(plan.duration)) == (target, 0.0)
    mids = np.array([p.start + 0.5 * p.duration for p in plan.phases])
    np.testing.assert_array_equal(plan.rate_at(mids), rates)


def test_plan_through_the_plant_over_the_parameter_space():
    rng = np.random.default_rng(11)
    planned = 0
    for _ in range(40):
        case = random_case(rng)
        plan = plan_or_none(*case)
        if plan is not None:
            _check_through_plant(plan, *case)
            planned += 1
    assert planned > 32


@pytest.mark.slow
def test_plan_through_the_plant_sweep():
    rng = np.random.default_rng(12)
    for _ in range(800):
        case = random_case(rng)
        plan = plan_or_none(*case)
        if plan is not None:
            _check_through_plant(plan, *case)


def test_mirrored_moves_take_the_same_time():
    # x -> -x, u -> -u with the bounds swapped is the same problem; so is b -> -b with u -> -u
    rng = np.random.default_rng(31)
    for _ in range(20):
        model, x0, target, u0, rate, cap = random_case(rng)
        plan = plan_or_none(model, x0, target, u0, rate, cap)
        mirrored = AxisModel(model.a, model.b, -model.u_min, -model.u_max)
        flipped = AxisModel(model.a, -model.b, -model.u_min, -model.u_max)
        for other, start, goal in ((mirrored, (-x0[0], -x0[1]), -target), (flipped, x0, target)):
            twin = plan_or_none(other, start, goal, -u0, rate, cap)
            assert (plan is None) == (twin is None)
            if plan is not None:
                assert twin.duration == pytest.approx(plan.duration, rel=1e-12)


# --- the second-order planner as the limit R -> inf ----------------------------------------------------------------


def _second_order_limit(rng, n):
    """T*(R) of the rate-limited plan decreases with R towards the second-order T* of AxisModel.plan (its own code,
    core/planner.py and core/limits.py), like 1/R, and never below it (a rate limit only removes inputs)."""
    for _ in range(n):
        a = float(rng.choice([-1.0, 0.0, 1.0])) * float(rng.uniform(0.05, 4.0))
        b = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 3.0))
        u_max, u_min = float(rng.uniform(0.5, 2.0)), -float(rng.uniform(0.5, 2.0))
        cap = math.inf if rng.random() < 0.5 else float(rng.uniform(0.2, 1.5))
        x0 = (float(rng.uniform(-3.0, 3.0)), 0.0 if a > 0 else float(rng.uniform(-1.0, 1.0)) * min(cap, 1.0))
        t2 = AxisModel(a, b, u_max, u_min, v_max=cap).plan(x0).duration
        t3 = [plan_rate_limited(AxisModel(a, b, u_max, u_min), x0, 0.0, r, v_max=None if math.isinf(cap) else cap)
              .duration for r in (1.0, 10.0, 1e3, 1e4)]
        assert t2 * (1 - 1e-12) <= t3[-1] and all(x >= y * (1 - 1e-12) for x, y in zip(t3, t3[1:], strict=False))
        assert t3[-1] - t2 <= 0.15 * (t3[-2] - t2) + 1e-9 * t2, (a, b, u_max, u_min, cap, x0, t2, t3)


def test_second_order_is_the_limit_of_a_fast_rate():
    _second_order_limit(np.random.default_rng(21), 15)


@pytest.mark.slow
def test_second_order_is_the_limit_of_a_fast_rate_sweep():
    _second_order_limit(np.random.default_rng(22), 400)


# --- the linear program on a grid -------------------------------------------------------------------------------


def _lp_brackets(model, x0, target, u0, rate, cap, steps=400):
    t_star = plan_case(model, x0, target, u0, rate, cap).duration
    h = t_star / steps
    args = (model.a, model.b, model.u_min, model.u_max, rate, x0, u0, target, h)
    assert not lp_feasible(*args, steps - 1, cap)  # one step less than T*: nothing is that fast
    n = lp_min_steps(*args, steps, steps + 3, cap)
    assert n is not None  # the grid optimum is within 3 steps above T*


@pytest.mark.parametrize("case", [
    (AxisModel(-1.2, 0.8, 1.5, -0.7), (-1.0, 0.3), 0.0, 0.4, 2.0, math.inf),
    (AxisModel(0.8, -1.1, 1.0, -1.6), (0.0, 0.0), 1.2, 0.0, 3.0, math.inf),
    (AxisModel(-0.4, 1.0, 1.0), (2.0, -0.5), 0.5, -0.6, 0.8, math.inf),
])
def test_lp_on_a_grid_brackets_the_damped_and_unstable_optimum(case):
    _lp_brackets(*case)


@pytest.mark.slow
def test_lp_on_a_grid_sweep_with_caps():
    rng = np.random.default_rng(13)
    checked = 0
    while checked < 25:
        model, x0, target, u0, rate, cap = random_case(rng, (-1.0, 1.0))
        if plan_or_none(model, x0, target, u0, rate, cap) is None:
            assert not lp_feasible(model.a, model.b, model.u_min, model.u_max, rate, x0, u0, target, 0.05, 400, cap)
            continue
        _lp_brackets(model, x0, target, u0, rate, cap)
        checked += 1


# --- refusals and edges ------------------------------------------------------------------------------------------


def test_unstable_start_beyond_reach_is_refused_and_the_lp_agrees():
    model = AxisModel(1.0, 1.0, 1.0)
    with pytest.raises(InfeasibleStateError, match="no input with"):
        plan_rate_limited(model, (0.0, 0.9), 0.0, 1.0)
    assert not lp_feasible(1.0, 1.0, -1.0, 1.0, 1.0, (0.0, 0.9), 0.0, 0.0, 0.05, 400)


@pytest.mark.parametrize("kwargs, match", [
    ({"u_rate": 0.0}, "u_rate must be > 0"),
    ({"u_rate": -1.0}, "u_rate must be > 0"),
    ({"u_rate": math.nan}, "u_rate must be a finite number"),
    ({"u0": 1.5}, r"u0 = 1.5 must lie in \[u_min, u_max\]"),
    ({"v_max": 0.0}, "v_max must be > 0"),
    ({"v_max": 0.1}, r"exceeds v_max"),
    ({"state": (0.0,)}, "state must be a pair"),
    ({"state": (math.inf, 0.0)}, "state.0. must be a finite number"),
])
def test_bad_input_is_one_line(kwargs, match):
    args = {"state": (0.0, 0.2), "u_rate": 1.0} | kwargs
    with pytest.raises(InvalidParameter, match=match) as err:
        plan_rate_limited(AxisModel(-1.0, 1.0, 1.0), args.pop("state"), 0.0, **args)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("a, x1, rate", [(0.0, 1.0, 1e-300), (-1.0, 1e16, 1.0), (1.0, -1e16, 1.0)])
def test_moves_double_precision_does_not_resolve_are_refused(a, x1, rate):
    with pytest.raises(InvalidParameter, match="resolves in double precision") as err:
        plan_rate_limited(AxisModel(a, 1.0, 1.0), (x1, 0.0), 0.0, rate)
    assert "\n" not in str(err.value)


def test_friction_is_refused():
    with pytest.raises(InvalidParameter, match="frictionless axis"):
        plan_rate_limited(AxisModel(0.0, 1.0, 1.0, coulomb=0.2), (0.0, 0.0), 1.0, 1.0)


def test_at_the_target_at_rest_with_hold_input_is_empty_and_with_another_input_is_not():
    model = AxisModel(-1.0, 2.0, 1.0)
    empty = plan_rate_limited(model, (0.5, 0.0), 0.5, 1.0)
    assert empty.duration == 0.0 and empty.phases == ()
    assert tuple(empty.state_at(1.0)) == (0.5, 0.0)
    moved = plan_rate_limited(model, (0.5, 0.0), 0.5, 1.0, u0=0.5)
    assert moved.duration > 0.0
    _check_through_plant(moved, model, (0.5, 0.0), 0.5, 0.5, 1.0, math.inf)
