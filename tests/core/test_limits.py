"""Minimum time with a velocity cap and Coulomb friction (core/limits.py).

Expected values: hand-solved closed forms (a = 0), a 50-digit event-driven reference (tests/limits_ref.py) and an
event-driven scipy integration of the returned pieces under the discontinuous friction law.

The tests below the mutation-run mark were written against that run's survivors (issue #17).

Expected values: the 50-digit event-driven reference (tests/limits_ref.py, no phi/psi, no durations equation, no
Newton), hand-solved double-integrator cases, and the physics of the pieces (continuity of the state from piece to
piece under the explicit solution in 50 digits, braking against the velocity, the hold input ``sigma*(F - a*v_max)/b``).
"""
from __future__ import annotations

import math
import random
from decimal import Decimal, localcontext

import numpy as np
import pytest
from limits_ref import D, Ref
from scipy.integrate import solve_ivp

from tmc_mujoco.core import limits, planner


def _axis(a, acc_pos, acc_neg, fric=0.0, v_max=math.inf, b=1.0):
    """A limits.LimitAxis for b > 0 (u = acc/b)."""
    return limits.LimitAxis(a, acc_pos, acc_neg, acc_pos / b, acc_neg / b, fric, v_max)


# --- hand-solved: the double integrator ------------------------------------------------------------------------------


def test_double_integrator_cruise_closed_form():
    # b = 2, u in [-1.5, 1.5], coulomb 0.3 (F = 0.6): A1 = 3 - 0.6, A2 = -(3 + 0.6); v_max 0.8; 2 m from rest.
    ax = _axis(0.0, 3.0, -3.0, 0.6, 0.8, b=2.0)
    a1, a2, vm, d = 2.4, 3.6, 0.8, 2.0
    cruise = (d - vm**2 / (2 * a1) - vm**2 / (2 * a2)) / vm
    expected = vm / a1 + cruise + vm / a2
    p = limits.pieces(ax, -d, 0.0)
    assert [q[5] for q in p] == ["bang", "cruise", "final"]
    assert limits.duration(ax, -d, 0.0) == pytest.approx(expected, rel=1e-15)
    assert p[1][1] == pytest.approx(0.6 / 2.0, rel=1e-15)  # hold input: friction over b (a = 0)
    assert p[1][0] == pytest.approx(cruise, rel=1e-14)


def test_double_integrator_friction_without_cruise_closed_form():
    ax = _axis(0.0, 3.0, -3.0, 0.6, 5.0, b=2.0)
    vs = math.sqrt(2 * 2.0 / (1 / 2.4 + 1 / 3.6))
    assert limits.duration(ax, -2.0, 0.0) == pytest.approx(vs / 2.4 + vs / 3.6, rel=1e-15)


def test_double_integrator_split_arc_closed_form():
    # 1 m right of the target moving away at 0.5 m/s: brake with A_neg - F to rest at 1 + 0.5^2/(2*3.6), then
    # a rest-to-rest move left with A_neg + F = -2.4 and A_pos + F = 3.6.
    ax = _axis(0.0, 3.0, -3.0, 0.6, b=2.0)
    d = 1.0 + 0.25 / 7.2
    vs = math.sqrt(2 * d / (1 / 2.4 + 1 / 3.6))
    p = limits.pieces(ax, 1.0, 0.5)
    assert [q[5] for q in p] == ["bang", "bang", "final"]
    assert p[0][1] == p[1][1] == -1.5  # one input across v = 0, two pieces
    assert p[1][3] == pytest.approx(d, rel=1e-15) and p[1][4] == 0.0
    assert limits.duration(ax, 1.0, 0.5) == pytest.approx(0.5 / 3.6 + vs / 2.4 + vs / 3.6, rel=1e-15)


