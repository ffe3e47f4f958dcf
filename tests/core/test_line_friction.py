"""plan_line and plan_path with dry friction, velocity caps and a moving start, over the whole parameter space.

References from outside ``core/line.py``: the single-axis planner (``AxisModel.plan``, :mod:`tmc_mujoco.core.limits`),
the double integrator solved by hand, the 50-digit phase-plane quadrature of ``tests/line_oracle.py``, and the plan's
own inputs integrated through the friction law ``x'' = a x' + b u - |b| coulomb sgn(x')`` by scipy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from line_oracle import line_time, path_time

from tmc_mujoco import AxisModel, InfeasibleStateError, plan_line, plan_path
from tmc_mujoco.core.line import switching_curves

integrate = pytest.importorskip("scipy.integrate")

#: the oracle bisects the switch speed to 1e-40 relative: a line whose accelerating arc lingers at a terminal speed
#: for longer than ~90/|a| s switches closer to it than that, so the random lines keep max|a|*T below this
ORACLE_REACH = 60.0


def _oracle_axes(axes):
    return [(ax.a, ax.b, ax.u_min, ax.u_max, None if math.isinf(ax.v_max) else ax.v_max, ax.coulomb) for ax in axes]


def _random_axis(rng, friction=True):
    a = float(rng.choice([0.0, rng.uniform(-3.0, -1e-3), rng.uniform(1e-3, 1.0), rng.uniform(-0.1, 0.1)]))
    b = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 3.0))
    u_max, u_min = float(rng.uniform(0.5, 2.0)), -float(rng.uniform(0.5, 2.0))
    coulomb = float(rng.uniform(0.0, 0.5) * min(u_max, -u_min)) if friction and rng.random() < 0.8 else 0.0
    v_max = float(rng.uniform(0.2, 2.0)) if rng.random() < 0.3 else math.inf
    return AxisModel(a, b, u_max, u_min, v_max=v_max, coulomb=coulomb)


def _random_line(rng, friction=True):
    """A random line (axes, start, goal, v0) inside the oracle's reach, with a moving start half the time."""
    while True:
        n = int(rng.choice([1, 2, 3, 3, 3]))
        axes = [_random_axis(rng, friction) for _ in range(n)]
        start = rng.uniform(-1.0, 1.0, n)
        goal = start + rng.uniform(-1.0, 1.0, n) * float(rng.choice([0.05, 1.0, 3.0]))
        held = rng.random(n) < 0.2  # lines along fewer axes: d_i = 0
        goal[held] = start[held]
        if np.all(goal == start):
            continue
        start, goal = [float(x) for x in start], [float(x) for x in goal]
        rest = plan_line(axes, start, goal)
        v0 = 0.0 if rng.random() < 0.5 else float(rng.uniform(0.0, 1.2)) * rest.v_peak
        try:
            plan = plan_line(axes, start, goal, v0)
        except InfeasibleStateError:  # too fast to stop by the goal: drawn again
            continue
        if max(abs(ax.a) for ax in axes) * plan.duration < ORACLE_REACH:
            return axes, start, goal, v0, plan


