"""AxisModel with v_max and coulomb: validation, plans and their arcs, min_time, sync, and the frictional tick map."""

from __future__ import annotations

import math

import numpy as np
import pytest
from limits_ref import Ref
from scipy.integrate import solve_ivp

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.core.sync import plan_synchronized
from tmc_mujoco.errors import InvalidParameter, SyncError


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"v_max": 0.0}, r"^v_max must be > 0 m/s \(inf: no cap\), got 0.0$"),
    ({"v_max": -1.0}, r"^v_max must be > 0 m/s"),
    ({"v_max": math.nan}, r"^v_max must be > 0 m/s"),
    ({"v_max": "fast"}, r"^v_max must be a number > 0"),
    ({"coulomb": -0.1}, r"^coulomb must be >= 0 \(units of u\), got -0.1$"),
    ({"coulomb": math.inf}, r"^coulomb must be a finite number"),
    ({"coulomb": 1.0}, r"^coulomb = 1.0 must be below both bounds' magnitudes \(u_max = 2.0, u_min = -1.0\)"),
])
def test_invalid_limits_are_refused_in_one_line(kwargs, match):
    with pytest.raises(InvalidParameter, match=match):
        AxisModel(-0.5, 1.0, 2.0, -1.0, **kwargs)


def test_limits_are_keyword_only_and_the_default_is_unchanged():
    with pytest.raises(TypeError):
        AxisModel(-0.5, 1.0, 2.0, -1.0, 0.5)  # v_max positionally
    plain = AxisModel(-0.5, 1.0, 2.0, -1.0)
    assert not plain.limited and plain.v_max == math.inf and plain.coulomb == 0.0
    p = plain.plan((0.0, 0.0), 1.0)
    assert p.pieces == p.arcs and [q.kind for q in p.pieces] == ["bang", "final"]
    assert p.arcs[1].start == p.switch_time and p.arcs[1].x0 == p.switch_state
    assert p.first_change == p.switch_time
    assert plain.scaled(bound_scale=0.5) == AxisModel(-0.5, 1.0, 1.0, -0.5)


def test_plan_arcs_describe_a_cruise_completely():
    m = AxisModel(-0.5, 2.0, 1.5, v_max=0.6, coulomb=0.3)
    p = m.plan((0.0, 0.0), 2.0)
    kinds = [q.kind for q in p.arcs]
    assert kinds == ["bang", "cruise", "final"]
    assert p.controls == (1.5, -1.5) and p.first_change == p.arcs[1].start
    assert p.arcs[1].u == pytest.approx((0.3 * 2.0 + 0.5 * 0.6) / 2.0)  # (F - a*v_max)/b
    assert p.switch_time == p.arcs[2].start and p.switch_state == p.arcs[2].x0
    assert p.duration == pytest.approx(float(Ref(-0.5, 3.0, -3.0, 0.6, 0.6).min_time(-2.0, 0.0)), rel=1e-13)
    t = np.linspace(0, p.duration, 500)
    assert np.max(np.abs(p.state_at(t)[:, 1])) <= 0.6 * (1 + 1e-12)
    assert p.state_at(p.duration).tolist() == [2.0, 0.0] and p.control_at(p.duration) == 0.0


def test_min_time_equals_plan_elementwise():
    m = AxisModel(0.4, -2.0, 1.0, -1.5, v_max=0.9, coulomb=0.3)
    x1 = np.linspace(-3, 3, 13)
    x2 = np.linspace(-1.5, 1.5, 11)
    t = m.min_time(x1[:, None], x2[None, :], 0.5)
    for i, a in enumerate(x1):
        for j, b in enumerate(x2):
            # the array path (numpy) and the scalar plan (libm) may differ by a few ulps
            assert t[i, j] == pytest.approx(m.plan((a, b), 0.5).duration, rel=2e-15, abs=0.0)


def test_velocity_bounds_widened_by_friction_not_narrowed_by_the_cap():
    m = AxisModel(0.5, 1.0, 1.0, v_max=0.2, coulomb=0.25)
    assert m.velocity_bounds == (-(1.0 + 0.25) / 0.5, (1.0 + 0.25) / 0.5)
    p = m.plan((-1.0, 1.0), 0.0)  # five times the cap toward the target: braked back to it, then cruise
    assert [q.kind for q in p.arcs] == ["bang", "cruise", "final"] and p.arcs[0].u == -1.0
    assert p.arcs[1].x0[1] == pytest.approx(0.2, rel=1e-15)