def test_recovery_from_above_the_cap_closed_form():
    # 1.2 m/s toward the target 3 m away with a 0.8 m/s cap: brake to the cap, cruise |s|, brake along the curve.
    ax = _axis(0.0, 3.0, -3.0, 0.6, 0.8, b=2.0)
    s = -3.0 + 1.2**2 / 7.2
    expected = 0.4 / 3.6 + (-s) / 0.8 + 0.8 / 3.6
    p = limits.pieces(ax, -3.0, 1.2)
    assert [q[5] for q in p] == ["bang", "cruise", "final"] and p[0][1] == -1.5
    assert limits.duration(ax, -3.0, 1.2) == pytest.approx(expected, rel=1e-14)


# --- the 50-digit reference ----------------------------------------------------------------------------------------


def _cases(n, seed):
    rng = random.Random(seed)
    out = []
    while len(out) < n:
        a = rng.choice([0.0, -2.0, -0.3, 0.5, 1e-9, -1e-7, -6.0, 1.5])
        ap, an = rng.uniform(0.5, 3.0), -rng.uniform(0.5, 3.0)
        fric = rng.choice([0.0, rng.uniform(0.0, 0.9) * min(ap, -an)])
        vm = rng.choice([math.inf, rng.uniform(0.05, 2.0), rng.uniform(0.05, 0.5)])
        xi = rng.choice([rng.uniform(-3, 3), rng.uniform(-300, 300), 0.0])
        v = rng.choice([0.0, rng.uniform(-2.5, 2.5)])
        ax = _axis(a, ap, an, fric, vm)
        # a > 0 far from the target hovers at the band edge for ~a*|xi| e-foldings: beyond the reference's 50 digits
        if (xi, v) != (0.0, 0.0) and limits.feasible(ax, v) and (a <= 0.0 or a * abs(xi) < 30.0):
            out.append((ax, xi, v))
    return out


@pytest.mark.parametrize("ax, xi, v", _cases(160, 11))
def test_min_time_matches_50_digit_reference(ax, xi, v):
    ref = Ref(ax.a, ax.acc_pos, ax.acc_neg, ax.fric, None if math.isinf(ax.v_max) else ax.v_max)
    expected = float(ref.min_time(xi, v))
    assert limits.duration(ax, xi, v) == pytest.approx(expected, rel=1e-12, abs=1e-300)


def test_reference_regimes_covered():
    kinds = {tuple(q[5] for q in limits.pieces(ax, xi, v)) for ax, xi, v in _cases(160, 11)}
    assert {("bang", "cruise", "final"), ("bang", "bang", "cruise", "final"), ("bang", "bang", "final"),
            ("bang", "final")} <= kinds


# --- the pieces, integrated under the discontinuous friction law -----------------------------------------------------


def _integrate(ax, pieces, b=1.0):
    """Follow the pieces' inputs open loop with scipy, restarting at every v = 0 (friction's sign)."""
    x, v = pieces[0][3], pieces[0][4]
    vmax_seen = abs(v)
    for dur, u, _, _, _, _ in pieces:
        t = 0.0
        while t < dur:
            direction = np.sign(v) if v != 0.0 else np.sign(b * u)
            if v == 0.0 and abs(b * u) <= ax.fric:
                direction = 0.0  # stuck: no motion while the input is inside the friction band

            def f(_, y, d=direction, u=u):
                return [y[1], ax.a * y[1] + b * u - ax.fric * d] if d else [0.0, 0.0]

            def stop(_, y):
                return y[1]

            stop.terminal, stop.direction = True, 0
            sol = solve_ivp(f, (0.0, dur - t), [x, v], method="DOP853", rtol=1e-13, atol=1e-15,
                            events=stop if v != 0.0 else None)
            x, v = sol.y[0, -1], sol.y[1, -1]
            vmax_seen = max(vmax_seen, float(np.max(np.abs(sol.y[1]))))
            t += sol.t[-1]
            if sol.status == 1:
                v = 0.0
    return x, v, vmax_seen


