"""Lines at the ends of the representable range: planned exactly inside it, refused in one line outside it."""

from __future__ import annotations

import math

import pytest

from tmc_mujoco import AxisModel, InvalidParameter, plan_line, plan_path


@pytest.mark.parametrize("length", [1e-300, 1e-200, 1e-160, 1e-100, 1e150])
def test_tiny_and_huge_double_integrator_lines_are_exact(length):
    # a = 0, |b u| = 2 along x alone: rest to rest accelerates half the way, T = 2 sqrt(L / 2) (by hand)
    axes = [AxisModel(0.0, 2.0, 1.0), AxisModel(0.0, 1.0, 1.0)]
    plan = plan_line(axes, (0.0, 0.0), (length, 0.0))
    assert plan.duration == pytest.approx(2.0 * math.sqrt(length / 2.0), rel=1e-14)
    assert plan.state_at(plan.duration)[0] == pytest.approx([length, 0.0], rel=1e-14, abs=0.0)


def test_a_tiny_waypoint_segment_is_a_segment():
    axes = [AxisModel(0.0, 1.0, 1.0)] * 3
    plan = plan_path(axes, [(0.0, 0.0, 0.0), (1e-300, 0.0, 0.0), (0.1, 0.0, 0.0)])
    assert plan.segments[0].duration == pytest.approx(2.0 * math.sqrt(1e-300), rel=1e-14)
    assert plan.duration == pytest.approx(2.0 * math.sqrt(1e-300) + 2.0 * math.sqrt(0.1 - 1e-300), rel=1e-14)


@pytest.mark.parametrize(("goal", "found"), [
    ((5e-324, 0.0), "too small"),   # T ~ 1e-162 s: its square is subnormal
    ((1e-310, 0.0), "too small"),
    ((2e-308, 0.0), "too small"),   # L / |b u| below the smallest normal float, as AxisModel.plan refuses
    ((1e300, 0.0), "too large"),    # cruising at the terminal speed 1 m/s for 1e300 s
    ((1e308, 1e308), "too large"),
])
def test_lines_outside_the_representable_range_are_refused(goal, found):
    axes = [AxisModel(-2.0, 1.0, 2.0), AxisModel(0.0, 1.0, 1.0)]
    with pytest.raises(InvalidParameter, match=rf"^line from .*: T ~ \S+ s, {found} to plan in double precision"):
        plan_line(axes, (0.0, 0.0), goal)


def test_a_cruise_longer_than_the_range_is_refused():
    # the cap 1e-200 m/s over 1e-100 m is 1e100 s (inside); over 1e100 m it would be 1e300 s
    axis = AxisModel(0.0, 1.0, 1.0, v_max=1e-200)
    assert plan_line([axis], (0.0,), (1e-100,)).duration == pytest.approx(1e100, rel=1e-12)
    with pytest.raises(InvalidParameter, match="too large"):
        plan_line([axis], (0.0,), (1e100,))