def _ode_end(m: AxisModel, plan):
    """The plan's inputs integrated by scipy under the discontinuous friction (restart at v = 0)."""
    x, v = plan.x0
    fric = m.friction_acc
    for p in plan.arcs:
        t = 0.0
        while t < p.duration:
            if v == 0.0 and abs(m.b * p.u) <= fric:
                break  # stuck for the rest of the piece
            d = np.sign(v) if v != 0.0 else np.sign(m.b * p.u)

            def f(_, y, d=d, u=p.u):
                return [y[1], m.a * y[1] + m.b * u - fric * d]

            def zero(_, y):
                return y[1]

            zero.terminal = True
            sol = solve_ivp(f, (0.0, p.duration - t), [x, v], method="DOP853", rtol=1e-13, atol=1e-15,
                            events=zero if v != 0.0 else None)
            x, v = sol.y[0, -1], sol.y[1, -1]
            t += sol.t[-1]
            v = 0.0 if sol.status == 1 else v
    return x, v


@pytest.mark.parametrize(("a", "b", "u", "x0", "target", "v_max", "coulomb"), [
    (-0.5, 2.0, 1.5, (0.0, 0.0), 2.0, 0.6, 0.3),
    (0.0, -1.0, 2.0, (1.0, 0.4), 0.0, 0.5, 0.5),  # split arc: moving away
    (0.3, 1.0, 2.0, (0.0, -0.3), 1.0, math.inf, 0.2),
    (-2.0, 4.0, 1.0, (0.0, 0.0), 5.0, 1.0, 0.1),  # terminal velocity 1.8 above the cap
])
def test_plans_integrated_by_scipy_end_at_the_target(a, b, u, x0, target, v_max, coulomb):
    m = AxisModel(a, b, u, v_max=v_max, coulomb=coulomb)
    x, v = _ode_end(m, m.plan(x0, target))
    assert abs(x - target) <= 1e-9 and abs(v) <= 1e-9


# --- synchronized -----------------------------------------------------------------------------------------------


def test_synchronized_with_caps_and_friction_arrive_together():
    axes = [AxisModel(-0.5, 2.0, 1.5, v_max=0.6, coulomb=0.3), AxisModel(0.0, 1.0, 1.0, coulomb=0.2),
            AxisModel(0.3, 1.0, 2.0, u_min=-1.0, v_max=0.5, coulomb=0.1), AxisModel(-1.0, 1.0, 1.0)]
    sp = plan_synchronized(axes, [(0, 0)] * 4, [2.0, 0.3, -0.5, 0.1])
    assert sp.slowest == 0
    for axis, lam, plan in zip(axes, sp.scales, sp.plans, strict=True):
        assert plan.duration == pytest.approx(sp.t_sync, rel=1e-10)
        assert plan.axis.coulomb == axis.coulomb and plan.axis.v_max == axis.v_max
        assert lam == 1.0 or lam * min(axis.u_max, -axis.u_min) > axis.coulomb


def test_min_time_non_increasing_in_the_bound_scale_with_friction_and_cap():
    m = AxisModel(0.3, 1.0, 2.0, u_min=-1.0, v_max=0.5, coulomb=0.1)
    lams = np.geomspace(0.1 * (1 + 1e-6), 1.0, 60)
    t = [m.scaled(bound_scale=float(s)).plan((0.0, 0.0), -0.5).duration for s in lams]
    assert all(x >= y for x, y in zip(t, t[1:], strict=False))


def test_friction_bounds_the_slow_down_of_a_moving_axis():
    # A moving axis with inputs barely above its friction coasts: T*(lambda) stays finite as lambda -> lambda_min.
    axes = [AxisModel(-0.5, 2.0, 1.5, v_max=0.6, coulomb=0.3), AxisModel(0.0, 1.0, 1.0, coulomb=0.2)]
    with pytest.raises(SyncError, match=r"^axis 1: friction bounds the slow-down: .* bound scaling cannot"):
        plan_synchronized(axes, [(0, 0), (0, 0.1)], [2.0, 0.3])


def test_an_axis_friction_keeps_from_slowing_waits_at_rest_then_moves_at_full_bounds():
    # z-like: strong downward, weak upward bound; a short move beside a long one. The weak bound must beat the
    # friction, so scaling cannot stretch the move; from rest it waits (held by its friction) for T_sync - T*.
    slow = AxisModel(-0.9, 0.05, 60.0, coulomb=2.0)
    short = AxisModel(-1.3, 0.33, 20.0, u_min=-80.0, coulomb=1.5)
    t_slow = slow.plan((0.0, 0.0), 0.4).duration  # planned here, independently of the synchronization
    t_short = short.plan((0.0, 0.0), -0.05).duration
    assert t_short < 0.5 * t_slow
    sp = plan_synchronized([slow, short], [(0.0, 0.0), (0.0, 0.0)], [0.4, -0.05])
    assert sp.t_sync == t_slow and sp.delays[0] == 0.0
    assert sp.scales[1] == 1.0 and sp.plans[1].duration == t_short
    assert sp.delays[1] == pytest.approx(t_slow - t_short, rel=1e-15) and sp.arrival_times[1] == t_slow
    # moving, it cannot wait
    with pytest.raises(SyncError, match=r"^axis 1: friction bounds the slow-down: .* cannot wait"):
        plan_synchronized([slow, short], [(0.0, 0.0), (0.0, -0.01)], [0.4, -0.05])


