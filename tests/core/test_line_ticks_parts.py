"""The parts of tick_aligned_line (core/line_ticks.py) by hand: the tick counts tried, the split of the bounds
between the phases, the two-tick thresholds (bang phases and cruise, from rest and from a moving start), the default
headroom, how exactly the phases land on ticks and in how few.

Expected values: tick counts worked out by hand from the phase times; bounds scaled by hand for every sign of b and
of the direction; the narrowed plan (plan_line on bounds narrowed by the headroom) for the moves that are not aligned
and, rounded up to whole ticks, as the least any aligned plan can take.
"""

from __future__ import annotations

import numpy as np
import pytest

from tmc_mujoco import AxisModel, plan_line
from tmc_mujoco.core.line import ACCELERATE, BRAKE, CRUISE
from tmc_mujoco.core.line_ticks import _split_scaled, _tick_goals, tick_aligned_line

H = 1e-3
GANTRY = [AxisModel(-0.95, 0.0475, 60.0), AxisModel(-0.886, 0.111, 40.0), AxisModel(-1.32, 0.331, 20.57, -79.43)]
CAPPED = [AxisModel(-0.95, 0.0475, 60.0, v_max=0.25), AxisModel(-0.886, 0.111, 40.0, v_max=0.3),
          AxisModel(-1.32, 0.331, 20.57, -79.43, v_max=0.4)]


@pytest.mark.parametrize(("t_acc", "t_brk", "want"), [
    # 10.3 + 5.4 ticks: 16 in all, the switch at tick 10 or 11; then each rounded up (11 + 6)
    (10.3, 5.4, [(10, 6), (11, 5), (11, 6)]),
    # whole ticks (to 1e-9 of a tick) are their own count: 10 + 6, the switch a tick early, no duplicate
    (10.0, 6.0, [(9, 7), (10, 6)]),
    (10.0 + 5e-10, 6.0, [(9, 7), (10, 6)]),
    # phases of two ticks at least: 2.4 + 2.2 gives 5 in all, (2, 3), (3, 2), then (3, 3)
    (2.4, 2.2, [(2, 3), (3, 2), (3, 3)]),
    # a switch rounded down below 2 ticks is left out
    (1.9, 3.3, [(2, 4)]),
])
def test_the_tick_counts_tried_shortest_first(t_acc, t_brk, want):
    got = _tick_goals(t_acc * H, t_brk * H, H)
    assert [(round(a / H, 9), round(b / H, 9)) for a, b in got] == [(float(a), float(b)) for a, b in want]
    assert all(a == na * H and b == nb * H for (a, b), (na, nb) in zip(got, want, strict=True))


def test_the_upper_envelope_bounds_take_the_accelerating_scale():
    # along +d the upper envelope is the axis's acceleration toward d_i: u_max where b*d_i > 0, else u_min
    axes = [AxisModel(-1.0, 2.0, 5.0, -3.0), AxisModel(0.0, -2.0, 5.0, -3.0), AxisModel(0.5, 1.0, 4.0),
            AxisModel(0.0, 0.5, 4.0)]  # b*d = 1.2, -1.2, -0.8, 0.3
    got = _split_scaled(axes, (0.6, 0.6, -0.8, 0.6), 0.5, 0.25)
    assert [(m.u_max, m.u_min) for m in got] == [(2.5, -0.75), (1.25, -1.5), (1.0, -2.0), (2.0, -1.0)]
    assert [(m.a, m.b) for m in got] == [(m.a, m.b) for m in axes]
    # an axis the line does not move (d_i = 0): b*d_i = 0 is not > 0, so its upper bound takes the braking scale
    (still,) = _split_scaled([axes[0]], (0.0,), 0.5, 0.25)
    assert (still.u_max, still.u_min) == (1.25, -1.5)
    with pytest.raises(ValueError, match="zip"):  # one direction per axis, or refused
        _split_scaled(axes, (0.6, 0.8), 0.5, 0.25)


def _phases(p, kinds=(ACCELERATE, BRAKE)):
    return tuple(sum(a.duration for a in p.arcs if a.kind == k) for k in kinds)


def _narrowed(goal, headroom=3e-4, axes=GANTRY, v0=0.0):
    return plan_line([ax.scaled(bound_scale=1.0 - headroom) for ax in axes], (0.0, 0.0, 0.0), goal, v0)


@pytest.mark.parametrize("dist", [2.5e-5, 4e-5])
def test_phases_of_two_to_three_ticks_are_aligned(dist):
    # x alone: A = 0.0475*60 = 2.85 m/s^2 each way; d = A*t^2 for two phases of t: 2.96 and 3.75 ticks
    goal = (dist, 0.0, 0.0)
    t_acc, t_brk = _phases(_narrowed(goal))
    assert 2.0 * H < t_acc < 4.0 * H and 2.0 * H < t_brk < 4.0 * H
    p = tick_aligned_line(GANTRY, (0.0, 0.0, 0.0), goal, H, headroom=3e-4)
    for t in _phases(p):
        assert t / H == pytest.approx(round(t / H), abs=1e-9)


