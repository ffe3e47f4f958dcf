"""Minimum time with a velocity cap and Coulomb friction (core/limits.py).

Expected values: hand-solved closed forms (a = 0), a 50-digit event-driven reference (tests/limits_ref.py) and an
event-driven scipy integration of the returned pieces under the discontinuous friction law.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from limits_ref import Ref
from scipy.integrate import solve_ivp

from tmc_mujoco.core import limits, planner


def _axis(a, acc_pos, acc_neg, fric=0.0, v_max=math.inf, b=1.0):
    """A limits._Axis for b > 0 (u = acc/b)."""
    return limits._Axis(a, acc_pos, acc_neg, acc_pos / b, acc_neg / b, fric, v_max)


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