@pytest.mark.parametrize("ax, xi, v", _cases(40, 5))
def test_pieces_integrated_open_loop_end_at_the_target(ax, xi, v):
    p = limits.pieces(ax, xi, v)
    x_end, v_end, vmax_seen = _integrate(ax, p)
    scale = max(1.0, abs(xi))
    assert abs(x_end) <= 1e-9 * scale and abs(v_end) <= 1e-9 * max(1.0, abs(v))
    if abs(v) <= ax.v_max:
        assert vmax_seen <= ax.v_max * (1 + 1e-9)


def test_state_at_follows_the_pieces_and_ends_on_the_target():
    ax = _axis(-0.7, 2.0, -1.5, 0.4, 0.6)
    arcs = limits.build(ax, (1.0, -0.3), 4.0, 1.0 - 4.0, 0.0)
    t_end = arcs[-1].end
    t = np.linspace(0.0, t_end, 2001)
    xs = limits.state_at(ax.a, arcs, 4.0, t)
    assert np.max(np.abs(xs[:, 1])) <= 0.6 * (1 + 1e-12)
    assert xs[0].tolist() == [1.0, -0.3] and xs[-1].tolist() == [4.0, 0.0]
    for p in arcs[1:]:  # continuity at every piece boundary
        before = limits.state_at(ax.a, arcs, 4.0, np.nextafter(p.start, 0.0))
        assert before == pytest.approx(np.array(p.x0), abs=1e-12)
    assert limits.control_at(arcs, t_end + 1.0) == 0.0


# --- vectorized, curve, law --------------------------------------------------------------------------------------


def test_min_time_array_equals_scalar_elementwise():
    ax = _axis(0.4, 2.0, -1.0, 0.3, 0.9)
    xi = np.linspace(-5, 5, 41)[:, None]
    v = np.linspace(-7, 7, 29)[None, :]  # the band is (-2.3/0.4, 1.3/0.4): both ends outside
    t = limits.min_time(ax, xi, v)
    for i in range(xi.shape[0]):
        for j in range(v.shape[1]):
            w = float(v[0, j])
            want = limits.duration(ax, float(xi[i, 0]), w) if limits.feasible(ax, w) else math.inf
            # numpy's exp/log1p and libm's differ in the last bit for a few % of arguments: a few ulps
            assert t[i, j] == (want if math.isinf(want) else pytest.approx(want, rel=2e-15, abs=0.0))
    assert np.isinf(t[:, 0]).all() and np.isinf(t[:, -1]).all() and math.isnan(limits.min_time(ax, math.nan, 0.0))


def test_frictionless_uncapped_pieces_match_the_plain_planner():
    rng = random.Random(3)
    for _ in range(200):
        a, xi, v = rng.choice([-1.0, 0.0, 0.3]), rng.uniform(-4, 4), rng.uniform(-1, 1)
        ax = _axis(a, 1.5, -2.0)
        t1, t2, _, _ = planner.solve_one(a, 1.5, -2.0, xi, v)
        assert limits.duration(ax, xi, v) == pytest.approx(t1 + t2, rel=1e-13)


def test_switching_curve_branches_shift_with_friction():
    ax = _axis(-0.5, 2.0, -2.0, 0.5)
    ref = Ref(-0.5, 2.0, -2.0, 0.5)
    for v in (-1.2, -0.1, 0.3, 1.7):
        gamma = float(ref.curve(v))
        assert limits.switching_function(ax, gamma, v) == pytest.approx(0.0, abs=1e-15)
    # friction helps braking: the frictional curve lies closer to the target
    assert abs(float(ref.curve(1.0))) < abs(float(Ref(-0.5, 2.0, -2.0, 0.0).curve(1.0)))


