"""Tests that bite the mutants of ``core/line.py`` (issue #17).

References from outside the module: bang-bang and cruise profiles solved by hand, the phase-plane distances
``integral v / Up(v) dv`` and ``integral v / -Lo(v) dv`` by scipy's quad on the envelopes re-derived here from the
axis data, and the documented zero-length and start-speed rules.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from tmc_mujoco import AxisModel, InfeasibleStateError, InvalidParameter
from tmc_mujoco.core.line import plan_line, switching_curves

X = AxisModel(0.0, 1.0, 1.0)  # A = +-1 m/s^2


def test_zero_length_plan_and_messages():
    y = AxisModel(-1.0, 2.0, 1.0)
    p = plan_line([X, y], (0.1, 0.2), (0.1, 0.2))
    assert p.axes == (X, y) and p.start == (0.1, 0.2) and p.goal == (0.1, 0.2)
    assert (p.length, p.direction, p.v0, p.v_peak, p.v_cap, p.arcs) == (0.0, (0.0, 0.0), 0.0, 0.0, math.inf, ())
    assert p.duration == 0.0
    with pytest.raises(InfeasibleStateError, match=r"^start equals goal but v0 = 0\.5 m/s: no line to brake along$"):
        plan_line([X, y], (0.1, 0.2), (0.1, 0.2), v0=0.5)
    with pytest.raises(InvalidParameter,
                       match=r"^start and goal must be sequences of numbers \[m\], got \[None\] and \[1\.0\]$"):
        plan_line([X], [None], [1.0])


def test_bang_bang_path_by_hand():
    # 1 m rest to rest at +-1 m/s^2: s = t^2/2 up to t = 1, then s = 1 - (2 - t)^2/2; T = 2
    p = plan_line([X, AxisModel(-1.0, 1.0, 1.0)], (0.0, 0.3), (1.0, 0.3))  # the second axis holds (d = 0)
    assert p.duration == pytest.approx(2.0, rel=1e-15) and p.v_cap == math.inf
    t = np.array([-0.5, 0.25, 0.5, 1.5, 1.75])
    got = p.path_at(t)
    want = np.array([[0.0, 0.0, 0.0], [0.03125, 0.25, 1.0], [0.125, 0.5, 1.0], [0.875, 0.5, -1.0],
                     [1 - 0.03125, 0.25, -1.0]])
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-15)
    assert tuple(p.path_at(1.5)) == pytest.approx((0.875, 0.5, -1.0), rel=1e-14)  # only the braking arc
    end = p.path_at(p.duration)
    assert tuple(end) == (1.0, 0.0, 0.0)  # exactly, as documented
    assert tuple(p.path_at(3.0)) == (1.0, 0.0, 0.0)


def test_start_is_exact_and_braking_input_on_its_bound():
    ax = AxisModel(-1.0, 1.0, 2.0)
    p = plan_line([ax, AxisModel(-0.5, 2.0, 1.0)], (0.0, 0.0), (0.3, 0.7))
    assert tuple(p.state_at(0.0)[:, 0]) == (0.0, 0.0)  # from the start point, not goal - L*d
    assert tuple(p.state_at(p.duration)[:, 0]) == (0.3, 0.7)
    q = plan_line([ax], (0.0,), (1.0,))
    t_brake = q.arcs[-1].t0 + 0.5 * q.arcs[-1].duration
    assert q.arcs[-1].kind == "brake"
    assert q.control_at(t_brake)[0] == pytest.approx(-2.0, rel=1e-12)  # time-optimal braking: on u_min
    assert q.control_at(0.5 * q.arcs[0].duration)[0] == pytest.approx(2.0, rel=1e-12)


def test_start_speed_rules():
    u = AxisModel(0.5, 1.0, 1.0)  # unstable: brakes only from below 1/0.5 = 2 m/s
    for v0 in (2.0, 2.5):
        with pytest.raises(InfeasibleStateError,
                           match=rf"^v0 = {v0} m/s is not below the line's highest admissible path speed 2\.0 m/s$"):
            plan_line([u], (0.0,), (100.0,), v0=v0)
    capped = AxisModel(0.0, 1.0, 1.0, v_max=0.5)
    p = plan_line([capped], (0.0,), (1.0,), v0=0.5)  # at the cap is allowed: cruise 0.875 m, brake 0.125 m
    assert p.v_cap == 0.5 and p.duration == pytest.approx(0.875 / 0.5 + 0.5, rel=1e-14)
    assert tuple(p.path_at(-1.0)) == (0.0, 0.5, 0.0)
    short = plan_line([X], (0.0,), (0.1,), v0=0.4)  # T < 1 s: at rest after T, not at v0
    assert short.duration < 1.0
    assert tuple(short.path_at(0.5 * (short.duration + 1.0))) == (0.1, 0.0, 0.0)


CURVE_CASES = [
    ([AxisModel(-1.0, 1.0, 2.0, -1.0), AxisModel(0.3, 2.0, 1.0, -1.5), AxisModel(0.0, -1.0, 3.0, -2.0)],
     (0.0, 0.0, 0.0), (1.0, 0.8, -0.5), 0.2),
    # along d = (2, 2, 1)/3 over 9 m: Up = min(0.5v + 4, 3, 4 - v) breaks at v = 1 (root 4),
    # Lo = max(0.5v - 4, -3, -v - 4) at v = 2 (root 8)
    ([AxisModel(0.5, 1.0, 8 / 3), AxisModel(0.0, 1.0, 2.0), AxisModel(-1.0, 1.0, 4 / 3)],
     (0.0, 0.0, 0.0), (6.0, 6.0, 3.0), 0.3),
]


@pytest.mark.parametrize("axes, start, goal, v0", CURVE_CASES)
def test_switching_curves_against_quadrature(axes, start, goal, v0):
    p = plan_line(axes, start, goal, v0=v0)
    d = np.array(p.direction)
    lines = []
    for ax, di in zip(axes, d, strict=True):  # v' in [a v + lo, a v + hi] with (lo, hi) = sorted(b u / d)
        e = sorted((ax.b * ax.u_min / di, ax.b * ax.u_max / di))
        lines.append((ax.a, e[0], e[1]))

    def up(v):
        return min(a * v + hi for a, lo, hi in lines)

    def lo_env(v):
        return max(a * v + lo for a, lo, hi in lines)

    speeds = np.array([0.0, 0.1, 0.3, 0.6, 0.9, 1.2, 1.5, 2.5, 3.5])
    acc, brk = switching_curves(p, speeds)
    for w, fa, fb in zip(speeds, acc, brk, strict=True):
        if not (up(w) > 0 and lo_env(w) < 0):  # at or beyond a root of either envelope: no curve
            assert fa == math.inf and fb == -math.inf
            continue
        if w < v0:
            assert fa == math.inf
        else:
            ref = quad(lambda v: v / up(v), v0, w, epsabs=1e-13, epsrel=1e-12, limit=200)[0]
            assert fa == pytest.approx(ref, rel=1e-9, abs=1e-12)
        ref = quad(lambda v: v / -lo_env(v), 0.0, w, epsabs=1e-13, epsrel=1e-12, limit=200)[0]
        assert fb == pytest.approx(p.length - ref, rel=1e-9, abs=1e-12)
    capped = plan_line([AxisModel(0.0, 1.0, 1.0, v_max=0.5)], (0.0,), (1.0,))
    acc, brk = switching_curves(capped, [0.25, 0.5, 0.75])
    assert acc[0] == pytest.approx(0.03125, rel=1e-14) and brk[0] == pytest.approx(1 - 0.03125, rel=1e-14)
    assert list(acc[1:]) == [math.inf, math.inf] and list(brk[1:]) == [-math.inf, -math.inf]  # at the cap, beyond


# --- the envelope helpers, on lines solved by hand ------------------------------------------------------------------
def test_envelope_pieces_by_hand():
    from tmc_mujoco.core.line import _envelope

    # min(-v + 2, 1.5): the constant binds up to v = 0.5, then -v + 2 down to its root v = 2
    pieces, root = _envelope([(-1.0, 2.0, 0), (0.0, 1.5, 1)], True, math.inf)
    assert pieces == [(0.0, 0.5, 0.0, 1.5, 1), (0.5, 2.0, -1.0, 2.0, 0)] and root == 2.0
    # a tie at v = 0 goes to the line that stays lowest: -v + 1 (root 1), not the constant 1
    pieces, root = _envelope([(0.0, 1.0, 0), (-1.0, 1.0, 1)], True, math.inf)
    assert pieces == [(0.0, 1.0, -1.0, 1.0, 1)] and root == 1.0
    # three lines through (1, 1): after v = 1 the steepest, -2v + 3, binds down to its root 1.5
    pieces, root = _envelope([(0.0, 1.0, 0), (-1.0, 2.0, 1), (-2.0, 3.0, 2)], True, math.inf)
    assert pieces == [(0.0, 1.0, 0.0, 1.0, 0), (1.0, 1.5, -2.0, 3.0, 2)] and root == 1.5
    # lower envelope max(0.5v - 1, -2): braking weakens with speed; the root v = 2 is the brake-speed limit
    pieces, root = _envelope([(0.5, -1.0, 0), (0.0, -2.0, 1)], False, math.inf)
    assert pieces == [(0.0, 2.0, 0.5, -1.0, 0)] and root == 2.0
    pieces, root = _envelope([(0.5, -1.0, 0)], False, 1.5)  # a cap below the root: no root
    assert pieces == [(0.0, 1.5, 0.5, -1.0, 0)] and root == math.inf


def test_terminal_and_brake_speeds_by_hand():
    from tmc_mujoco.core.line import v_brake_of, v_term_of

    assert v_term_of([(0.0, 4.0, -0.5, 2.0, 0)]) == 4.0  # a damped binding axis: -c/a
    assert v_term_of([(0.0, 1.0, 0.0, 1.5, 1), (1.0, 4.0, -0.5, 2.0, 0)]) == 4.0
    assert v_term_of([(0.0, 3.0, -0.5, 2.0, 0)]) == math.inf  # cut by a cap before its root
    assert v_term_of([(0.0, 4.0, 0.5, 2.0, 0)]) == math.inf  # unstable: Up has no root
    assert v_brake_of([(0.0, 4.0, 0.25, -1.0, 0)]) == 4.0  # an unstable axis brakes only below -c/a
    assert v_brake_of([(0.0, 1.0, 0.0, -2.0, 1), (1.0, 4.0, 0.25, -1.0, 0)]) == 4.0
    assert v_brake_of([(0.0, 3.0, 0.25, -1.0, 0)]) == math.inf
    assert v_brake_of([(0.0, 4.0, -0.25, -1.0, 0)]) == math.inf


def test_arc_time_and_speed_down_by_hand():
    from scipy.integrate import solve_ivp

    from tmc_mujoco.core.line_arcs import arc_time, speed_down

    assert arc_time(-1.0, 2.0, 2.0, 2.0) == 0.0  # at an equilibrium speed, staying there: no time
    assert arc_time(-1.0, 2.0, 2.0, 3.0) == math.inf  # from it to elsewhere: never
    assert arc_time(0.0, 1.0, 0.5, 2.0) == pytest.approx(1.5, rel=1e-15)  # v' = 1
    # the speed 0.3 s before a braking arc v' = -v - 2 ends at 0.5 m/s, by integrating backward
    sol = solve_ivp(lambda _t, v: [-v[0] - 2.0], (0.3, 0.0), [0.5], rtol=1e-12, atol=1e-14)
    assert speed_down(-1.0, -2.0, 0.5, 0.3) == pytest.approx(sol.y[0, -1], rel=1e-10)
