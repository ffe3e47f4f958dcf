"""Tests of the exact minimum-time planner (tmc_mujoco.core.planner / AxisModel.plan / MinTimePlan).

Expected values come only from independent sources:
* hand-solved double-integrator cases (derivations in the test docstrings);
* a second-order series of T*(a) around a = 0, derived by hand (test_small_a_*);
* ``_ref_solve``: a 50-digit ``decimal`` solution of the two-arc boundary conditions by a different method than the
  planner: bisection on the final-arc duration t2 of the *position* mismatch, with t1 from the linear invariant
  ``a*x1 - x2`` (which changes at rate -A under input A); the arc order from the sign of the switching function
  evaluated from the paper's log form (eq. 14/15) in decimal;
* scipy ``solve_ivp`` integrations of the open-loop plan.
"""

from __future__ import annotations

import decimal
import math
import zlib
from decimal import Decimal

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import tmc_mujoco
from tmc_mujoco import AxisModel, InfeasibleStateError, InvalidParameter, MinTimePlan, TmcError

# =================================================================================================================
# Independent 50-digit reference
# =================================================================================================================
_CTX = decimal.Context(prec=50, Emax=decimal.MAX_EMAX, Emin=decimal.MIN_EMIN)
_SMALL = Decimal("1e-3")
_N = 20  # series terms below _SMALL: (1e-3)^20 = 1e-60


def _e1(z: Decimal) -> Decimal:
    """(e^z - 1)/z."""
    if abs(z) < _SMALL:
        total, term = Decimal(0), Decimal(1)
        for k in range(_N):
            term = term * z / (k + 1) if k else Decimal(1)
            total += term
        return total
    return (z.exp() - 1) / z


def _e2(z: Decimal) -> Decimal:
    """(e^z - 1 - z)/z^2."""
    if abs(z) < _SMALL:
        total, term = Decimal(0), Decimal("0.5")
        for k in range(_N):
            if k:
                term = term * z / (k + 2)
            total += term
        return total
    return (z.exp() - 1 - z) / (z * z)


def _curve(a: Decimal, a_pos: Decimal, a_neg: Decimal, v: Decimal) -> Decimal:
    """Paper eq. (14)/(11): x = v/a - (A/a^2) ln(1 + a v/A), A = A_pos for v < 0, A_neg for v > 0; a = 0: v^2/(2A)."""
    if v == 0:
        return Decimal(0)
    acc = a_pos if v < 0 else a_neg
    w = a * v / acc
    if w <= -1:
        return Decimal("Infinity") if v < 0 else Decimal("-Infinity")
    if abs(w) < _SMALL:  # (w - ln(1+w))/w^2 = sum (-1)^k w^k/(k+2)
        g, p = Decimal(0), Decimal(1)
        for k in range(_N):
            g += p / (k + 2)
            p *= -w
        return v * v / acc * g
    return v / a - acc * (1 + w).ln() / (a * a)


def _ref_solve(a, a_pos, a_neg, xi, v):
    """(t1, t2, x_switch, v_switch, acc1, acc2) of the time-optimal plan from (xi, v) to the origin, as floats.

    All arithmetic in 50-digit decimal on the exact binary values of the inputs.
    """
    with decimal.localcontext(_CTX):
        a, ap, an, xi, v = (Decimal(float(q)) for q in (a, a_pos, a_neg, xi, v))
        s0 = xi - _curve(a, ap, an, v)
        if s0 == 0:
            acc = ap if v < 0 else an
            if v == 0:
                t2 = Decimal(0)
            elif a == 0:
                t2 = -v / acc
            else:
                t2 = -(1 + a * v / acc).ln() / a
            return 0.0, float(t2), float(xi), float(v), float(acc), float(acc)
        acc1, acc2 = (an, ap) if s0 > 0 else (ap, an)

        def t1_of(t2):
            return (a * xi - v - acc2 * t2) / acc1

        def mismatch(t2):
            t1 = t1_of(t2)
            x_first = xi + v * t1 * _e1(a * t1) + acc1 * t1 * t1 * _e2(a * t1)
            x_final = acc2 * t2 * t2 * _e2(-a * t2)
            return x_first - x_final

        lo = max(Decimal(0), (a * xi - v) / acc2)  # t1 >= 0
        f_lo = mismatch(lo)
        sign = f_lo > 0
        if f_lo == 0:
            t2 = lo
        else:
            h = Decimal("1e-12") * max(Decimal(1), lo)
            for _ in range(400):
                f_hi = mismatch(lo + h)
                if f_hi == 0 or (f_hi > 0) != sign:
                    break
                h *= 2
            else:  # pragma: no cover
                raise AssertionError("reference: no bracket")
            left, right = lo + h / 2 if h > Decimal("1e-12") * max(Decimal(1), lo) else lo, lo + h
            for _ in range(120):
                mid = (left + right) / 2
                if (mismatch(mid) > 0) == sign:
                    left = mid
                else:
                    right = mid
            t2 = (left + right) / 2
        t1 = t1_of(t2)
        xs = xi + v * t1 * _e1(a * t1) + acc1 * t1 * t1 * _e2(a * t1)
        vs = v * (a * t1).exp() + acc1 * t1 * _e1(a * t1)
        # self-check: the switch state is the final arc's start (t2 before the target)
        vs2 = -acc2 * t2 * _e1(-a * t2)
        assert abs(vs - vs2) <= Decimal("1e-30") * max(abs(vs), abs(v), abs(acc1 * t1), Decimal("1e-300"))
        assert t1 >= 0 and t2 >= 0
        return float(t1), float(t2), float(xs), float(vs), float(acc1), float(acc2)


