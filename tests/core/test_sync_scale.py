"""The bound-scale solvers of plan_synchronized on axes with a cap or friction (tmc_mujoco.core.sync_scale) and
the pieces' slope they iterate with (tmc_mujoco.core.limits.scale_slope), against independent references: central
differences of ``plan().duration`` of scaled models, a hand-solved case, and scipy's brentq on the planner."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tmc_mujoco import AxisModel, InvalidParameter
from tmc_mujoco.core import limits, sync_scale

EPS = np.finfo(float).eps
# every shape a plan with a cap or friction takes (the final arc alone is the hand-solved case below)
SHAPES = {"bang final", "bang bang final", "bang cruise final", "bang bang cruise final", "cruise final"}


def _duration(axis, x0, target, lam):
    """T* [s] of ``axis.scaled(bound_scale=lam)``, None where that model cannot be made or cannot plan x0."""
    try:
        m = axis.scaled(bound_scale=lam)
        return m.plan(x0, target).duration if m.is_feasible(x0[1]) else None
    except (InvalidParameter, ArithmeticError, ValueError):
        return None


def _limited_case(rng):
    """A random axis with a cap and/or friction, a state (at, beyond or under the cap, either direction, at
    rest), a target and a scale well above the friction's lowest."""
    a = float(rng.choice([-1.0, 0.0, 1.0])) * float(rng.uniform(0.1, 2.0))
    b = float(rng.uniform(0.3, 3.0)) * float(rng.choice([-1.0, 1.0]))
    u_max = float(rng.uniform(0.5, 3.0))
    u_min = -u_max if rng.random() < 0.4 else -float(rng.uniform(0.5, 3.0))
    v_max = float(rng.uniform(0.2, 1.5)) if rng.random() < 0.7 else math.inf
    with_friction = not math.isfinite(v_max) or rng.random() < 0.5
    coulomb = float(rng.uniform(0.05, 0.3)) * min(u_max, -u_min) if with_friction else 0.0
    axis = AxisModel(a, b, u_max, u_min, v_max=v_max, coulomb=coulomb)
    cap = v_max if math.isfinite(v_max) else 1.0
    v = float(rng.choice([0.0, cap, -cap, 1.5 * cap, rng.uniform(-cap, cap)]))
    lo, hi = axis.velocity_bounds
    v = min(max(v, 0.9 * lo), 0.9 * hi)
    lam_low = min(max(0.05, 2.0 * coulomb / min(u_max, -u_min), sync_scale.lambda_min(axis, v) * 1.2), 0.9)
    lam = math.exp(float(rng.uniform(math.log(lam_low), 0.0)))
    return axis, (float(rng.uniform(-2.0, 2.0)), v), float(rng.uniform(-1.0, 1.0)), lam


def test_slope_against_central_differences_of_the_planner():
    rng = np.random.default_rng(11)
    seen, worst = set(), 0.0
    for _ in range(1500):
        axis, x0, target, lam = _limited_case(rng)
        h = 1e-6
        ts = [_duration(axis, x0, target, lam * math.exp(k * h)) for k in (-1, 0, 1)]
        found = sync_scale.limited_plan(axis, *sync_scale._relative(x0[0], target), x0[1], lam)
        if None in ts or found is None or ts[1] == 0.0:
            continue
        shapes = [" ".join(p[5] for p in limits.pieces(sync_scale._scaled_limits(axis, lam * math.exp(k * h)),
                                                          x0[0] - target, x0[1])) for k in (-1, 1)]
        ax, raw, _ = found
        shape = " ".join(p[5] for p in raw)
        if shapes != [shape, shape]:
            continue  # a plan's shape changes within the difference step: no derivative to compare there
        fd = (ts[2] - ts[0]) / (2.0 * h)
        slope = limits.scale_slope(ax, raw)
        worst = max(worst, abs(slope - fd) / max(abs(fd), 1e-3 * ts[1]))
        seen.add(shape)
    assert seen == SHAPES
    assert worst <= 1e-6


def test_slope_of_the_final_arc_alone_by_hand():
    # a = 0, v = 1 m/s toward a target 0.2 m ahead, braking with A_neg - F = -2 - 0.5 m/s^2: on the curve
    # (Gamma = v^2/(2*(-2.5)) = -0.2 m), T = v/2.5 = 0.4 s; scaling the input's -2 by lambda gives
    # dT/dlog(lambda) = d(v/(2*lambda + 0.5))/dlog(lambda) at 1 = -2*v/2.5^2 = -0.32 s
    axis = AxisModel(0.0, 1.0, 2.0, -2.0, coulomb=0.5)
    ax, raw, t = sync_scale.limited_plan(axis, -0.2, 0.0, 1.0, 1.0)
    assert [p[5] for p in raw] == ["final"] and t == pytest.approx(0.4, rel=1e-15)
    assert limits.scale_slope(ax, raw) == pytest.approx(-0.32, rel=1e-14)


