"""The exact sampled law with a velocity cap and Coulomb friction, on the exact zero-order hold of the frictional
axis (TickMap.zero_order_hold with coulomb: the plant it plans on, stepped with the friction followed through 0)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmc_mujoco.control.exact import ExactSampled
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.metrics import sign_changes

TOL = 1e-9


def _run(m: AxisModel, x0, target, h, extra=40):
    plant = TickMap.zero_order_hold(m.a, m.b, h, coulomb=m.coulomb)
    law = ExactSampled(m, h)
    law.set_target(target)
    t_star = m.plan(x0, target).duration
    x, v = x0
    xs, vs, us = [x], [v], []
    for _ in range(int(t_star / h) + extra):
        u = law(x, v)
        us.append(u)
        x, v = plant.advance(x, v, u, 1)
        xs.append(x)
        vs.append(v)
    xs, vs, us = np.array(xs), np.array(vs), np.array(us)
    inside = (np.abs(xs - target) <= TOL) & (np.abs(vs) <= TOL)
    outside = np.flatnonzero(~inside)
    k_arr = 0 if outside.size == 0 else int(outside[-1]) + 1
    return t_star, k_arr, xs, vs, us


CASES = [
    (AxisModel(-0.5, 2.0, 1.5, v_max=0.6, coulomb=0.3), (0.0, 0.0), 2.0),  # accelerate, cruise, brake
    (AxisModel(0.0, 1.0, 1.0, v_max=0.5, coulomb=0.2), (0.0, 0.0), 1.0),
    (AxisModel(0.0, 1.0, 1.0, v_max=0.5), (0.0, 0.0), 1.0),  # cap alone: the cruise holds u = 0
    (AxisModel(-2.0, 4.0, 1.0, v_max=1.0, coulomb=0.1), (0.0, 0.0), 3.0),
    (AxisModel(0.3, 1.0, 2.0, u_min=-1.0, v_max=0.5, coulomb=0.1), (0.0, 0.0), -0.7),  # unstable, asymmetric
    (AxisModel(-0.5, 2.0, 1.5, coulomb=0.3), (0.0, 0.2), -0.4),  # split arc: moving away first
    (AxisModel(-0.5, 2.0, 1.5, v_max=0.4, coulomb=0.3), (0.5, 0.3), 0.0),  # split arc, then cruise
    (AxisModel(0.0, -1.0, 2.0, v_max=0.5, coulomb=0.5), (1.0, 0.4), 0.0),  # b < 0
    (AxisModel(-0.5, 2.0, 1.5, v_max=0.6, coulomb=0.3), (0.0, 0.0), 0.05),  # too short to reach the cap
]


@pytest.mark.parametrize("h", [1e-3, 2e-3])
@pytest.mark.parametrize(("m", "x0", "target"), CASES)
def test_every_move_arrives_within_two_ticks_exactly_and_stays(m, x0, target, h):
    t_star, k_arr, xs, vs, us = _run(m, x0, target, h)
    assert k_arr < len(xs), "never arrived"
    assert k_arr * h <= t_star + 2 * h
    assert abs(xs[-1] - target) <= TOL and abs(vs[-1]) <= TOL
    assert sign_changes(us[:k_arr]) <= 3
    assert sign_changes(us[k_arr:]) == 0 and np.all(us[k_arr + 1:] == 0.0)  # the hold input 0: friction holds it
    if math.isfinite(m.v_max) and abs(x0[1]) <= m.v_max:
        assert np.max(np.abs(vs)) <= m.v_max * (1 + 1e-12)


def test_the_cruise_rides_the_cap_tick_by_tick():
    m = AxisModel(-0.5, 2.0, 1.5, v_max=0.6, coulomb=0.3)
    _, _, _, vs, us = _run(m, (0.0, 0.0), 2.0, 2e-3)
    at_cap = np.abs(vs - 0.6) <= 1e-12 * 0.6
    assert at_cap.sum() * 2e-3 >= 0.9 * m.plan((0.0, 0.0), 2.0).arcs[1].duration
    hold = TickMap.zero_order_hold(m.a, m.b, 2e-3, coulomb=m.coulomb).hold_input(0.6)
    assert np.all(us[at_cap[:-1]][1:-2] == hold)
