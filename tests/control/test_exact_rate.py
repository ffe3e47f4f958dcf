"""The rate-limited exact law on the maps it plans on: every tick keeps ``|du| <= R*h``, the move lands on a tick
within three periods of the continuous third-order T*, and the axis stays at rest.

The plant of these tests is the map itself, stepped here (``x + alpha*v + gamma*u``, ``beta*v + delta*u``): the
exact zero-order hold of the continuous axis, and MuJoCo's semi-implicit Euler written from its update rule. T*
comes from the continuous planner (tested against Ruckig, the plant's own integration and an LP in
tests/core/test_jerk.py); the rate, the landing and the rest are read off the stepped trajectory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmc_mujoco.control.exact_rate import ExactRateLimited
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.errors import InfeasibleStateError, InvalidParameter

#: |du| may exceed R*h by the rounding of the samples: a few ulps of the bounds (measured: 1e-15 of them at most)
RATE_TOL = 1e-12
LAND = 1e-9  # [m], [m/s]


def euler_map(a: float, b: float, h: float) -> TickMap:
    """MuJoCo's Euler on ``v' = a*v + b*u`` (damping implicit, the position moved with the new velocity), one step
    per tick: ``v+ = (v + h*b*u)/(1 - h*a)``, ``x+ = x + h*v+``."""
    q = 1.0 / (1.0 - h * a)
    return TickMap(h, h * q, q, h * h * b * q, h * b * q)


def drive(law: ExactRateLimited, tm: TickMap, x0, target, ticks: int, u_prev: float = 0.0,
          retarget: tuple[int, float] | None = None):
    """Step the map under the law; the states before each tick and after the last, and the inputs with the one held
    before the first tick in front (shape (ticks + 1,))."""
    x, v = x0
    xs, vs, us = [x], [v], [u_prev]
    law.set_target(target)
    for k in range(ticks):
        if retarget is not None and k == retarget[0]:
            law.set_target(retarget[1])
        u = law(x, v)
        x, v = x + tm.alpha * v + tm.gamma * u + tm.c1, tm.beta * v + tm.delta * u + tm.c2
        xs.append(x)
        vs.append(v)
        us.append(u)
    return np.array(xs), np.array(vs), np.array(us)


def arrival(xs, vs, target) -> int | None:
    """The first tick from which the state stays within LAND of (target, 0) to the end."""
    inside = (np.abs(xs - target) <= LAND) & (np.abs(vs) <= LAND)
    if not inside[-1]:
        return None
    out = np.flatnonzero(~inside)
    return 0 if out.size == 0 else int(out[-1]) + 1


def check_rate(us, rate, h, axis):
    du = np.abs(np.diff(us))
    assert du.max() <= rate * h + RATE_TOL * max(axis.u_max, -axis.u_min)
    assert us.min() >= axis.u_min and us.max() <= axis.u_max


# (a, b, u_max, u_min, R, h, x0, u0, target): a of both signs and zero, b < 0, asymmetric bounds (a gravity-loaded
# axis), moving starts and start inputs, ramps of many ticks and of less than one
CASES = [
    (-0.95, 0.0475, 60.0, -60.0, 400.0, 0.001, (0.0, 0.0), 0.0, 0.35),
    (-1.32, 1 / 3.02, 20.57, -79.43, 400.0, 0.001, (0.0, 0.0), 0.0, 0.2),
    (-1.32, 1 / 3.02, 20.57, -79.43, 400.0, 0.001, (0.2, 0.0), 0.0, -0.25),
    (0.0, 2.0, 1.0, -1.0, 3.0, 0.001, (0.1, -0.2), -0.5, 0.5),
    (0.0, -1.5, 0.7, -1.2, 5.0, 0.005, (0.0, 0.3), 0.4, -0.4),
    (0.8, 1.0, 1.0, -0.6, 4.0, 0.002, (0.0, 0.1), 0.3, -0.3),
    (1.5, -0.8, 1.2, -1.5, 10.0, 0.001, (0.05, -0.02), 0.0, 0.3),
    (-3.0, 1.0, 2.0, -1.0, 200.0, 0.005, (0.0, 0.0), 0.0, 0.6),  # R*h = 1: each ramp is within one tick
    (-0.5, 1.0, 1.0, -1.0, 2.0, 0.01, (0.3, 0.0), 0.8, 0.3),  # at the target, moving off with a start input
]


@pytest.mark.parametrize("kind", ["hold", "euler"])
@pytest.mark.parametrize("case", CASES, ids=[f"case{i}" for i in range(len(CASES))])
def test_lands_on_a_tick_within_three_periods(case, kind):
    a, b, u_max, u_min, rate, h, x0, u0, target = case
    axis = AxisModel(a, b, u_max, u_min, u_rate=rate)
    tm = TickMap.zero_order_hold(a, b, h) if kind == "hold" else euler_map(a, b, h)
    t_star = axis.plan(x0, target, u0).duration
    law = ExactRateLimited(axis, h, tm)
    law.last = u0
    ticks = math.ceil(t_star / h) + 60
    xs, vs, us = drive(law, tm, x0, target, ticks, u_prev=u0)
    check_rate(us, rate, h, axis)
    n = arrival(xs, vs, target)
    assert n is not None, f"not at rest on the target: {xs[-1] - target!r} m, {vs[-1]!r} m/s"
    assert abs(n - t_star / h) <= 3.0
    assert np.all(us[n + 1 :] == us[-1])  # the hold input from the landing on: nothing chatters at rest
    assert law.fallbacks == 0


@pytest.mark.parametrize("kind", ["hold", "euler"])
def test_target_changes_mid_move_from_a_nonzero_input(kind):
    # the reference steps while the input ramps: the new move starts from the measured state and the input held
    a, b, u_max, u_min, rate, h = -1.32, 1 / 3.02, 20.57, -79.43, 300.0, 0.001
    axis = AxisModel(a, b, u_max, u_min, u_rate=rate)
    tm = TickMap.zero_order_hold(a, b, h) if kind == "hold" else euler_map(a, b, h)
    law = ExactRateLimited(axis, h, tm)
    k_step = 150
    xs, vs, us = drive(law, tm, (0.0, 0.0), 0.25, k_step + 1500, retarget=(k_step, -0.1))
    held = us[k_step]  # the input held into the tick the target changes
    assert held != 0.0
    t_star = axis.plan((xs[k_step], vs[k_step]), -0.1, held).duration
    check_rate(us, rate, h, axis)
    n = arrival(xs, vs, -0.1)
    assert n is not None and abs(n - k_step - t_star / h) <= 3.0
    assert law.replans == 2


def test_at_rest_on_the_target_holds_without_planning():
    axis = AxisModel(-1.0, 1.0, 1.0, u_rate=5.0)
    tm = TickMap.zero_order_hold(-1.0, 1.0, 0.001)
    law = ExactRateLimited(axis, 0.001, tm)
    xs, vs, us = drive(law, tm, (0.2, 0.0), 0.2, 50)
    assert np.all(us == 0.0) and np.all(xs == 0.2) and law.fallbacks == 0


def test_refusals():
    tm = TickMap.zero_order_hold(-1.0, 1.0, 0.001)
    with pytest.raises(InvalidParameter, match="needs a model with u_rate"):
        ExactRateLimited(AxisModel(-1.0, 1.0, 1.0), 0.001, tm)
    with pytest.raises(InvalidParameter, match="frictionless axes without a velocity cap"):
        ExactRateLimited(AxisModel(-1.0, 1.0, 1.0, v_max=0.5, u_rate=4.0), 0.001, tm)
    with pytest.raises(InvalidParameter, match="frictionless axes without a velocity cap"):
        ExactRateLimited(AxisModel(-1.0, 1.0, 1.0, coulomb=0.1, u_rate=4.0), 0.001, tm)
    with pytest.raises(InvalidParameter, match="the rate limit never binds between ticks"):
        ExactRateLimited(AxisModel(-1.0, 1.0, 1.0, u_rate=2000.0), 0.001, tm)
    law = ExactRateLimited(AxisModel(-1.0, 1.0, 1.0, u_rate=4.0), 0.001, tm)
    with pytest.raises(InvalidParameter, match="no bound scale or delay"):
        law.set_target(1.0, bound_scale=0.5)


def test_random_moves_on_both_maps():
    """40 random moves (a in [-3, 3], both signs of b, asymmetric bounds, R from 1 to 1000 per s with R*h below the
    input range, h of 1, 5 and 10 ms, moving starts and start inputs): every move lands and keeps the rate. Early
    arrivals are allowed: the Euler map's positions lead the continuous arc (h/2 per unit of velocity gained) and an
    unstable axis near its band's edge is sensitive to the staircase's first step (measured: up to 6.9 periods
    before T* over 823 such moves, at most 1.0 after)."""
    rng = np.random.default_rng(20261225)
    done = 0
    while done < 40:
        a = float(rng.choice([0.0, rng.uniform(-3.0, 3.0)]))
        b = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0))
        u_max, u_min = float(rng.uniform(0.5, 2.0)), -float(rng.uniform(0.5, 2.0))
        rate, h = float(10 ** rng.uniform(0.0, 3.0)), float(rng.choice([0.001, 0.005, 0.01]))
        x0 = (float(rng.uniform(-1.0, 1.0)), float(rng.uniform(-0.3, 0.3) * rng.integers(0, 2)))
        u0 = float(rng.uniform(u_min, u_max) * rng.integers(0, 2))
        target = float(rng.uniform(-1.0, 1.0))
        if rate * h >= u_max - u_min:
            continue
        axis = AxisModel(a, b, u_max, u_min, u_rate=rate)
        try:
            t_star = axis.plan(x0, target, u0).duration
        except InfeasibleStateError:  # an unstable axis moving too fast to stop: no move to test
            continue
        if t_star / h > 3000:
            continue
        done += 1
        tm = TickMap.zero_order_hold(a, b, h) if done % 2 else euler_map(a, b, h)
        law = ExactRateLimited(axis, h, tm)
        law.last = u0
        xs, vs, us = drive(law, tm, x0, target, math.ceil(t_star / h) + 40, u_prev=u0)
        check_rate(us, rate, h, axis)
        inside = (np.abs(xs - target) <= LAND) & (np.abs(vs) <= 1e-6)
        assert inside[-1], (a, b, u_max, u_min, rate, h, x0, u0, target)
        n = int(np.flatnonzero(~inside)[-1]) + 1 if not inside.all() else 0
        assert -8.0 <= n - t_star / h <= 3.0
        assert law.fallbacks == 0