def test_phases_under_two_ticks_are_left_as_planned():
    goal = (8e-6, 0.0, 0.0)  # two phases of ~1.7 ticks
    narrowed = _narrowed(goal)
    assert 1.0 * H < _phases(narrowed)[0] < 2.0 * H
    p = tick_aligned_line(GANTRY, (0.0, 0.0, 0.0), goal, H, headroom=3e-4)
    assert p.duration == narrowed.duration


@pytest.mark.parametrize("goal", [(0.3, 0.2, 0.1), (0.1, 0.4, -0.05), (-0.2, 0.3, -0.1)])
def test_the_phases_land_on_ticks_to_the_solvers_tolerance_in_the_fewest_ticks(goal):
    # Newton stops at 1e-12 of each phase's time; the count is the narrowed plan's rounded up, or one more where the
    # switch cannot move to the tick the fewest need within the bounds
    p = tick_aligned_line(GANTRY, (0.0, 0.0, 0.0), goal, H, headroom=3e-4)
    t_acc, t_brk = _phases(p)
    n_acc, n_brk = round(t_acc / H), round(t_brk / H)
    assert abs(t_acc - n_acc * H) <= 2e-12 * t_acc and abs(t_brk - n_brk * H) <= 2e-12 * t_brk
    fewest = -(-_narrowed(goal).duration // H)
    assert n_acc + n_brk in (fewest, fewest + 1)


def test_the_default_headroom_is_a_thousandth():
    goal = (0.3, 0.2, 0.1)
    p = tick_aligned_line(GANTRY, (0.0, 0.0, 0.0), goal, H)
    narrowed = _narrowed(goal, headroom=1e-3)
    assert narrowed.duration <= p.duration <= narrowed.duration + 2.0 * H
    assert all(t / H == pytest.approx(round(t / H), abs=1e-9) for t in _phases(p))


def test_one_phase_under_two_ticks_leaves_the_plan_as_planned():
    # from 0.34 m/s, 20 mm: 1.83 ticks accelerating, 114.5 braking
    narrowed = _narrowed((0.02, 0.0, 0.0), v0=0.34)
    t_acc, t_brk = _phases(narrowed)
    assert 1.0 * H < t_acc < 2.0 * H and t_brk > 100.0 * H
    p = tick_aligned_line(GANTRY, (0.0, 0.0, 0.0), (0.02, 0.0, 0.0), H, headroom=3e-4, v0=0.34)
    assert p.duration == narrowed.duration


@pytest.mark.parametrize(("dist", "aligned"), [(0.0224, False), (0.02262, True)])
def test_a_cruise_of_two_ticks_or_more_is_aligned(dist, aligned):
    # x alone at its 0.25 m/s cap: 91.6 ticks accelerating, 84.3 braking, and a cruise of 1.55 or 2.43 ticks
    goal = (dist, 0.0, 0.0)
    narrowed = _narrowed(goal, axes=CAPPED)
    cruise = _phases(narrowed, (CRUISE,))[0]
    assert (2.0 * H < cruise < 3.0 * H) if aligned else (1.0 * H < cruise < 2.0 * H)
    p = tick_aligned_line(CAPPED, (0.0, 0.0, 0.0), goal, H, headroom=3e-4)
    if aligned:
        assert all(t > 0.0 and t / H == pytest.approx(round(t / H), abs=1e-9)
                   for t in _phases(p, (ACCELERATE, CRUISE, BRAKE)))
    else:
        assert p.duration == narrowed.duration


def test_a_capped_line_from_a_moving_start_keeps_its_speed():
    goal = (0.3, 0.2, 0.1)
    p = tick_aligned_line(CAPPED, (0.0, 0.0, 0.0), goal, H, headroom=3e-4, v0=0.1)
    assert p.v0 == 0.1 and p.path_at(np.array([0.0]))[0, 1] == pytest.approx(0.1, rel=1e-12)
    phases = _phases(p, (ACCELERATE, CRUISE, BRAKE))
    assert all(t > 0.0 and t / H == pytest.approx(round(t / H), abs=1e-9) for t in phases)
    assert p.duration >= plan_line(CAPPED, (0.0, 0.0, 0.0), goal, 0.1).duration


@pytest.mark.parametrize(("goal", "fewest"), [((0.0, 0.0, -0.28), True), ((0.2, -0.35, 0.25), True),
                                              ((0.02262, 0.0, 0.0), True), ((0.3, 0.2, 0.1), False)])
def test_a_cruise_takes_the_fewest_ticks_where_they_fit(goal, fewest):
    # no plan within the narrowed bounds and caps is shorter than the narrowed plan: ceil(T/h) ticks is the least;
    # here the first goals tried reach it, or need one more tick (the bang phases' roundings do not fit the bounds)
    least = -(-_narrowed(goal, axes=CAPPED).duration // H)
    p = tick_aligned_line(CAPPED, (0.0, 0.0, 0.0), goal, H, headroom=3e-4)
    assert round(p.duration / H) == (least if fewest else least + 1)