def _integrate(plan, start, v0):
    """Each axis driven by ``plan.control_at`` through ``x'' = a x' + b u - F sgn(x')``, arc by arc (a new solver
    start at every breakpoint, where the input jumps): the positions and velocities at the end, the largest speed of
    each axis and distance from the line met on the way, and the times at which a velocity changed sign.

    Inside an arc the friction's sign is that of the velocity at the arc's start (or, from rest, of the push that
    starts the axis; an axis whose push is within its friction sticks): the law itself as long as no velocity
    changes sign, which the events record (an error step control cannot pass a jump of the friction at 0)."""
    axes = plan.axes
    n = len(axes)
    a = np.array([ax.a for ax in axes])
    b = np.array([ax.b for ax in axes])
    fric = np.array([ax.friction_acc for ax in axes])
    d = np.array(plan.direction)
    p0 = np.array(start, dtype=float)
    scale = max(plan.length, 1e-300)

    def crossing(i):
        def event(t, y):
            return y[n + i]

        return event

    events = [crossing(i) for i in range(n) if d[i] != 0.0]
    y = np.concatenate([p0, v0 * d])
    top, off, flips = np.zeros(n), 0.0, []
    for arc in plan.arcs:
        if arc.duration == 0.0:
            continue
        push0 = b * plan.control_at(arc.t0 + 1e-3 * arc.duration)
        sgn = np.where(y[n:] != 0.0, np.sign(y[n:]), np.where(np.abs(push0) > fric, np.sign(push0), 0.0))
        stuck = sgn == 0.0

        last = arc.t0 + arc.duration  # the arc's own input up to its end (the plan's arcs are half-open)
        while last - arc.t0 >= arc.duration:
            last = math.nextafter(last, -math.inf)

        def rhs(t, y, sgn=sgn, stuck=stuck, last=last):
            acc = a * y[n:] + b * plan.control_at(min(t, last)) - fric * sgn
            return np.concatenate([y[n:], np.where(stuck, 0.0, acc)])

        sol = integrate.solve_ivp(rhs, (arc.t0, arc.t0 + arc.duration), y, method="DOP853", rtol=1e-13,
                                  atol=1e-16 * scale, events=events)
        assert sol.success, sol.message
        x = sol.y[:n].T - p0
        off = max(off, float(np.abs(x - (x @ d)[:, None] * d).max()))
        top = np.maximum(top, np.abs(sol.y[n:]).max(axis=1))
        flips += [float(t) for te in sol.t_events for t in te if t > arc.t0]
        y = sol.y[:, -1]
    return y[:n], y[n:], top, off, flips


@pytest.mark.parametrize("a", [-2.0, -0.3, 0.0, 0.4])
@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("b", [1.0, -2.0])
def test_one_axis_with_friction_equals_its_own_time(a, sign, b):
    ax = AxisModel(a, b, 1.0, -1.5, coulomb=0.4)
    for length in (0.05, 0.7, 3.0):
        if a > 0.0 and length > 1.0:
            continue  # beyond the unstable axis's band
        want = ax.plan((0.0, 0.0), sign * length).duration
        assert plan_line([ax], [0.0], [sign * length]).duration == pytest.approx(want, rel=1e-12)
        # a held second axis with friction bounds nothing
        two = plan_line([ax, AxisModel(-1.0, 1.0, 1.0, coulomb=0.9)], [0.0, 0.2], [sign * length, 0.2])
        assert two.duration == pytest.approx(want, rel=1e-12)


def test_double_integrator_with_friction_by_hand():
    # a = 0, b = 1, u in [-1, 1], coulomb 0.5 over 1 m: accelerates at 1 - 0.5, brakes at 1 + 0.5, so
    # T = sqrt(2L(1/0.5 + 1/1.5)) = sqrt(16/3)
    assert plan_line([AxisModel(0.0, 1.0, 1.0, coulomb=0.5)], [0.0], [1.0]).duration == pytest.approx(
        math.sqrt(16.0 / 3.0), rel=1e-15)
    # two axes along d = (0.6, 0.8), b of both signs: x pushes 2 - 0.3 and brakes 1 + 0.3, y (b = -1) pushes
    # |b u_min| - 0.2 = 0.8 and brakes |b u_max| + 0.2 = 3.2; path bounds are those over |d_i|
    x, y = AxisModel(0.0, 1.0, 2.0, -1.0, coulomb=0.3), AxisModel(0.0, -1.0, 3.0, -1.0, coulomb=0.2)
    acc = min(1.7 / 0.6, 0.8 / 0.8)
    dec = min(1.3 / 0.6, 3.2 / 0.8)
    plan = plan_line([x, y], [0.0, 0.0], [1.2, 1.6])
    assert plan.duration == pytest.approx(math.sqrt(2 * 2.0 * (1 / acc + 1 / dec)), rel=1e-14)
    assert [(arc.kind, arc.axis) for arc in plan.arcs] == [("accelerate", 1), ("brake", 0)]