def _accs(b, u_max, u_min):
    """The two extreme accelerations as the planner receives them: the float products b*u."""
    p, q = b * u_max, b * u_min
    return max(p, q), min(p, q)


def _integrate_plan(axis: AxisModel, plan: MinTimePlan, rtol=1e-11):
    """solve_ivp of the open-loop bang-bang: controls[0] for switch_time, then controls[1] until duration."""
    a, b = axis.a, axis.b
    y = np.array(plan.x0, dtype=float)
    for u, dur in zip(plan.controls, (plan.switch_time, plan.final_time), strict=True):
        if dur > 0.0:
            sol = solve_ivp(
                lambda _t, s, u=u: [s[1], a * s[1] + b * u],
                (0.0, dur),
                y,
                method="DOP853",
                rtol=rtol,
                atol=1e-14 * max(1.0, float(np.max(np.abs(y)))),
            )
            assert sol.success
            y = sol.y[:, -1]
    return y


# =================================================================================================================
# Hand-solvable cases
# =================================================================================================================
def test_double_integrator_from_rest():
    """a=0, b=1, u_max=1 from (1,0): brake -1 for 1 s -> (1-1/2, -1) = (0.5, -1), then +1 for 1 s -> (0,0). T*=2."""
    axis = AxisModel(0.0, 1.0, 1.0)
    p = axis.plan((1.0, 0.0))
    assert p.duration == pytest.approx(2.0, rel=1e-15)
    assert p.switch_time == pytest.approx(1.0, rel=1e-15)
    assert p.final_time == pytest.approx(1.0, rel=1e-15)
    xs, vs = p.switch_state
    assert xs == pytest.approx(0.5, rel=1e-15) and vs == pytest.approx(-1.0, rel=1e-15)
    assert p.controls == (-1.0, 1.0)
    assert float(axis.min_time(1.0, 0.0)) == pytest.approx(2.0, rel=1e-15)


def _di_asym(xi, v, alpha, beta):
    """Double integrator, state right of the curve: brake with -alpha, then +beta.

    Switch velocity V < 0: the final arc gives X = V^2/(2 beta); the first arc conserves v^2 + 2 alpha x, so
    X = xi + (v^2 - V^2)/(2 alpha). Equating: V^2 = beta (2 alpha xi + v^2)/(alpha + beta) (the quadratic),
    t1 = (v - V)/alpha, t2 = -V/beta.
    """
    V = -math.sqrt(beta * (2 * alpha * xi + v * v) / (alpha + beta))
    return (v - V) / alpha, -V / beta, V * V / (2 * beta), V


@pytest.mark.parametrize(
    ("b", "u_max", "u_min", "x0", "t1", "t2", "xs", "vs", "u"),
    [
        # b=1, bounds (+2, -1), from (3, 0): alpha=1, beta=2: V^2 = 2*2*3/3 = 4 -> t1 = 2, t2 = 1, switch (1, -2).
        (1.0, 2.0, -1.0, (3.0, 0.0), 2.0, 1.0, 1.0, -2.0, (-1.0, 2.0)),
        # mirror, from (-3, 0): accelerate +2 for 1 s -> (-2, 2), brake -1 for 2 s -> (0, 0).
        (1.0, 2.0, -1.0, (-3.0, 0.0), 1.0, 2.0, -2.0, 2.0, (2.0, -1.0)),
        # b = -1 with the same bounds: A_pos = b*u_min = 1, A_neg = b*u_max = -2: from (3,0): alpha=2, beta=1:
        # V^2 = 1*(2*2*3)/3 = 4 -> t1 = 1, t2 = 2, switch (2, -2); u = A/b = (2, -1) = (u_max, u_min).
        (-1.0, 2.0, -1.0, (3.0, 0.0), 1.0, 2.0, 2.0, -2.0, (2.0, -1.0)),
        # b<0 mirror of the first hand case: b=-1, u_max=1, from (1,0): same times, controls flipped.
        (-1.0, 1.0, None, (1.0, 0.0), 1.0, 1.0, 0.5, -1.0, (1.0, -1.0)),
        # b=1, bounds (+2, -1), from (1, 1): curve at v=1 is -1/2 < 1 so brake: V^2 = 2*(2+1)/3 = 2,
        # t1 = 1 + sqrt 2, t2 = sqrt(2)/2, switch (V^2/4, V) = (1/2, -sqrt 2).
        (1.0, 2.0, -1.0, (1.0, 1.0), 1 + math.sqrt(2), math.sqrt(2) / 2, 0.5, -math.sqrt(2), (-1.0, 2.0)),
    ],
)
def test_double_integrator_asymmetric_by_hand(b, u_max, u_min, x0, t1, t2, xs, vs, u):
    axis = AxisModel(0.0, b, u_max, u_min)
    p = axis.plan(x0)
    assert p.switch_time == pytest.approx(t1, rel=1e-14)
    assert p.final_time == pytest.approx(t2, rel=1e-14)
    assert p.duration == pytest.approx(t1 + t2, rel=1e-14)
    assert p.switch_state[0] == pytest.approx(xs, rel=1e-14)
    assert p.switch_state[1] == pytest.approx(vs, rel=1e-14)
    assert p.controls == pytest.approx(u, rel=1e-15)


