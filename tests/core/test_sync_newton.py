"""plan_synchronized's fast paths (the closed form from rest, Newton on log lambda with the plan's sensitivity)
against independent references: the double integrator's lambda = (T*/T)^2, scipy's brentq on T*(lambda) = T_sync
from the planner, and finite differences of the planner for the sensitivity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmc_mujoco import AxisModel, plan_synchronized
from tmc_mujoco.core.arcs import phi1_f

optimize = pytest.importorskip("scipy.optimize")


def _reference_scale(axis, x0, target, t_sync):
    """lambda with T*(lambda) = t_sync, by brentq on the planner (not the synchronizer)."""

    def f(s):
        m = axis.scaled(bound_scale=math.exp(s))
        if not m.is_feasible(x0[1]):
            return 1.0
        return math.log(m.plan(x0, target).duration) - math.log(t_sync)

    lo = -1.0
    while f(lo) < 0.0:
        lo *= 2.0
    return math.exp(optimize.brentq(f, lo, 0.0, xtol=1e-15, rtol=4 * np.finfo(float).eps))


def test_double_integrator_from_rest_is_the_square_law():
    axes = [AxisModel(0.0, 1.0, 2.0), AxisModel(0.0, 1.0, 2.0, -0.5), AxisModel(0.0, 3.0, 1.0)]
    x0s, targets = [(0.0, 0.0), (0.2, 0.0), (-0.1, 0.0)], [1.0, -0.3, 0.2]
    p = plan_synchronized(axes, x0s, targets)
    for i in range(len(axes)):
        if i != p.slowest:  # T* scales like lambda^(-1/2) for the double integrator from rest
            assert p.scales[i] == pytest.approx((p.own_times[i] / p.t_sync) ** 2, rel=1e-14)
            assert p.plans[i].duration == pytest.approx(p.t_sync, rel=1e-14)


@pytest.mark.parametrize("moving", [False, True])
def test_random_axes_against_brentq_on_the_planner(moving):
    rng = np.random.default_rng(7 + moving)
    worst = 0.0
    for _ in range(60):
        axes = [AxisModel(float(rng.uniform(-3.0, 0.8)), float(rng.uniform(0.2, 3.0) * rng.choice([-1, 1])),
                          float(rng.uniform(0.5, 5.0)), -float(rng.uniform(0.5, 5.0))) for _ in range(3)]
        x0s = [(float(rng.uniform(-1, 1)), float(rng.uniform(-0.2, 0.2)) if moving else 0.0) for _ in range(3)]
        targets = [float(rng.uniform(-1, 1)) for _ in range(3)]
        p = plan_synchronized(axes, x0s, targets)
        for i, axis in enumerate(axes):
            if p.scales[i] == 1.0:
                continue
            ref = _reference_scale(axis, x0s[i], targets[i], p.t_sync)
            worst = max(worst, abs(p.scales[i] - ref) / ref)
            assert p.plans[i].duration == pytest.approx(p.t_sync, rel=1e-12)
    assert worst <= 1e-12


def test_sensitivity_of_t_star_to_the_bound_scale():
    # d log T*/d log lambda = (xi + v t1 phi1(a t1)) / (T* v_s), against central differences of the planner
    rng = np.random.default_rng(3)
    for _ in range(200):
        axis = AxisModel(float(rng.uniform(-3, 1)), float(rng.uniform(0.2, 3)), float(rng.uniform(0.5, 4)),
                         -float(rng.uniform(0.5, 4)))
        x0, target = (float(rng.uniform(-1, 1)), float(rng.uniform(-0.2, 0.2))), float(rng.uniform(-1, 1))
        lam, h = math.exp(rng.uniform(-2, 0)), 1e-5
        models = [axis.scaled(bound_scale=lam * math.exp(k * h)) for k in (-1, 0, 1)]
        if not all(m.is_feasible(x0[1]) for m in models):
            continue
        lo, mid, hi = (m.plan(x0, target) for m in models)
        fd = (math.log(hi.duration) - math.log(lo.duration)) / (2 * h)
        t1, (_, v_s) = mid.switch_time, mid.switch_state
        slope = ((x0[0] - target) + x0[1] * t1 * phi1_f(axis.a * t1)) / (mid.duration * v_s)
        assert slope == pytest.approx(fd, rel=1e-6, abs=1e-8)


# --- the undamped closed form (a = 0, moving starts) -------------------------------------------------------------


def _undamped_triples(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        axes = [AxisModel(0.0, float(rng.uniform(0.5, 3.0)) * (1 if rng.random() < 0.7 else -1),
                          float(rng.uniform(0.5, 3.0)), -float(rng.uniform(0.5, 3.0))) for _ in range(3)]
        x0s = [(float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)) if rng.random() < 0.8 else 0.0)
               for _ in range(3)]
        yield axes, x0s, [float(t) for t in rng.uniform(-1, 1, 3)]


@pytest.mark.parametrize("seed", range(4))
def test_undamped_scales_against_brentq_and_the_plans_reach_the_targets(seed):
    """Moving starts on undamped axes (either sign of b, asymmetric bounds): each stretched axis's scale is brentq's
    root of T*(lambda) = T_sync on the planner, and scipy, integrating the plan's inputs, arrives at the target at
    rest at T_sync."""
    from scipy.integrate import solve_ivp

    for axes, x0s, targets in _undamped_triples(10, seed):
        sp = plan_synchronized(axes, x0s, targets)
        for axis, x0, target, lam, plan in zip(axes, x0s, targets, sp.scales, sp.plans, strict=True):
            if lam == 1.0:
                continue
            assert lam == pytest.approx(_reference_scale(axis, x0, target, sp.t_sync), rel=1e-12)
            assert plan.duration == pytest.approx(sp.t_sync, rel=1e-14)
            y = list(x0)
            for q in plan.pieces:
                y = solve_ivp(lambda _t, s, acc=axis.b * q.u: [s[1], acc], (0.0, q.duration), y,
                              rtol=1e-12, atol=1e-13).y[:, -1].tolist()
            assert y == pytest.approx([target, 0.0], abs=1e-8)
            assert max(abs(u) for u in plan.control_at(np.linspace(0, plan.duration, 50))) <= max(
                abs(axis.u_max), abs(axis.u_min)) * lam * (1 + 1e-15)


def test_double_integrator_fast_path_is_bitwise_the_general_solve():
    from tmc_mujoco.core import planner

    rng = np.random.default_rng(5)
    taken = 0
    for _ in range(20000):
        p, n = float(rng.uniform(0.1, 5.0)), -float(rng.uniform(0.1, 5.0))
        if rng.random() < 0.3:
            n = -p
        xi = float(rng.uniform(-3, 3)) * 10.0 ** float(rng.integers(-6, 7))
        v = [float(rng.uniform(-3, 3)), 0.0, -0.0][int(rng.integers(0, 3)) if rng.random() < 0.2 else 0]
        if rng.random() < 0.05:  # next to the curve: the fast path declines
            xi = v * v / (2.0 * (p if v < 0 else n)) * (1.0 + 1e-12)
        fast = planner._double_integrator_one(0.0, p, n, xi, v)
        if fast is None:
            continue
        taken += 1
        general = planner._solve_one(0.0, p, n, xi, v, 0.0)
        assert [math.copysign(1.0, x) for x in fast] == [math.copysign(1.0, x) for x in general]
        assert fast == general
    assert taken > 15000
