"""tick_aligned_line: switch and end on ticks, still a line plan within the bounds, at most about a tick per phase
longer than the exact plan."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmc_mujoco import AxisModel, plan_line
from tmc_mujoco.core.line import ACCELERATE, BRAKE
from tmc_mujoco.core.line_ticks import tick_aligned_line

H = 1e-3
GANTRY = [AxisModel(-0.95, 0.0475, 60.0), AxisModel(-0.886, 0.111, 40.0), AxisModel(-1.32, 0.331, 20.57, -79.43)]


@pytest.mark.parametrize("goal", [(0.3, 0.2, 0.1), (0.1, 0.4, -0.05), (-0.2, 0.3, -0.1), (0.3, 0.0, 0.0)])
def test_switch_and_end_on_ticks_within_bounds(goal):
    start = (0.0, 0.0, 0.0)
    exact = plan_line(GANTRY, start, goal)
    p = tick_aligned_line(GANTRY, start, goal, H, headroom=3e-4)
    t_acc = sum(a.duration for a in p.arcs if a.kind == ACCELERATE)
    t_brk = sum(a.duration for a in p.arcs if a.kind == BRAKE)
    assert t_acc / H == pytest.approx(round(t_acc / H), abs=1e-6)
    assert t_brk / H == pytest.approx(round(t_brk / H), abs=1e-6)
    assert exact.duration <= p.duration <= exact.duration + 2.0 * H + 1e-3 * exact.duration
    # the inputs that keep the axes on the line, u = d (v' - a v)/b from the plan's own path (not clipped here)
    t = np.linspace(0.0, p.duration, 2001)
    s = p.path_at(t)
    for i, ax in enumerate(GANTRY):
        u = p.direction[i] * (s[:, 2] - ax.a * s[:, 1]) / ax.b
        assert u.max() <= ax.u_max * (1 + 1e-9) and u.min() >= ax.u_min * (1 + 1e-9)
    np.testing.assert_allclose(p.state_at(p.duration)[:, 0], goal, atol=1e-15)


def test_short_moves_fall_back_to_the_narrowed_plan():
    p = tick_aligned_line(GANTRY, (0.0, 0.0, 0.0), (1e-7, 0.0, 0.0), H, headroom=3e-4)
    narrowed = plan_line([ax.scaled(bound_scale=1 - 3e-4) for ax in GANTRY], (0.0, 0.0, 0.0), (1e-7, 0.0, 0.0))
    assert p.duration == narrowed.duration and math.isfinite(p.duration)


def test_a_moving_start_keeps_its_speed_and_a_zero_length_line_is_empty():
    """From path speed 0.05 m/s: the plan starts at that speed (the re-plan's case), its phases on ticks, no shorter
    than the exact plan from the same speed; start = goal: nothing to do."""
    start, goal = (0.0, 0.0, 0.0), (0.3, 0.2, 0.1)
    exact = plan_line(GANTRY, start, goal, v0=0.05)
    p = tick_aligned_line(GANTRY, start, goal, H, headroom=3e-4, v0=0.05)
    assert p.v0 == 0.05 and p.path_at(np.array([0.0]))[0, 1] == pytest.approx(0.05, rel=1e-12)
    t_acc = sum(a.duration for a in p.arcs if a.kind == ACCELERATE)
    assert t_acc / H == pytest.approx(round(t_acc / H), abs=1e-6)
    assert exact.duration <= p.duration <= exact.duration + 2.0 * H + 1e-3 * exact.duration
    still = tick_aligned_line(GANTRY, goal, goal, H, headroom=3e-4)
    assert still.duration == 0.0 and still.length == 0.0
    # a line of exactly 1 m is a line like any other: aligned
    one = tick_aligned_line(GANTRY, start, (1.0, 0.0, 0.0), H, headroom=3e-4)
    assert one.length == 1.0 and one.duration / H == pytest.approx(round(one.duration / H), abs=1e-6)