def test_friction_as_an_input_offset():
    # along the line each moving axis's friction is the input offset sgn(b)*coulomb*sgn(d_i): the same line on
    # frictionless axes with both bounds moved by it takes the same time (the bundled gantry's numbers)
    gantry = [AxisModel(-0.9501187648456056, 0.047505938242280284, 60.0, coulomb=2.0),
              AxisModel(-0.8859357696567, 0.1107419712070875, 40.0, coulomb=1.2),
              AxisModel(-1.3245033112582782, 0.33112582781456956, 20.57, -79.43, coulomb=1.5)]
    for goal in ([0.3, 0.2, 0.1], [-0.2, 0.3, -0.1], [0.1, 0.0, -0.05]):
        shifted = []
        for ax, g in zip(gantry, goal, strict=True):
            off = math.copysign(ax.coulomb, ax.b) * (1.0 if g > 0 else -1.0) if g != 0.0 else 0.0
            shifted.append(AxisModel(ax.a, ax.b, ax.u_max - off, ax.u_min - off))
        want = plan_line(shifted, [0.0] * 3, goal).duration
        assert plan_line(gantry, [0.0] * 3, goal).duration == pytest.approx(want, rel=1e-13)
    # the case: what `move --line 0.3 0.2 0.1` plans on the bundled gantry
    assert plan_line(gantry, [0.0] * 3, [0.3, 0.2, 0.1]).duration == pytest.approx(0.656612, abs=5e-7)


def test_moving_start_on_one_damped_axis():
    # one damped axis from a moving start against its own planner: before the fix about one in ten of these
    # stopped the accelerating arc short of the terminal speed it lingers at and skipped part of the line
    rng = np.random.default_rng(0)
    done = 0
    for _ in range(300):
        ax = AxisModel(-float(rng.uniform(0.2, 3.0)), float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.5, 2.0)),
                       -float(rng.uniform(0.5, 2.0)), coulomb=float(rng.uniform(0.0, 0.25)))
        length = float(rng.uniform(0.5, 30.0))
        v0 = float(rng.uniform(0.0, 0.99)) * (ax.acc_pos - ax.friction_acc) / -ax.a
        try:
            plan = plan_line([ax], [0.0], [length], v0)
        except InfeasibleStateError:  # cannot stop by the goal
            continue
        assert plan.duration == pytest.approx(ax.plan((0.0, v0), length).duration, rel=1e-11)
        assert plan.duration >= length / plan.v_peak
        done += 1
    assert done > 250


def test_moving_start_regression():
    # found by a seeded random search: the accelerating arc ends at the terminal speed 0.75656 m/s, its bracket
    # was cut to the rounded finite time to it, and the plan skipped 2.34 m of the 12.9 m line (T 14.43 s against a
    # lower bound L/v_peak of 17.06 s)
    axes = [AxisModel(0.0, 2.4306156341860565, 1.7387938074772527, -0.7595629832447273),
            AxisModel(-2.6668878914301914, -1.7535977386511001, 0.5898999340459175, -1.9328121459948704),
            AxisModel(0.0, 1.0096634921657792, 0.87026417577398, -1.2560781028738444)]
    start = [0.3892808210083869, 0.49585676339959217, 0.4854463692174983]
    goal = [5.38937006657154, -6.121940204907965, -9.404819780116863]
    v0 = 0.4756385925685796
    plan = plan_line(axes, start, goal, v0)
    assert plan.duration >= plan.length / plan.v_peak
    for prev, arc in zip(plan.arcs, plan.arcs[1:], strict=False):
        assert arc.s0 == pytest.approx(prev.s1, rel=1e-12) and arc.t0 == pytest.approx(prev.t0 + prev.duration)
    assert plan.duration == pytest.approx(line_time(_oracle_axes(axes), start, goal, v0), rel=1e-9)


def _against_oracle(seed: int, n: int):
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n):
        axes, start, goal, v0, plan = _random_line(rng)
        want = line_time(_oracle_axes(axes), start, goal, v0)
        err = abs(plan.duration - want) / want
        assert err <= 1e-9, (axes, start, goal, v0, plan.duration, want)
        worst = max(worst, err)
    return worst


def test_random_lines_against_the_oracle():
    assert _against_oracle(23, 300) <= 1e-9