def test_control_holds_the_cap_and_brakes_above_it():
    ax = _axis(-0.5, 2.0, -2.0, 0.5, 0.8)
    hold = (0.5 + 0.5 * 0.8) / 1.0  # sigma*(F - a*v_max)/b
    assert limits.control(ax, -5.0, 0.8) == pytest.approx(hold)
    assert limits.control(ax, -5.0, 0.5) == 2.0
    assert limits.control(ax, -5.0, 0.9) == -2.0
    assert limits.control(ax, 5.0, -0.8) == pytest.approx(-hold)
    assert limits.control(ax, 0.0, 0.0) == 0.0


def test_min_time_monotone_in_the_cap_and_the_friction():
    base = dict(a=-0.4, acc_pos=2.0, acc_neg=-1.5)
    caps = [0.2, 0.4, 0.8, 1.6, math.inf]
    t_cap = [limits.duration(_axis(**base, fric=0.3, v_max=c), -3.0, 0.1) for c in caps]
    assert all(x > y for x, y in zip(t_cap, t_cap[1:-1], strict=False)) and t_cap[-2] >= t_cap[-1]
    t_f = [limits.duration(_axis(**base, fric=f), -3.0, 0.1) for f in (0.0, 0.3, 0.6, 1.2)]
    assert all(x < y for x, y in zip(t_f, t_f[1:], strict=False))


# --- the survivors of a mutation run (issue #17) ----------------------------------------------------------------------

def _ref(ax):
    return Ref(ax.a, ax.acc_pos, ax.acc_neg, ax.fric, None if math.isinf(ax.v_max) else ax.v_max)


def _ref_time(ax, xi, v, xi_lo=0.0) -> float:
    with localcontext() as c:
        c.prec = 50
        return float(_ref(ax).min_time(D(xi) + D(xi_lo), v))


def _on_curve(ax, v):
    """``(xi, xi_lo)``: the curve's position at v (50 digits) as a float and the float of the remainder."""
    with localcontext() as c:
        c.prec = 50
        g = _ref(ax).curve(v)
        hi = float(g)
        return hi, float(g - D(hi))


def _final_time(ax, v) -> float:
    """Time from v to rest braking along the curve (friction included), in 50 digits."""
    with localcontext() as c:
        c.prec = 50
        r = _ref(ax)
        acc = r.ap + r.f if v < 0 else r.an - r.f
        return float(r._time_to(acc, D(v), Decimal(0)))


# Friction and bounds in binary fractions: A -+ F is exact in floats, as in the reference's 50 digits (otherwise the
# rounding of the braking acceleration alone moves the curve by ~1e-17 relative).
CURVE_AXES = [
    _axis(-0.5, 2.0, -1.5, 0.25),
    _axis(0.0, 1.0, -2.0, 0.25),
    _axis(0.8, 3.0, -2.5, 0.125),
]


# --- next to and on the switching curve: the low part of the position ----------------------------------------------


@pytest.mark.parametrize("ax", CURVE_AXES)
@pytest.mark.parametrize("v", [0.7, -0.45, 1.0])
def test_state_on_the_curve_is_one_final_arc(ax, v):
    """A state on the curve to ~1e-20 (its position in two floats) brakes along it: one piece, the final arc from
    the state itself, braking against v, lasting the time from v to rest."""
    xi, xi_lo = _on_curve(ax, v)
    p = limits.pieces(ax, xi, v, xi_lo)
    assert len(p) == 1
    dur, u, acc, x0, v0, kind = p[0]
    assert kind == "final" and (x0, v0) == (xi, v)
    assert u == (ax.u_neg if v > 0 else ax.u_pos)
    assert acc == (ax.acc_neg - ax.fric if v > 0 else ax.acc_pos + ax.fric)
    assert dur == pytest.approx(_final_time(ax, v), rel=1e-14)