def test_double_integrator_asymmetric_general_formula():
    """The hand formula (_di_asym) at random states right of the curve, both signs of b, with target shift."""
    rng = np.random.default_rng(1)
    for _ in range(50):
        alpha, beta = rng.uniform(0.1, 10.0, 2)
        b = rng.choice([-1.0, 1.0]) * rng.uniform(0.1, 10.0)
        # choose u bounds so that A_neg = -alpha, A_pos = beta
        u_max, u_min = (beta / b, -alpha / b) if b > 0 else (-alpha / b, beta / b)
        v = rng.uniform(-10.0, 10.0)
        gamma = v * v / (2 * (beta if v < 0 else -alpha))
        xi = gamma + rng.uniform(0.01, 50.0)
        target = rng.uniform(-20.0, 20.0)
        t1, t2, xs, vs = _di_asym(xi, v, alpha, beta)
        axis = AxisModel(0.0, b, u_max, u_min)
        p = axis.plan((xi + target, v), target)
        assert p.switch_time == pytest.approx(t1, rel=1e-11, abs=1e-11 * (t1 + t2))
        assert p.duration == pytest.approx(t1 + t2, rel=1e-11)
        assert p.switch_state[0] == pytest.approx(xs + target, abs=1e-11 * max(abs(xi), abs(xs), abs(target)))
        assert p.switch_state[1] == pytest.approx(vs, rel=1e-11)


# =================================================================================================================
# a -> 0 continuity against hand-derived series
# =================================================================================================================
A_SMALL = [1e-12, -1e-12, 1e-8, -1e-8, 1e-4, -1e-4]


@pytest.mark.parametrize("a", A_SMALL)
def test_small_a_even_case_second_order_series(a):
    """Symmetric bounds A, from (X0, 0): T(a) is even in a (time reversal maps a -> -a, mirror symmetry maps the
    reversed problem back), and perturbing t1 = t0 + a p + a^2 c, t2 = t0 + a q + a^2 c in the linear invariant
    (t2 - t1 = a X0/A) and the position condition X0 = A t1^2 phi2(a t1) + A t2^2 phi2(-a t2) gives
    q = -p = t0^2/2, c = t0^3/12, so T(a) = 2 t0 + a^2 t0^3/6 + O(a^4), t0 = sqrt(X0/A)."""
    X0, acc = 3.0, 2.0
    t0 = math.sqrt(X0 / acc)
    axis = AxisModel(a, 1.0, acc)
    p = axis.plan((X0, 0.0))
    expected = 2 * t0 + a * a * t0**3 / 6
    assert p.duration == pytest.approx(expected, rel=2e-15 + 10 * a**4)
    assert p.switch_time == pytest.approx(t0 - a * t0**2 / 2, rel=1e-15, abs=10 * a * a)
    assert p.final_time == pytest.approx(t0 + a * t0**2 / 2, rel=1e-15, abs=10 * a * a)
    # a = 0 exactly: the same code path
    assert AxisModel(0.0, 1.0, acc).plan((X0, 0.0)).duration == pytest.approx(2 * t0, rel=1e-15)


def _first_order(xi, v, alpha, beta):
    """dT*/da at a = 0 (state right of the curve, accelerations -alpha then +beta).

    First arc x = xi + v(t1 + a t1^2/2) - alpha(t1^2/2 + a t1^3/6), final X = beta(t2^2/2 - a t2^3/6) (+O(a^2)).
    At O(a), with t_i -> t_i + a d_i and v - alpha t1 = V = -beta t2:
    V (d1 + d2) = (alpha t1^3 - beta t2^3)/6 - v t1^2/2.
    """
    t1, t2, _, V = _di_asym(xi, v, alpha, beta)
    return t1 + t2, ((alpha * t1**3 - beta * t2**3) / 6 - v * t1**2 / 2) / V


@pytest.mark.parametrize("a", A_SMALL)
@pytest.mark.parametrize(
    ("xi", "v", "alpha", "beta"), [(1.0, 1.0, 1.0, 1.0), (3.0, 0.0, 1.0, 2.0), (3.0, -1.5, 3.0, 0.5)]
)
def test_small_a_first_order_series(a, xi, v, alpha, beta):
    T0, dT = _first_order(xi, v, alpha, beta)
    if (xi, v, alpha, beta) == (3.0, 0.0, 1.0, 2.0):
        assert dT == pytest.approx(-0.5, rel=1e-15)  # by hand: ((8 - 2)/6 - 0)/(-2)
    axis = AxisModel(a, 1.0, beta, -alpha)
    T = axis.plan((xi, v)).duration
    T_zero = AxisModel(0.0, 1.0, beta, -alpha).plan((xi, v)).duration
    assert T_zero == pytest.approx(T0, rel=1e-15)
    # O(a^2) remainder; its coefficient is O(T0^3) here
    assert abs(T - (T0 + a * dT)) <= 4e-15 * T0 + 20 * T0**3 * a * a
    # and the 50-digit reference at the same a (checks the series derivation too)
    t1r, t2r, *_ = _ref_solve(a, beta, -alpha, xi, v)
    assert T == pytest.approx(t1r + t2r, rel=4e-15)
    assert abs((t1r + t2r) - (T0 + a * dT)) <= 4e-15 * T0 + 20 * T0**3 * a * a