def test_limited_plan_is_the_scaled_models_plan_bitwise():
    # T*(lambda) the iteration sees is the duration of the plan plan_synchronized returns for that scale
    rng = np.random.default_rng(12)
    checked = 0
    for _ in range(800):
        axis, x0, target, lam = _limited_case(rng)
        if rng.random() < 0.3:
            lam = float(rng.uniform(0.0, 1.0))  # also below the friction's lowest scale
        t = _duration(axis, x0, target, lam)
        found = sync_scale.limited_plan(axis, *sync_scale._relative(x0[0], target), x0[1], lam)
        assert (found is None) == (t is None), (axis, x0, target, lam)
        if t is not None:
            assert found[2] == t
            checked += 1
    assert checked > 400


def _brentq_scale(axis, x0, target, t_sync):
    def f(s):
        t = _duration(axis, x0, target, math.exp(s))
        return 1.0 if t is None else math.log(t) - math.log(t_sync)

    lo = -1.0
    while f(lo) < 0.0:
        lo *= 2.0
    return math.exp(brentq(f, lo, 0.0, xtol=1e-15, rtol=4 * EPS))


def test_newton_on_limited_axes_against_brentq():
    rng = np.random.default_rng(13)
    n = 0
    while n < 120:
        axis, x0, target, _ = _limited_case(rng)
        own = _duration(axis, x0, target, 1.0)
        if not own or abs(x0[1]) > axis.v_max:
            # beyond the cap the plan brakes back to it with the extreme input, so weaker bounds can arrive sooner:
            # T*(lambda) is not monotone there (plan_synchronized says so), no root to compare
            continue
        t_sync = own * float(rng.uniform(1.05, 3.0))
        lam = sync_scale._newton_scale(axis, x0, target, t_sync, own, "x")
        if lam is None:  # friction bounds the slow-down of a moving axis: no root, which brentq confirms
            assert x0[1] != 0.0 and axis.coulomb
            t_edge = _duration(axis, x0, target, sync_scale.lambda_min(axis, x0[1]) * (1.0 + 1e-9))
            assert t_edge is not None and t_edge < t_sync
            continue
        assert lam == pytest.approx(_brentq_scale(axis, x0, target, t_sync), rel=1e-11)
        # to the conditioning of T*(lambda): an ulp of lambda moves T* by |d log T*/d log lambda| ulps
        ax, raw, t = sync_scale.limited_plan(axis, *sync_scale._relative(x0[0], target), x0[1], lam)
        cond = max(1.0, abs(limits.scale_slope(ax, raw)) / t)
        assert t == _duration(axis, x0, target, lam)
        assert abs(t - t_sync) <= 8 * EPS * cond * t_sync, (axis, x0, target, t_sync, cond)
        n += 1


def test_two_arc_scale_from_rest_is_the_square_law():
    # a = 0, no friction, from rest: T* ~ lambda^(-1/2), so lambda = (T*/T)^2 (1 m with |A| = 2: T* = sqrt(2) s)
    axis = AxisModel(0.0, 1.0, 2.0)
    assert sync_scale.two_arc_scale(axis, (0.0, 0.0), 1.0, 2.0) == pytest.approx(0.5, rel=1e-14)


def test_two_arc_scale_meets_t_sync_where_the_plan_is_two_arcs():
    rng = np.random.default_rng(14)
    two_arc = 0
    for _ in range(400):
        axis, x0, target, _ = _limited_case(rng)
        if rng.random() < 0.3:
            axis = AxisModel(axis.a, axis.b, axis.u_max, axis.u_min)  # damped or unstable, no cap or friction
        own = _duration(axis, x0, target, 1.0)
        if not own:
            continue
        t_sync = own * float(rng.uniform(1.05, 3.0))
        lam = sync_scale.two_arc_scale(axis, x0, target, t_sync)
        if lam is None or lam <= sync_scale.lambda_min(axis, x0[1]):
            continue
        plan = axis.scaled(bound_scale=lam).plan(x0, target)
        if [p.kind for p in plan.pieces] != ["bang", "final"]:
            continue  # the scale of another shape: the Newton iteration starts there and finds the root
        two_arc += 1
        assert plan.duration == pytest.approx(t_sync, rel=1e-12), (axis, x0, target, t_sync)
    assert two_arc > 100