@pytest.mark.parametrize("ax", CURVE_AXES)
@pytest.mark.parametrize("v", [0.7, -0.45])
@pytest.mark.parametrize("offset", [3e-18, -3e-18, 4e-15, -4e-15])
def test_low_part_of_the_position_next_to_the_curve(ax, v, offset):
    """(xi + xi_lo) a few 1e-18..1e-15 (relative) off the curve: T* moves like sqrt(offset) (~1e-9 relative), so
    dropping xi_lo is visible against the 50-digit reference; every entry point passes it on."""
    xi, lo0 = _on_curve(ax, v)
    xi_lo = lo0 + offset * abs(xi)
    expected = _ref_time(ax, xi, v, xi_lo)
    assert limits.duration(ax, xi, v, xi_lo) == pytest.approx(expected, rel=1e-12)
    got = limits.min_time(ax, np.array([xi, xi]), np.array([v, v]), np.array([xi_lo, xi_lo]))
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    plan = limits.build(ax, (xi + 2.0, v), 2.0, xi, xi_lo)
    assert plan[-1].end == pytest.approx(expected, rel=1e-12)


def test_near_the_curve_without_a_low_part():
    """min_time and duration without xi_lo: the position is xi alone (1e-19..1e-17 relative off the curve)."""
    ax = CURVE_AXES[0]
    for v in (0.7, -0.45):
        xi, _ = _on_curve(ax, v)
        expected = _ref_time(ax, xi, v)
        assert limits.duration(ax, xi, v) == pytest.approx(expected, rel=1e-12)
        assert float(limits.min_time(ax, xi, v)) == pytest.approx(expected, rel=1e-12)


def test_low_part_far_from_the_origin():
    """The same at |xi| ~ 250 and ~ 1e6 (the near-curve band is relative to the position's size)."""
    for ax, vs in ((_axis(-0.01, 2.0, -1.5, 0.25), (30.0, -40.0)), (_axis(-3e-4, 2.0, -1.5, 0.25), (2000.0, -2500.0))):
        _low_part_cases(ax, vs)


def _low_part_cases(ax, vs):
    for v in vs:
        xi, lo0 = _on_curve(ax, v)
        for offset in (3e-18, -3e-18):
            xi_lo = lo0 + offset * abs(xi)
            assert limits.duration(ax, xi, v, xi_lo) == pytest.approx(_ref_time(ax, xi, v, xi_lo), rel=1e-12)


def test_on_curve_band_is_relative_to_the_position():
    """Small positions (v = 0.1: |xi| ~ 3e-3): 1e-19 off the curve is outside the on-curve band (2^-64 * |xi|)."""
    ax = _axis(-0.5, 2.0, -1.5, 0.25)
    for v in (0.1, -0.1):
        xi, lo0 = _on_curve(ax, v)
        for off in (1e-19, -1e-19):
            xi_lo = lo0 + off
            assert limits.duration(ax, xi, v, xi_lo) == pytest.approx(_ref_time(ax, xi, v, xi_lo), rel=1e-12)


# --- the target, rest and the defaults -----------------------------------------------------------------------------


def test_at_the_target_no_pieces_and_unit_states_move():
    ax = _axis(-0.5, 2.0, -1.5, 0.3, 0.9)
    assert limits.pieces(ax, 0.0, 0.0) == [] and limits.duration(ax, 0.0, 0.0) == 0.0
    assert limits.build(ax, (1.5, 0.0), 1.5, 0.0, 0.0) == ()
    for xi, v in ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -0.5)):
        assert limits.duration(ax, xi, v) == pytest.approx(_ref_time(ax, xi, v), rel=1e-12)


def test_min_time_nan_and_infeasible():
    ax = _axis(1.0, 1.0, -1.0)
    got = limits.min_time(ax, np.array([np.nan, 0.5, 0.5]), np.array([0.0, np.nan, 5.0]))
    assert np.isnan(got[0]) and np.isnan(got[1]) and got[2] == np.inf


# --- caps: cruise, recovery, hold input ----------------------------------------------------------------------------