@pytest.mark.parametrize("a", [5e-324, -5e-324, 1e-300, -1e-300, 1e-20, -1e-20, 1e-16, -1e-16, 1e-14, -1e-14])
def test_min_time_vectorized_at_tiny_a(a):
    """Regression: the vectorized solver (min_time) returned 3x T* for 0 < a <~ 1e-16 and T*/2 for -1e-16 <~ a < 0.

    By hand (a = 0): from (1, 0) with A = +-1, T* = 2; from (2, 0.5): V^2 = (2*2 + 0.25)/2, T = 0.5 + 2 sqrt(2.125)."""
    axis = AxisModel(a, 1.0, 1.0)
    T = axis.min_time(np.array([1.0, 2.0]), np.array([0.0, 0.5]))
    assert T == pytest.approx([2.0, 0.5 + 2 * math.sqrt(2.125)], rel=1e-14)


def test_scalar_path_root_next_to_t2c():
    """Regression: solve_one (plan) raised ZeroDivisionError when a Newton/bisection iterate rounded onto
    t2c = ln(1 + 1/r)/(-a), where 1 + y == 0 (a < 0, long cruise: the final-arc duration sits within ulps of t2c)."""
    axis = AxisModel(-0.015625, -0.1, 0.1, -0.010000000000000002)
    x0 = (36.31789223498866, -2.9796380010427796)
    p = axis.plan(x0)
    ap, an = _accs(axis.b, axis.u_max, axis.u_min)
    t1, t2, *_ = _ref_solve(axis.a, ap, an, *x0)
    assert p.duration == pytest.approx(t1 + t2, rel=1e-13)
    assert p.switch_time == pytest.approx(t1, rel=1e-13)
    assert float(axis.min_time(*x0)) == pytest.approx(t1 + t2, rel=1e-13)


@pytest.mark.parametrize(
    ("a", "b", "u_max", "u_min", "v"), [(-2.0, 1.0, 1.0, None, 0.5), (-4.0, -2.0, 3.0, -1.0, -1.5)]
)
def test_start_exactly_at_terminal_velocity(a, b, u_max, u_min, v):
    """a < 0, x0 far on the side where the first input keeps v = -A1/a exactly constant (1 + a v/A1 == 0)."""
    axis = AxisModel(a, b, u_max, u_min)
    ap, an = _accs(b, axis.u_max, axis.u_min)
    xi = -30.0 if v > 0 else 30.0
    t1, t2, xs, vs, acc1, _ = _ref_solve(a, ap, an, xi, v)
    assert 1.0 + a * v / acc1 == 0.0  # the regime really is exact cruise
    # cruising at constant v for t1 then the final arc: t1 = (xs - xi)/v, by hand
    assert t1 == pytest.approx((xs - xi) / v, rel=1e-13)
    for T in (axis.plan((xi, v)).duration, float(axis.min_time(xi, v))):
        assert T == pytest.approx(t1 + t2, rel=1e-13)
    assert axis.plan((xi, v)).switch_time == pytest.approx(t1, rel=1e-13)


def test_small_a_continuity_scan():
    """T*, switch time and switch state vary smoothly through a = 0 (no jump at the special-case boundary)."""
    for b, u_max, u_min, x0 in [(1.0, 1.0, None, (1.0, 0.0)), (-2.0, 3.0, -0.5, (-4.0, 2.0)), (0.5, 1.0, -7.0, (5, 3))]:
        ref = AxisModel(0.0, b, u_max, u_min).plan(x0)
        for a in (1e-300, 1e-200, 1e-16, 1e-14):
            for sa in (a, -a):
                p = AxisModel(sa, b, u_max, u_min).plan(x0)
                assert p.duration == pytest.approx(ref.duration, rel=1e-14)
                assert p.switch_time == pytest.approx(ref.switch_time, rel=1e-14, abs=1e-14 * ref.duration)
                assert p.switch_state == pytest.approx(ref.switch_state, rel=1e-13, abs=1e-14)


# =================================================================================================================
# Accuracy specification against the 50-digit reference
# =================================================================================================================
def _loguniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def _random_axis(rng, a):
    b = rng.choice([-1.0, 1.0]) * _loguniform(rng, 0.01, 100.0)
    u_max = _loguniform(rng, 0.01, 1000.0)
    if rng.random() < 0.4:
        u_min = -u_max
    else:
        u_min = -u_max * _loguniform(rng, 0.1, 10.0)
        u_min = min(max(u_min, -1000.0), -0.01)
    return AxisModel(a, b, u_max, u_min)


def _band_velocity(rng, axis, frac_lo=-0.999, frac_hi=0.999):
    lo, hi = axis.velocity_bounds
    if not np.isfinite(lo):
        return rng.uniform(-100.0, 100.0)
    f = rng.uniform(frac_lo, frac_hi)
    return float(np.clip(0.5 * (lo + hi) + 0.5 * f * (hi - lo), -100.0, 100.0))


