"""The axes the path law plans on (control/path_models.py), by hand.

Expected values: the frame and the continuous twin of an undamped map (log(beta) = 0: phi1 = 1, phi2 = 1/2) and of
a map with beta = e^-1 (phi1 = 1 - e^-1, phi2 = e^-1), written out from the hold's formulas; dry friction moved into
the bounds by hand for every sign of b and of the motion; a polyline's segments against the frictional plan of the
same segment (the friction in the dynamics, not in the bounds) and a double integrator's bang-bang time.
"""

from __future__ import annotations

import math

import pytest

from tmc_mujoco.control.path_models import map_frame, map_models, sliding_models, sliding_path
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.core.line import plan_line
from tmc_mujoco.core.path import plan_path
from tmc_mujoco.errors import InvalidParameter

H = 0.01


def test_an_undamped_map_leads_and_scales_as_solved_by_hand():
    # beta = 1: z+ - z = h*V + h^2/2*kappa*b'*u must equal x+ - x - L*(v+ - v) = alpha*v + (gamma - L*delta)*u
    # with V = kappa*v: kappa = alpha/h, and b' = delta/h (the velocity's gain per second), L = gamma/delta - kappa*h/2
    tm = TickMap(H, 1.5 * H, 1.0, 0.3 * H * H, 0.4 * H)
    lead, kappa = map_frame(tm)
    assert kappa == pytest.approx(1.5, rel=1e-14)
    assert lead == pytest.approx(0.3 * H / 0.4 - 0.75 * H, rel=1e-13)
    (twin,) = map_models([AxisModel(-3.0, 2.0, 3.0, -2.0, v_max=0.4, coulomb=0.3)], [tm])
    assert twin.a == 0.0 and twin.b == pytest.approx(1.5 * 0.4, rel=1e-14)  # kappa*delta/h
    assert (twin.u_max, twin.u_min, twin.coulomb) == (3.0, -2.0, 0.3)
    assert twin.v_max == pytest.approx(1.5 * 0.4, rel=1e-14)  # the cap on V = kappa*v


def test_a_damped_map_scales_as_solved_by_hand():
    # beta = e^-1 (log beta = -1): kappa = (alpha + gamma/delta*(1 - e^-1))/(h*(phi1 + phi2)) with phi1 + phi2 = 1,
    # the twin's drift log(beta)/h and gain kappa*delta/(h*phi1)
    alpha, gamma, delta = 0.7 * H, 0.2 * H * H, 0.5 * H
    tm = TickMap(H, alpha, math.exp(-1.0), gamma, delta)
    kappa = (alpha + gamma / delta * (1.0 - math.exp(-1.0))) / H
    lead, got = map_frame(tm)
    assert got == pytest.approx(kappa, rel=1e-13)
    assert lead == pytest.approx(gamma / delta - kappa * H * math.exp(-1.0) / (1.0 - math.exp(-1.0)), rel=1e-12)
    (twin,) = map_models([AxisModel(-3.0, 2.0, 3.0, v_max=2.0)], [tm])
    assert twin.a == pytest.approx(-1.0 / H, rel=1e-14)
    assert twin.b == pytest.approx(kappa * delta / (H * (1.0 - math.exp(-1.0))), rel=1e-13)
    assert twin.v_max == pytest.approx(2.0 * kappa, rel=1e-13) and twin.coulomb == 0.0


@pytest.mark.parametrize(("b", "d", "bounds"), [
    # the friction -|b|*c*sgn(v) is b*(u - sgn(b)*c*sgn(v)): the bounds move by sgn(b)*c*sgn(d)
    (2.0, 1.0, (4.5, -3.5)),
    (2.0, -0.3, (5.5, -2.5)),
    (-2.0, 1.0, (5.5, -2.5)),
    (-2.0, -0.3, (4.5, -3.5)),
])
def test_sliding_moves_the_friction_into_the_bounds(b, d, bounds):
    (m,) = sliding_models([AxisModel(-1.0, b, 5.0, -3.0, v_max=0.7, coulomb=0.5)], [d])
    assert (m.a, m.b, m.u_max, m.u_min, m.v_max, m.coulomb) == (-1.0, b, *bounds, 0.7, 0.0)


def test_an_axis_not_moving_or_without_friction_is_kept():
    still, smooth = AxisModel(-1.0, 2.0, 5.0, coulomb=0.5), AxisModel(0.0, 1.0, 4.0)
    assert sliding_models([still, smooth], [0.0, 1.0]) == [still, smooth]


def test_a_polyline_slides_each_segment_as_the_frictional_plan_does():
    models = [AxisModel(0.0, 1.0, 3.0, -3.0, coulomb=1.0), AxisModel(-2.0, -0.5, 4.0, -2.5, v_max=0.3, coulomb=0.6)]
    points = [(0.0, 0.0), (0.6, 0.0), (0.2, -0.25), (0.5, 0.1)]
    path = sliding_path(models, points)
    assert path.waypoints == tuple(points)
    # first segment, x alone on the double integrator: accelerates at b*(3 - 1) = 2, brakes at b*(-3 - 1) = -4
    assert path.segments[0].duration == pytest.approx(math.sqrt(2.0 * 0.6 * (1.0 / 2.0 + 1.0 / 4.0)), rel=1e-12)
    t = 0.0
    for k, (seg, start) in enumerate(zip(path.segments, path.starts, strict=True)):
        # the friction in the dynamics instead of in the bounds: the same minimum time
        want = plan_line(models, points[k], points[k + 1]).duration
        assert seg.duration == pytest.approx(want, rel=1e-9)
        assert (seg.start, seg.goal) == (points[k], points[k + 1])
        assert start == pytest.approx(t, rel=1e-15)
        t += want
    assert path.duration == pytest.approx(plan_path(models, points).duration, rel=1e-9)


def test_each_segment_is_planned_by_the_planner_given_on_its_sliding_axes():
    models = [AxisModel(0.0, 1.0, 3.0, coulomb=1.0), AxisModel(0.0, -2.0, 4.0, coulomb=0.5)]
    seen = []

    def plan(axes, start, goal):
        seen.append([(m.u_max, m.u_min, m.coulomb) for m in axes])
        return plan_line(axes, start, goal)

    sliding_path(models, [(0.0, 0.0), (1.0, 0.5), (1.0, -0.5)], plan)
    # segment 1 moves x+ and y+, segment 2 y- alone (x still: kept with its friction)
    assert seen == [[(2.0, -4.0, 0.0), (4.5, -3.5, 0.0)], [(3.0, -3.0, 1.0), (3.5, -4.5, 0.0)]]


def test_a_path_that_is_not_one_is_refused():
    with pytest.raises(InvalidParameter, match=r"^a path needs at least two waypoints, got 1"):
        sliding_path([AxisModel(0.0, 1.0, 3.0)], [(0.0,)])


def test_one_map_and_one_direction_per_axis_or_refused():
    # a missing one is refused, not planned on fewer axes
    m, tm = AxisModel(0.0, 1.0, 3.0), TickMap.zero_order_hold(0.0, 1.0, H)
    with pytest.raises(ValueError, match="zip"):
        map_models([m, m], [tm])
    with pytest.raises(ValueError, match="zip"):
        sliding_models([m, m], [1.0])