def test_cruise_from_a_moving_state_and_a_binding_cap_on_an_unstable_axis():
    # Moving toward the target below the cap (Gamma of the start velocity enters the cruise's start).
    ax = _axis(-0.4, 2.0, -1.0, 0.2, 0.9)
    for xi, v in ((-5.0, 0.4), (6.0, -0.3), (-5.0, -0.2)):
        assert limits.duration(ax, xi, v) == pytest.approx(_ref_time(ax, xi, v), rel=1e-12)
        assert "cruise" in [q[5] for q in limits.pieces(ax, xi, v)]
    # a > 0 with a cap above acc1/a but inside the band: the cap binds (hold -1.5 within [-3, 1]).
    ax = _axis(1.0, 1.0, -3.0, 0.0, 1.5)
    assert limits.duration(ax, -10.0, 0.0) == pytest.approx(_ref_time(ax, -10.0, 0.0), rel=1e-12)
    assert [q[5] for q in limits.pieces(ax, -10.0, 0.0)] == ["bang", "cruise", "final"]


def test_at_the_cap_no_zero_length_piece():
    """A state exactly at the cap, moving toward the target with room: cruise, then the final arc."""
    ax = _axis(-0.4, 2.0, -1.0, 0.2, 0.9)
    p = limits.pieces(ax, -5.0, 0.9)
    assert [q[5] for q in p] == ["cruise", "final"]
    assert limits.duration(ax, -5.0, 0.9) == pytest.approx(_ref_time(ax, -5.0, 0.9), rel=1e-12)


def _continuity(ax, plan, target):
    """Each piece's end (its explicit solution in 50 digits; a cruise x0 + v t) is the next piece's start."""
    r = _ref(ax)
    with localcontext() as c:
        c.prec = 50
        for p, q in zip(plan, plan[1:], strict=False):
            x0, v0 = D(p.x0[0] - target), D(p.x0[1])
            if p.kind == "cruise":
                x1, v1 = x0 + v0 * D(p.duration), v0
            else:
                x1, v1 = r._arc(D(p.acc), x0, v0, D(p.duration))
            scale = max(1.0, abs(float(x0)), abs(float(v0)))
            assert abs(float(x1) - (q.x0[0] - target)) <= 1e-12 * scale
            assert abs(float(v1) - q.x0[1]) <= 1e-12 * scale


@pytest.mark.parametrize(("ax", "x0"), [
    (_axis(-0.4, 2.0, -1.0, 0.2, 0.9), (-4.7, 1.6)),  # faster than the cap toward the target: brake to it, cruise
    (_axis(-0.4, 2.0, -1.0, 0.2, 0.9), (-4.7, 0.3)),  # accelerate, cruise, brake
    (_axis(0.0, 2.0, -1.0, 0.0, 0.9, b=2.0), (-4.7, -0.5)),  # away from the target first
])
def test_build_pieces_are_continuous_and_complete(ax, x0):
    target = 0.3
    xi = x0[0] - target
    plan = limits.build(ax, x0, target, xi, 0.0)
    assert plan[0].x0 == x0  # the first piece starts from x0 exactly
    far = 1000.0  # (0.1 - far) + far is not 0.1 in floats: the start is x0 itself, not rebuilt from xi
    assert (0.1 - far) + far != 0.1
    assert limits.build(ax, (0.1, x0[1]), far, 0.1 - far, 0.0)[0].x0 == (0.1, x0[1])
    assert plan[-1].end == pytest.approx(_ref_time(ax, xi, x0[1]), rel=1e-12)
    _continuity(ax, plan, target)
    for p in plan:
        if p.kind == "cruise":
            assert p.acc == 0.0
            sigma = math.copysign(1.0, p.x0[1])
            assert p.u == pytest.approx(sigma * (ax.fric - ax.a * ax.v_max) * ax.u_pos / ax.acc_pos, rel=1e-15)
        else:
            assert p.u in (ax.u_pos, ax.u_neg)
            assert p.acc == (p.u * ax.acc_pos / ax.u_pos - ax.fric * math.copysign(1.0, p.x0[1] or p.u))