# --- the frictional tick map ----------------------------------------------------------------------------------


@pytest.mark.parametrize(("v", "u", "n"), [(0.5, 1.0, 7), (0.05, -2.0, 9), (-0.2, 0.3, 40), (0.0, 2.0, 5),
                                           (0.0, 0.2, 5), (0.01, 0.1, 30)])
def test_tick_map_with_friction_follows_the_coulomb_axis(v, u, n):
    a, b, c, h = -0.8, 2.0, 0.25, 2e-3
    tm = TickMap.zero_order_hold(a, b, h, coulomb=c)
    x_n, v_n = tm.advance(0.1, v, u, n)
    m = AxisModel(a, b, 3.0, coulomb=c)
    plan_like = type("P", (), {})()
    plan_like.x0 = (0.1, v)
    plan_like.arcs = [type("Q", (), {"duration": n * h, "u": u})()]
    if v == 0.0 and abs(u) <= c:
        assert (x_n, v_n) == (0.1, 0.0)  # stuck
        return
    x_ref, v_ref = _ode_end(m, plan_like)
    assert x_n == pytest.approx(x_ref, abs=1e-13) and v_n == pytest.approx(v_ref, abs=1e-12)


def test_tick_map_hold_input_keeps_the_velocity():
    tm = TickMap.zero_order_hold(-0.8, 2.0, 2e-3, coulomb=0.25)
    for v in (0.3, -0.7):
        x, w = tm.advance(0.0, v, tm.hold_input(v), 100)
        assert w == pytest.approx(v, rel=1e-13) and x == pytest.approx(100 * 2e-3 * v, rel=1e-12)


# --- one plan type: every plan is its pieces ---------------------------------------------------------------------

_PIECE_AXES = [
    AxisModel(-0.5, 1.0, 2.0, -1.0),  # damped, asymmetric, two arcs
    AxisModel(0.0, -1.5, 1.0, -2.0),  # undamped, b < 0
    AxisModel(0.4, 2.0, 1.0),  # unstable
    AxisModel(-0.5, 2.0, 1.5, v_max=0.6, coulomb=0.3),  # cap and friction
    AxisModel(0.3, -1.0, 2.0, -1.5, coulomb=0.4),  # unstable with friction
]


@pytest.mark.parametrize("m", _PIECE_AXES)
@pytest.mark.parametrize("x0, target", [((0.0, 0.0), 1.0), ((1.0, 0.5), -0.5), ((-0.3, -0.4), 0.8)])
def test_every_plan_is_its_pieces_integrated_independently(m, x0, target):
    """Each piece, integrated by scipy from its start state with its input, ends where the next begins, the last at
    the target at rest; the pieces tile [0, T*], and controls/switch data are read from them."""
    p = m.plan(x0, target)
    pieces = p.pieces
    assert pieces == p.arcs and pieces[0].start == 0.0 and pieces[0].x0 == p.x0
    assert pieces[-1].kind == "final" and pieces[-1].x0 == p.switch_state and pieces[-1].start == p.switch_time
    assert p.controls == (pieces[0].u, pieces[-1].u)
    fric = abs(m.b) * m.coulomb
    for k, q in enumerate(pieces):
        assert q.start == (pieces[k - 1].end if k else 0.0)

        def rhs(_t, y, q=q):
            if q.kind == "cruise":
                return [y[1], 0.0]
            return [y[1], m.a * y[1] + m.b * q.u - fric * np.sign(q.x0[1] if q.x0[1] != 0.0 else q.acc)]

        end = solve_ivp(rhs, (0.0, q.duration), list(q.x0), rtol=1e-12, atol=1e-13).y[:, -1]
        want = pieces[k + 1].x0 if k + 1 < len(pieces) else (target, 0.0)
        assert end == pytest.approx(want, abs=1e-8)
    assert p.state_at(p.duration).tolist() == [target, 0.0]


def test_plans_are_immutable_and_pickle_to_equal_plans():
    import pickle

    for m in _PIECE_AXES:
        p = m.plan((0.2, -0.1), 1.0)
        with pytest.raises(AttributeError):
            p.switch_time = 0.0
        with pytest.raises(AttributeError):
            p.pieces[0].u = 0.0
        q = pickle.loads(pickle.dumps(p))
        assert q == p and hash(q) == hash(p) and q.pieces == p.pieces
        assert p != m.plan((0.2, -0.1), 1.5)


def test_plan_at_the_target_has_no_piece():
    for m in _PIECE_AXES:
        p = m.plan((1.0, 0.0), 1.0)
        assert p.pieces == () and p.duration == 0.0 and p.controls == (0.0, 0.0) and p.switch_state == (1.0, 0.0)
        assert p.state_at([0.0, 1.0]).tolist() == [[1.0, 0.0], [1.0, 0.0]] and p.first_change == 0.0