@pytest.mark.slow
def test_many_random_lines_against_the_oracle():
    assert _against_oracle(2323, 1500) <= 1e-9


def _check_feasible(axes, start, goal, v0, plan):
    x, v, top, off, flips = _integrate(plan, start, v0)
    assert all(t >= plan.duration * (1.0 - 1e-9) for t in flips)  # no axis stops before the end
    tol = 1e-9 * plan.length
    np.testing.assert_allclose(x, goal, rtol=0.0, atol=tol)
    assert np.abs(v).max() <= 1e-9 * max(plan.v_peak, v0), v
    assert off <= tol
    caps = np.array([ax.v_max for ax in axes])
    assert np.all(top <= caps * (1.0 + 1e-9))
    t = np.linspace(0.0, plan.duration, 501)
    u = plan.control_at(t)
    assert np.all(u >= [ax.u_min for ax in axes]) and np.all(u <= [ax.u_max for ax in axes])


def test_plans_are_feasible_through_the_friction_law():
    rng = np.random.default_rng(5)
    for _ in range(40):
        _check_feasible(*_random_line(rng))


@pytest.mark.slow
def test_many_plans_are_feasible_through_the_friction_law():
    rng = np.random.default_rng(55)
    for _ in range(300):
        _check_feasible(*_random_line(rng))


def test_inputs_lift_friction_while_moving_and_hold_at_rest():
    # a = 0, b = 1, coulomb 0.5: accelerating needs u = 1 (0.5 net), braking u = -1 (-1.5 net); at the goal the axis
    # sticks and the input is 0
    plan = plan_line([AxisModel(0.0, 1.0, 1.0, coulomb=0.5)], [0.0], [1.0])
    t_sw = plan.arcs[0].duration
    assert plan.control_at(0.5 * t_sw)[0] == pytest.approx(1.0, rel=1e-14)
    assert plan.control_at(t_sw + 0.5 * plan.arcs[1].duration)[0] == pytest.approx(-1.0, rel=1e-14)
    assert plan.control_at(plan.duration)[0] == 0.0


def test_switching_curves_with_friction_by_hand():
    # a = 0: accelerating at A = 1.5 - 0.5 from rest reaches v at v^2/(2A); braking at 1.5 + 0.5 stops at L
    # after v^2/(2*2)
    plan = plan_line([AxisModel(0.0, 1.0, 1.5, coulomb=0.5)], [0.0], [0.8])
    v = np.linspace(0.0, 0.9 * plan.v_peak, 20)
    acc, brk = switching_curves(plan, v)
    np.testing.assert_allclose(acc, v**2 / 2.0, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(brk, 0.8 - v**2 / 4.0, rtol=1e-13, atol=1e-16)


def test_paths_with_friction_against_the_oracle():
    rng = np.random.default_rng(9)
    for _ in range(20):
        axes = [_random_axis(rng) for _ in range(3)]
        pts = [[float(x) for x in rng.uniform(-1.0, 1.0, 3)] for _ in range(int(rng.integers(2, 5)))]
        k = int(rng.integers(0, 3))
        pts[1][k] = pts[0][k]  # a segment along fewer axes
        path = plan_path(axes, pts)
        if max(abs(ax.a) for ax in axes) * max(s.duration for s in path.segments) >= ORACLE_REACH:
            continue
        assert path.duration == pytest.approx(path_time(_oracle_axes(axes), pts), rel=1e-9)
        for seg, p in zip(path.segments, pts, strict=False):
            _check_feasible(axes, p, seg.goal, 0.0, seg)


def test_friction_that_cannot_be_overcome_is_refused():
    class Weak:  # duck-typed: an axis whose friction matches its push (AxisModel refuses such an axis itself)
        a, b, u_max, u_min, v_max, friction_acc = 0.0, 1.0, 1.0, -1.0, math.inf, 1.0
        acc_pos, acc_neg = 1.0, -1.0

    with pytest.raises(InfeasibleStateError, match="axis 0: its friction 1.0 m/s.2 is not below its push"):
        plan_line([Weak()], [0.0], [1.0])