def test_state_at_and_control_at_on_the_final_arc():
    """a = 0, no friction: the final arc is x - target = A2 tau^2/2 (tau the time left), v = -A2 tau, exactly the
    backward arc from the target; the input is the first piece's at t = 0 and 0 from T* on."""
    ax = _axis(0.0, 2.0, -1.0, 0.0, math.inf, b=2.0)
    target = 0.3
    plan = limits.build(ax, (-1.7, 0.0), target, -2.0, 0.0)
    end = plan[-1].end
    taus = np.array([2.0**-10, 0.25, 0.5])
    st = limits.state_at(0.0, plan, target, end - taus)
    acc2 = plan[-1].acc
    np.testing.assert_allclose(st[:, 0] - target, acc2 * taus**2 / 2, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(st[:, 1], -acc2 * taus, rtol=1e-12)
    st = limits.state_at(0.0, plan, target, np.array([end, end + 1.0]))
    np.testing.assert_array_equal(st, [[target, 0.0], [target, 0.0]])
    u = limits.control_at(plan, np.array([0.0, plan[0].end * 0.5, end - 1e-9, end, end + 1.0]))
    np.testing.assert_array_equal(u, [plan[0].u, plan[0].u, plan[-1].u, 0.0, 0.0])
    assert plan[0].u == ax.u_pos and plan[-1].u == ax.u_neg


# --- the law -------------------------------------------------------------------------------------------------------


def test_control_on_off_and_beyond_the_cap():
    """a = 0, A = +-2 (b = 2, u = +-1), F = 0.5: the branches v^2/(2*(-2.5)) for v > 0 and v^2/(2*2.5) for v < 0
    (exact in binary at v = +-1, +-0.5): on them the input brakes against v; 0 at rest on the target; beyond the
    cap the input brakes (also where the bang would push: s < 0 at v > v_max); at the cap toward the curve the hold
    input F/b."""
    ax = _axis(0.0, 2.0, -2.0, 0.5, 1.25, b=2.0)
    xi = np.array([-0.2, 0.2, -0.05, 0.05, 0.0, 0.5, -0.5, -3.0, 3.0, -3.0, 3.0])
    v = np.array([1.0, -1.0, 0.5, -0.5, 0.0, 0.0, 0.0, 2.5, -2.5, 1.25, -1.25])
    np.testing.assert_array_equal(limits.switching_function(ax, xi[:5], v[:5]), 0.0)
    u = limits.control(ax, xi, v)
    np.testing.assert_array_equal(u, [-1.0, 1.0, -1.0, 1.0, 0.0, -1.0, 1.0, -1.0, 1.0, 0.25, -0.25])


# --- friction that nearly cancels the input: the first arc's time from the position or the velocity --------------

COAST = 1.0 - 2.0**-20  # F: the first arc's acceleration A_pos - F = 2^-20, the final arc's ~ -2


@pytest.mark.parametrize(("a", "xi", "v"), [
    (0.0, -0.3, 0.5),  # coasting toward the target (first arc < 1 s): its time from the position
    (0.0, -3.0, 0.5),
    (-0.3, -0.3, 0.5),
    (0.4, -0.3, 0.5),
    (0.4, -1.0, 0.0),  # unstable, from rest: the velocity runs away from -A1/a; its time from the velocity
    (0.4, -0.2, 0.001),
])
def test_first_arc_time_when_friction_nearly_cancels_the_input(a, xi, v):
    ax = _axis(a, 1.0, -1.0, COAST)
    p = limits.pieces(ax, xi, v)
    assert [q[5] for q in p] == ["bang", "final"] and abs(p[1][2]) > 16 * abs(p[0][2])
    expected = _ref_time(ax, xi, v)
    assert limits.duration(ax, xi, v) == pytest.approx(expected, rel=2e-14)
    assert p[0][0] == pytest.approx(expected - p[1][0], rel=2e-14)
