"""PathController on one-tick maps, without MuJoCo: the controller is built as the run builds it (the line planned
tick-aligned on the maps' continuous twins) and the maps are stepped here, by their six numbers.

Expected values: the two-tick deadbeat solved by hand on maps with small exact entries (the 2x2 system
``[[gamma + alpha*delta, gamma], [beta*delta, delta]] @ [u0, u1] = residual``), the goal at rest in the plan's tick
count, the exact zero-order hold (whose plan coordinates are the state itself: lead 0, kappa 1) tracked on the plan at
every tick after the first two, and the bounds (an input that was clipped sits on its bound; the plan's are 3e-4
inside).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmc_mujoco.control.path import PathController
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap


def step(tm: TickMap, x: float, v: float, u: float) -> tuple[float, float]:
    """One tick of a frictionless map, from its definition."""
    return x + tm.alpha * v + tm.gamma * u + tm.c1, tm.beta * v + tm.delta * u + tm.c2


def step_sliding(tm: TickMap, x: float, v: float, u: float, sigma: float) -> tuple[float, float]:
    """One tick sliding with velocity sign ``sigma``: the friction is the input offset ``sigma*|c|*sgn(delta)``."""
    return step(tm, x, v, u - sigma * math.copysign(tm.coulomb, tm.delta))


def euler_map(a: float, b: float, h: float) -> TickMap:
    """Semi-implicit Euler of x'' = a*x' + b*u: v+ = (1 + h*a)*v + h*b*u, then x+ = x + h*v+ (MuJoCo's Euler family)."""
    return TickMap(h, h * (1.0 + h * a), 1.0 + h * a, h * h * b, h * b)


def controller(models, maps, start, goal, h):
    """The controller and the plan it made, as the run makes it: the line on the maps' continuous twins, with each
    axis's friction in its bounds, tick-aligned."""
    ctl = PathController(models, h, (start, goal), maps)
    (line,) = ctl.plan.segments  # a line is a one-segment path
    return ctl, line


@pytest.mark.parametrize(("alpha", "beta", "gamma", "delta", "x0", "v0", "goal", "u0", "u1"), [
    # the double integrator's exact hold at h = 1: x2 = 1.5*u0 + 0.5*u1, v2 = u0 + u1
    (1.0, 1.0, 0.5, 1.0, 0.0, 0.0, 1.0, 1.0, -1.0),
    # a damped map: x2 = 1.25*u0 + 0.25*u1 = 1, v2 = 0.5*u0 + u1 = 0
    (1.0, 0.5, 0.25, 1.0, 0.0, 0.0, 1.0, 8.0 / 9.0, -4.0 / 9.0),
    # moving away from the goal: unforced, x = 1.5, v = 0.25 after two ticks, so 1.25*u0 + 0.25*u1 = -2.5 and
    # 0.5*u0 + u1 = -0.25
    (1.0, 0.5, 0.25, 1.0, 0.0, 1.0, -1.0, -13.0 / 6.0, 5.0 / 6.0),
    # delta < 0 (the input pushes backwards): x2 = (0.5 - 4)*u0 + 0.5*u1 = 3, v2 = 0.25*(-2)*u0 - 2*u1 = 0
    (2.0, 0.25, 0.5, -2.0, 0.0, 0.0, 3.0, -24.0 / 29.0, 6.0 / 29.0),
])
def test_the_deadbeat_pair_lands_on_its_map_in_two_ticks(alpha, beta, gamma, delta, x0, v0, goal, u0, u1):
    """The deadbeat onto a reference at rest two ticks ahead: the first input is the hand-solved pair's first; after
    it, the deadbeat from the new state gives the pair's second, and the state is the goal at rest."""
    tm = TickMap(1.0, alpha, beta, gamma, delta)
    model = AxisModel(math.log(beta), 1.0, 100.0, -100.0)
    ctl = PathController([model], 1.0, ((goal - 1.0,), (goal,)), [tm])
    first = ctl._deadbeat([x0], [v0], [(goal, 0.0)])[0]
    x, v = step(tm, x0, v0, first)
    # one tick later the reference is still the goal at rest: the pair's second input is the first of the new pair
    second = ctl._deadbeat([x], [v], [(goal, 0.0)])[0]
    x, v = step(tm, x, v, second)
    assert (first, second) == pytest.approx((u0, u1), rel=1e-14, abs=1e-14)
    assert (x, v) == pytest.approx((goal, 0.0), abs=1e-14)