def _regime_cases(regime: str, n: int, seed: int):
    """(axis, x0, target) tuples for one regime."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        target = rng.uniform(-50.0, 50.0)
        if regime == "generic":
            a = rng.choice([-1.0, 1.0]) * _loguniform(rng, 1e-3, 10.0)
            axis = _random_axis(rng, a)
            xi, v = rng.uniform(-100.0, 100.0), _band_velocity(rng, axis)
        elif regime == "tiny_a":
            a = 0.0 if rng.random() < 0.2 else rng.choice([-1.0, 1.0]) * _loguniform(rng, 1e-12, 1e-3)
            axis = _random_axis(rng, a)
            xi, v = rng.uniform(-100.0, 100.0), _band_velocity(rng, axis)
        elif regime == "cruise":  # a < 0, far target, small accelerations: the first arc sits at -A1/a
            axis = _random_axis(rng, -_loguniform(rng, 0.1, 10.0))
            xi = rng.choice([-1.0, 1.0]) * rng.uniform(50.0, 100.0)
            v_term = max(axis.acc_pos, -axis.acc_neg) / -axis.a
            if abs(xi) / v_term * -axis.a < 40.0:  # at least e^40 of cruising
                continue
            v = rng.uniform(-1.0, 1.0) * min(100.0, 3 * v_term)
        elif regime == "band_edge":  # a > 0, velocity within delta of a band edge
            axis = _random_axis(rng, _loguniform(rng, 0.1, 10.0))
            lo, hi = axis.velocity_bounds
            if max(-lo, hi) > 100.0:
                continue
            delta = _loguniform(rng, 1e-6, 1e-2)
            v = lo * (1 - delta) if rng.random() < 0.5 else hi * (1 - delta)
            xi = rng.uniform(-100.0, 100.0)
        elif regime == "hover":  # a > 0, far target: the final arc hovers near -A2/a for a long time
            axis = _random_axis(rng, _loguniform(rng, 0.5, 10.0))
            lo, hi = axis.velocity_bounds
            if max(-lo, hi) > 100.0:
                continue
            xi = rng.choice([-1.0, 1.0]) * rng.uniform(50.0, 100.0)
            if abs(xi) * axis.a**2 / max(axis.acc_pos, -axis.acc_neg) < 40.0:  # a*t2 ~ |xi| a^2/A
                continue
            v = _band_velocity(rng, axis, -0.5, 0.5)
        elif regime == "beyond_terminal":  # a < 0, |v| beyond the terminal velocity of the first arc
            axis = _random_axis(rng, -_loguniform(rng, 0.1, 10.0))
            k = _loguniform(rng, 1.01, 100.0)
            sgn = rng.choice([-1.0, 1.0])
            v = sgn * k * (axis.acc_pos if sgn > 0 else -axis.acc_neg) / -axis.a
            if abs(v) > 100.0:
                continue
            with decimal.localcontext(_CTX):
                g = float(_curve(*(Decimal(q) for q in (axis.a, axis.acc_pos, axis.acc_neg, v))))
            xi = g - sgn * rng.uniform(0.01, 50.0)  # on the far side of the curve: keep pushing along v
            if abs(xi) > 100.0:
                continue
        else:  # pragma: no cover
            raise ValueError(regime)
        out.append((axis, (xi + target, v), target))
    return out


REGIMES = {"generic": 60, "tiny_a": 40, "cruise": 30, "band_edge": 30, "hover": 30, "beyond_terminal": 30}
WORST: dict[str, dict[str, float]] = {}


def _errors(axis, x0, target):
    ap, an = _accs(axis.b, axis.u_max, axis.u_min)
    xi, v = x0[0] - target, x0[1]
    t1, t2, xs, vs, acc1, _ = _ref_solve(axis.a, ap, an, xi, v)
    p = axis.plan(x0, target)
    T = t1 + t2
    pos_scale = max(abs(xi), abs(xs), 1e-300)
    vel_scale = max(abs(v), abs(vs), 1e-300)
    T_vec = float(axis.min_time(x0[0], x0[1], target))  # the vectorized path
    errs = {
        "T": abs(p.duration - T) / T,
        "T_vectorized": abs(T_vec - T) / T,
        "t_switch": abs(p.switch_time - t1) / max(abs(t1), 1e-300) if t1 > 1e-3 * T else abs(p.switch_time - t1) / T,
        "x_switch": abs((p.switch_state[0] - target) - xs) / pos_scale,
        "v_switch": abs(p.switch_state[1] - vs) / vel_scale,
    }
    return errs, p, (t1, t2, acc1)


@pytest.mark.parametrize("regime", list(REGIMES))
def test_accuracy_against_50_digit_reference(regime):
    worst = dict.fromkeys(("T", "T_vectorized", "t_switch", "x_switch", "v_switch"), 0.0)
    where = {}
    for i, (axis, x0, target) in enumerate(_regime_cases(regime, REGIMES[regime], seed=zlib.crc32(regime.encode()))):
        errs, p, (t1, t2, acc1) = _errors(axis, x0, target)
        assert p.controls[0] == pytest.approx(acc1 / axis.b, rel=1e-15) or t1 == 0.0
        for k, e in errs.items():
            if e > worst[k]:
                worst[k], where[k] = e, (i, axis, x0, target)
    WORST[regime] = worst
    print(f"\n{regime}: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    for k, e in worst.items():
        assert e <= 1e-10, f"{regime}: {k} rel err {e:.3e} at {where[k]}"


def test_accuracy_regimes_really_occur():
    """The regime generators produce what they claim (checked with the reference, not the planner)."""
    for axis, x0, target in _regime_cases("cruise", 10, 7):
        ap, an = _accs(axis.b, axis.u_max, axis.u_min)
        t1, t2, xs, vs, acc1, _ = _ref_solve(axis.a, ap, an, x0[0] - target, x0[1])
        assert -axis.a * t1 > 20.0  # e^(a t1) < 2e-9: the first arc has reached terminal velocity
    for axis, x0, target in _regime_cases("hover", 10, 7):
        ap, an = _accs(axis.b, axis.u_max, axis.u_min)
        t1, t2, xs, vs, acc1, acc2 = _ref_solve(axis.a, ap, an, x0[0] - target, x0[1])
        assert axis.a * t2 > 20.0  # the final arc starts within e^-20 of -A2/a
    for axis, x0, target in _regime_cases("beyond_terminal", 10, 7):
        ap, an = _accs(axis.b, axis.u_max, axis.u_min)
        t1, t2, xs, vs, acc1, acc2 = _ref_solve(axis.a, ap, an, x0[0] - target, x0[1])
        assert 1 + axis.a * x0[1] / acc1 < 0.0


@pytest.mark.parametrize("a", [0.0, -0.0, 1e-12, -1e-12, 1e-7, -3.0, 10.0, -10.0])
@pytest.mark.parametrize("b", [0.01, -100.0])
@pytest.mark.parametrize(("u_max", "u_min"), [(0.01, None), (1000.0, -100.0), (0.1, -1.0)])
def test_accuracy_grid_extremes(a, b, u_max, u_min):
    """Corners of the parameter box, states up to 100 units away (within the band for a > 0)."""
    axis = AxisModel(a, b, u_max, u_min)
    lo, hi = axis.velocity_bounds
    for xi in (-100.0, -1e-3, 37.5, 100.0):
        for f in (-0.9, 0.0, 0.5):
            v = float(np.clip(f * 100.0 if not np.isfinite(hi) else (0.5 * (lo + hi) + 0.5 * f * (hi - lo)), -100, 100))
            errs, _, _ = _errors(axis, (xi, v), 0.0)
            for k, e in errs.items():
                assert e <= 1e-10, (k, e, a, b, u_max, u_min, xi, v)


# =================================================================================================================
# Edge cases
# =================================================================================================================
def test_x0_on_the_curve_single_arc():
    # exactly representable: a = 0, A = 1: (0.5, -1) is on the v < 0 branch (x = v^2/2)
    axis = AxisModel(0.0, 1.0, 1.0)
    p = axis.plan((0.5, -1.0))
    assert p.switch_time == 0.0
    assert p.controls[0] == p.controls[1] == 1.0
    assert p.duration == pytest.approx(1.0, rel=1e-15)
    # a != 0: a point of the curve computed by the 50-digit reference (paper eq. 14), rounded to double. Rounded,
    # it lies up to half an ulp off the curve: T* is that state's own (the reference's), the branch's input is
    # applied for all but a sliver of the plan, and T* is the time along the branch to ~sqrt(eps).
    for a, b, u_max, u_min, v in [
        (-2.0, 1.0, 3.0, None, 2.5),
        (1.0, 2.0, 3.0, None, -4.0),
        (0.3, -1.5, 2.0, -5.0, 3.0),
    ]:
        axis = AxisModel(a, b, u_max, u_min)
        ap, an = _accs(b, axis.u_max, axis.u_min)
        with decimal.localcontext(_CTX):
            x = float(_curve(Decimal(a), Decimal(ap), Decimal(an), Decimal(v)))
        for target in (0.0, 1.25):
            p = axis.plan((x + target, v), target)
            xi = (x + target) - target
            assert xi - (x + target) == -target  # exact: the reference sees the planner's state
            t1, t2, *_ = _ref_solve(a, ap, an, xi, v)
            assert p.duration == pytest.approx(t1 + t2, rel=1e-9)
            acc = ap if v < 0 else an
            assert float(p.control_at(0.5 * p.duration)) == pytest.approx(acc / b, rel=1e-15)
            # time along the branch: -(1/a) ln(1 + a v/A)
            assert p.duration == pytest.approx(-math.log1p(a * v / acc) / a, rel=1e-7)


@pytest.mark.parametrize("axis", [AxisModel(0.0, 1.0, 1.0), AxisModel(-1.0, -2.0, 3.0, -1.0), AxisModel(2.0, 1.0, 1.0)])
def test_x0_at_target(axis):
    p = axis.plan((4.0, 0.0), target=4.0)
    assert p.duration == 0.0 and p.at_target
    assert p.controls == (0.0, 0.0)
    assert np.array_equal(p.state_at([0.0, 1.0]), [[4.0, 0.0], [4.0, 0.0]])
    assert np.array_equal(p.control_at([0.0, 1.0]), [0.0, 0.0])
    assert float(axis.min_time(4.0, 0.0, 4.0)) == 0.0


@pytest.mark.parametrize(
    ("axis", "x0", "target"),
    [
        (AxisModel(0.0, 1.0, 1.0), (1.0, 0.0), 0.0),
        (AxisModel(1.0, 2.0, 3.0), (-3.0, 5.0), 2.0),
        (AxisModel(-3.0, -0.5, 2.0, -6.0), (40.0, -3.0), -10.0),
        (AxisModel(1e-9, 10.0, 0.1, -1.0), (-20.0, 7.0), 5.0),
    ],
)
def test_plan_beyond_duration_and_at_duration(axis, x0, target):
    p = axis.plan(x0, target)
    T = p.duration
    scale = max(abs(x0[0] - target), abs(x0[1]), 1.0)
    end = p.state_at(T)
    assert abs(end[0] - target) <= 1e-9 * scale and abs(end[1]) <= 1e-9 * scale
    after = p.state_at([T * (1 + 1e-12), T + 1.0, 10 * T + 5])
    assert np.array_equal(after, np.tile([target, 0.0], (3, 1)))
    assert np.array_equal(p.control_at([T, T + 1.0, 1e9]), [0.0, 0.0, 0.0])
    assert np.array_equal(p.state_at(0.0), np.array(x0, dtype=float))
    assert p.control_at(0.0) == p.controls[0]
    assert p.state_at(np.zeros((2, 3))).shape == (2, 3, 2)


def test_paper_example_plan_integrates_to_target():
    """Section IV: a=1, b=2, u_max=3, x0=(-3, 5), y_ref=2. Only checked by integration (the 2.5545 is a claim)."""
    axis = AxisModel(1.0, 2.0, 3.0)
    assert axis.velocity_bounds == (-6.0, 6.0)  # |x2| < u_max |b|/a (Section III, unstable region)
    p = axis.plan((-3.0, 5.0), target=2.0)
    end = _integrate_plan(axis, p, rtol=1e-12)
    assert abs(end[0] - 2.0) <= 1e-8 and abs(end[1]) <= 1e-8
    ref = _ref_solve(1.0, 6.0, -6.0, -5.0, 5.0)
    assert p.duration == pytest.approx(ref[0] + ref[1], rel=1e-12)
    assert p.controls == (-3.0, 3.0)  # starts right of the curve: x2 = 5 > 0 overshoots


# =================================================================================================================
# Error paths
# =================================================================================================================
def test_error_classes():
    assert issubclass(InvalidParameter, ValueError) and issubclass(InvalidParameter, TmcError)
    assert issubclass(InfeasibleStateError, ValueError) and issubclass(InfeasibleStateError, TmcError)
    assert tmc_mujoco.InvalidParameter is InvalidParameter
    assert tmc_mujoco.InfeasibleStateError is InfeasibleStateError


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "x", None])
@pytest.mark.parametrize("field", ["a", "b", "u_max", "u_min"])
def test_axis_rejects_non_finite(field, bad):
    kw = {"a": -1.0, "b": 1.0, "u_max": 2.0, "u_min": -2.0}
    kw[field] = bad
    if field == "u_min" and bad is None:
        AxisModel(**kw)  # None means symmetric
        return
    with pytest.raises(InvalidParameter, match=rf"{field} must be a finite number"):
        AxisModel(**kw)


def test_axis_rejects_bad_values():
    with pytest.raises(InvalidParameter, match=r"b must be nonzero.*got 0\.0"):
        AxisModel(1.0, 0.0, 1.0)
    with pytest.raises(InvalidParameter, match=r"b must be nonzero"):
        AxisModel(1.0, -0.0, 1.0)
    for u in (0.0, -1.0):
        with pytest.raises(InvalidParameter, match=r"u_max must be > 0, got"):
            AxisModel(1.0, 1.0, u)
    for u in (0.0, 0.5):
        with pytest.raises(InvalidParameter, match=r"u_min must be < 0.*got"):
            AxisModel(1.0, 1.0, 1.0, u)
    with pytest.raises(ValueError):  # the hierarchy makes plain ValueError handlers work
        AxisModel(math.nan, 1.0, 1.0)


@pytest.mark.parametrize("x0", [(math.nan, 0.0), (0.0, math.inf), (-math.inf, 1.0), ("a", 1.0)])
def test_plan_rejects_non_finite_state(x0):
    with pytest.raises(InvalidParameter, match=r"x0\[[01]\] must be a finite number"):
        AxisModel(-1.0, 1.0, 1.0).plan(x0)


@pytest.mark.parametrize("x0", [1.0, (1.0, 2.0, 3.0), None])
def test_plan_rejects_non_pair(x0):
    with pytest.raises(InvalidParameter, match=r"x0 must be a pair"):
        AxisModel(-1.0, 1.0, 1.0).plan(x0)


def test_plan_rejects_non_finite_target():
    with pytest.raises(InvalidParameter, match=r"target must be a finite number"):
        AxisModel(-1.0, 1.0, 1.0).plan((0.0, 0.0), target=math.nan)


@pytest.mark.parametrize("v", [6.0, -6.0, 7.0, -1e9])
def test_plan_outside_velocity_band(v):
    axis = AxisModel(1.0, 2.0, 3.0)  # band (-6, 6); on the boundary the velocity is constant forever (eq. 17)
    with pytest.raises(InfeasibleStateError, match=r"outside the feasible velocity band \(-6\.0, 6\.0\)"):
        axis.plan((0.0, v))
    assert float(axis.min_time(0.0, v)) == np.inf


def test_velocity_band_asymmetric_and_b_negative():
    # A_pos = max(b u_max, b u_min), A_neg = min(...): band (-A_pos/a, -A_neg/a)
    assert AxisModel(2.0, 1.0, 4.0, -1.0).velocity_bounds == (-2.0, 0.5)
    assert AxisModel(2.0, -1.0, 4.0, -1.0).velocity_bounds == (-0.5, 2.0)
    assert AxisModel(-2.0, -1.0, 4.0, -1.0).velocity_bounds == (-np.inf, np.inf)
    assert AxisModel(0.0, 1.0, 1.0).velocity_bounds == (-np.inf, np.inf)


# =================================================================================================================
# Properties (hypothesis)
# =================================================================================================================
PROPS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])


@st.composite
def problems(draw, symmetric=None):
    a = draw(st.one_of(st.just(0.0), st.floats(-5.0, 5.0), st.floats(-1e-6, 1e-6)))
    b = draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(0.1, 10.0))
    u_max = draw(st.floats(0.1, 10.0))
    sym = draw(st.booleans()) if symmetric is None else symmetric
    u_min = -u_max if sym else -u_max * draw(st.floats(0.1, 10.0))
    axis = AxisModel(a, b, u_max, u_min)
    target = 0.0 if symmetric else draw(st.floats(-10.0, 10.0))
    # (no magnitudes below 1e-100: T* under ~1e-154 s is refused, durations enter the solver squared)
    x1 = draw(st.floats(-50.0, 50.0).filter(lambda z: z == 0.0 or abs(z) > 1e-100)) + target
    lo, hi = axis.velocity_bounds
    f = draw(st.floats(-0.98, 0.98).filter(lambda z: z == 0.0 or abs(z) > 1e-100))
    # (a tiny but positive: the band is finite but wider than a double, so hi - lo overflows)
    v = f * 20.0 if not np.isfinite(hi - lo) else 0.5 * (lo + hi) + 0.5 * f * (hi - lo)
    return axis, (x1, float(np.clip(v, -50.0, 50.0))), target


@PROPS
@given(problems(), st.floats(0.0, 1.0))
def test_bellman_optimality(prob, frac):
    axis, x0, target = prob
    p = axis.plan(x0, target)
    t = frac * p.duration
    x = p.state_at(t)
    T_rest = float(axis.min_time(x[0], x[1], target))
    # Rounding state_at's (x, v) to doubles moves the state off the final arc by ds ~ eps |v Gamma'(v)| (large where
    # the arc hovers near -A/a), and T* grows like 2 sqrt(|ds|/A) across the curve near the target (Hoelder-1/2).
    acc = axis.acc_pos if x[1] < 0 else axis.acc_neg
    # (a > 0, very far target: the rounded velocity may land on the band edge itself, where T* = inf)
    assume(1.0 + axis.a * float(x[1]) / acc > 0.0)
    ds = 1e-15 * (abs(x[0]) + abs(target)) + 1e-14 * abs(float(x[1]) ** 2 / (axis.a * float(x[1]) + acc))
    slack = 3.0 * math.sqrt(ds / min(axis.acc_pos, -axis.acc_neg))
    assert T_rest == pytest.approx(p.duration - t, abs=1e-8 * max(p.duration, 1e-3) + slack)


@PROPS
@given(problems(), st.floats(0.0, 1.0))
def test_final_arc_lies_on_switching_curve(prob, frac):
    axis, x0, target = prob
    p = axis.plan(x0, target)
    t = p.switch_time + frac * p.final_time
    x = p.state_at(t)
    xs = p.switch_state
    scale = max(abs(x0[0] - target), abs(xs[0] - target), 1e-12)
    acc = axis.acc_pos if x[1] < 0 else axis.acc_neg
    # a > 0, very far target: the final arc starts within e^-(a t2) of the band edge -A/a, which a double cannot
    # resolve (the rounded velocity may sit on the edge, s = -inf); the durations are still exact (see the
    # "hover" accuracy regime), only the rounded switch state is not meaningful there.
    assume(1.0 + axis.a * x[1] / acc > 1e-6)
    s = float(axis.switching_function(x[0], x[1], target))
    # conditioning of the curve x = Gamma(v): dGamma/dv = v/(a v + A(v)) (from the branch's arc), large where the
    # final arc hovers near -A/a (a > 0); a relative velocity error of ~1e-15 moves s by |v Gamma'| 1e-15.
    cond = abs(x[1] * x[1] / (axis.a * x[1] + acc))
    # (+ the rounding of the absolute position x = target + xi)
    assert abs(s) <= 1e-9 * scale + 1e-12 * cond + 1e-14 * (abs(x[0]) + abs(target))


@PROPS
@given(problems(), st.floats(1.0, 10.0))
def test_more_authority_is_never_slower(prob, k):
    axis, x0, target = prob
    T = axis.plan(x0, target).duration
    bigger = AxisModel(axis.a, axis.b, axis.u_max * k, axis.u_min)
    assert bigger.plan(x0, target).duration <= T * (1 + 1e-12) + 1e-15
    both = axis.scaled(bound_scale=k)
    assert both.plan(x0, target).duration <= T * (1 + 1e-12) + 1e-15


@PROPS
@given(problems())
def test_control_law_matches_plan_off_curve(prob):
    axis, x0, target = prob
    p = axis.plan(x0, target)
    s = float(axis.switching_function(x0[0], x0[1], target))
    assume(abs(s) > 1e-6 * max(abs(x0[0] - target), 1e-3))
    assert float(axis.control(x0[0], x0[1], target)) == p.controls[0]
    assert p.switch_time > 0.0


@PROPS
@given(problems(symmetric=True))
def test_symmetric_bounds_mirror(prob):
    axis, x0, _ = prob
    p, q = axis.plan(x0), axis.plan((-x0[0], -x0[1]))
    assert q.duration == pytest.approx(p.duration, rel=1e-12, abs=1e-15)
    assert q.switch_time == pytest.approx(p.switch_time, rel=1e-12, abs=1e-12 * p.duration)
    assert q.controls == pytest.approx((-p.controls[0], -p.controls[1]))


@settings(max_examples=50, deadline=None)
@given(problems(), st.integers(0, 2**32 - 1))
def test_min_time_vectorized_matches_plan(prob, seed):
    axis, _, target = prob
    rng = np.random.default_rng(seed)
    lo, hi = axis.velocity_bounds
    x1 = rng.uniform(-50.0, 50.0, 40) + target
    if hi - lo < 1e6:  # (a tiny but positive: a band far wider than the states of the spec)
        v = rng.uniform(lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo), 40)  # some infeasible
    else:
        v = rng.uniform(-30.0, 30.0, 40)
    T = axis.min_time(x1.reshape(5, 8), v.reshape(5, 8), target)
    assert T.shape == (5, 8)
    T = T.ravel()
    feas = axis.is_feasible(v)
    assert np.all(T[~feas] == np.inf)
    for i in np.flatnonzero(feas):
        assert T[i] == pytest.approx(axis.plan((x1[i], v[i]), target).duration, rel=1e-13, abs=0.0)