CASES = {
    # one drift (a = -2) for both axes, b of either sign: a line's inputs are then constant on each arc
    "same_drift": ([AxisModel(-2.0, 1.0, 3.0, -2.0), AxisModel(-2.0, -0.5, 4.0, -4.0)],
                   lambda h: [TickMap.zero_order_hold(-2.0, 1.0, h), TickMap.zero_order_hold(-2.0, -0.5, h)]),
    # exact holds of a damped and a double-integrator axis (lead 0, kappa 1: the plan's state is the map's)
    "zoh": ([AxisModel(-2.0, 1.0, 3.0, -2.0), AxisModel(0.0, 0.5, 4.0, -4.0)],
            lambda h: [TickMap.zero_order_hold(-2.0, 1.0, h), TickMap.zero_order_hold(0.0, 0.5, h)]),
    # an unstable axis (a > 0) beside a damped one with b < 0
    "unstable": ([AxisModel(0.8, 1.0, 2.0, -3.0), AxisModel(-1.0, -2.0, 1.5, -1.5)],
                 lambda h: [TickMap.zero_order_hold(0.8, 1.0, h), TickMap.zero_order_hold(-1.0, -2.0, h)]),
    # MuJoCo's Euler family: positions moved with the new velocity (lead about h/2)
    "euler": ([AxisModel(-2.0, 1.0, 3.0, -2.0), AxisModel(0.0, 0.5, 4.0, -4.0)],
              lambda h: [euler_map(-2.0, 1.0, h), euler_map(0.0, 0.5, h)]),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize(("start", "goal"), [((0.0, 0.0), (0.3, -0.2)), ((0.1, 0.2), (-0.25, 0.05))])
def test_a_line_lands_in_its_tick_count_within_the_bounds(case, start, goal):
    """From rest at the start: the goal at rest after exactly the plan's ticks, no input clipped (each 3e-4 inside
    its bound, as the plan's), no re-plan. On exact holds of one drift the state is the plan's at every tick after
    the first two, hence on the line. With two drifts a non-binding axis needs an input that varies within a tick
    (``u_i ~ d_i*(a_j - a_i)*s'/b_i``), which a held input cannot give: the state at a tick is then off the plan by
    up to ``h^3/6*|a_i - a_j|*max|s''|`` (measured 0.1-0.2 of that), and lands exactly all the same."""
    h = 0.01
    models, make_maps = CASES[case]
    maps = make_maps(h)
    ctl, plan = controller(models, maps, start, goal, h)
    n = round(plan.duration / h)
    assert abs(plan.duration - n * h) <= 1e-9 * h  # tick-aligned
    xs, vs = list(start), [0.0, 0.0]
    d = np.subtract(goal, start) / np.linalg.norm(np.subtract(goal, start))
    acc = np.abs(plan.path_at(np.linspace(0.0, plan.duration, 4001))[:, 2]).max()
    spread = abs(models[0].a - models[1].a)
    for k in range(n + 20):
        us = ctl(k * h, xs, vs)
        for m, u in zip(models, us, strict=True):
            assert m.u_min * (1 - 1e-4) <= u <= m.u_max * (1 - 1e-4), (k, u)
        for i, tm in enumerate(maps):
            xs[i], vs[i] = step(tm, xs[i], vs[i], us[i])
        if case != "euler" and k >= 1 and k + 1 <= n:
            ref = plan.state_at((k + 1) * h)
            off = np.subtract(xs, start) - (np.subtract(xs, start) @ d) * d
            if case == "same_drift":
                np.testing.assert_allclose(xs, ref[:, 0], rtol=0, atol=1e-12)
                np.testing.assert_allclose(vs, ref[:, 1], rtol=0, atol=1e-11)
                assert np.linalg.norm(off) <= 1e-12
            else:
                assert np.abs(np.subtract(xs, ref[:, 0])).max() <= h**3 / 6 * spread * acc
        if k + 1 == n - 1:  # one tick early it is not there yet (on Euler the position is: v+ = 0 keeps x)
            assert max(abs(v) for v in vs) > 1e-6
        if k + 1 >= n:
            np.testing.assert_allclose(xs, goal, atol=1e-12)
            np.testing.assert_allclose(vs, 0.0, atol=1e-11)
    assert ctl.replans == 0


def test_dry_friction_is_in_the_inputs_and_the_line_lands():
    """Coulomb friction on an exact hold (no soft band): the plan is on the bounds less the friction offset of each
    axis's direction, so each input is the plan's plus sigma*|c|*sgn(delta); the axes land at the plan's tick."""
    h = 0.01
    models = [AxisModel(-2.0, 1.0, 3.0, -2.0, coulomb=0.4), AxisModel(0.0, -0.5, 4.0, -4.0, coulomb=0.5)]
    maps = [TickMap.zero_order_hold(m.a, m.b, h, coulomb=m.coulomb) for m in models]
    start, goal = (0.0, 0.0), (0.3, -0.2)
    ctl, plan = controller(models, maps, start, goal, h)
    n = round(plan.duration / h)
    sigma = np.sign(np.subtract(goal, start))
    xs, vs = list(start), [0.0, 0.0]
    for k in range(n):
        us = ctl(k * h, xs, vs)
        for i, tm in enumerate(maps):
            xs[i], vs[i] = step_sliding(tm, xs[i], vs[i], us[i], sigma[i])
            assert models[i].u_min <= us[i] <= models[i].u_max
        if 1 <= k < n - 1:  # sliding the whole way, never reversing
            assert all(s * v > 0.0 for s, v in zip(sigma, vs, strict=True)), k
    np.testing.assert_allclose(xs, goal, atol=1e-12)
    np.testing.assert_allclose(vs, 0.0, atol=1e-11)
    assert ctl.replans == 0
