"""The n-period closed form of a one-period affine map, against plain iteration of the map and, for the exact
zero-order hold, against the matrix exponential of the continuous axis (scipy).

TickMap with Coulomb friction, advance_many, hold_input and min_ticks' search bounds, against oracles written
here: the continuous axis with dry friction solved piecewise by hand (exponentials, the stop instant from a log),
plain iteration of the one-period map, and the double integrator's hand-counted minimum (below the mutation-run
mark: the survivors of ``scripts/mutate.sh tmc_mujoco/core/discrete.py``).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import expm

from tmc_mujoco.core.discrete import TickMap, min_ticks
from tmc_mujoco.errors import InvalidParameter


def _iterate(tm: TickMap, x, v, u, n):
    for _ in range(n):
        x, v = x + tm.alpha * v + tm.gamma * u + tm.c1, tm.beta * v + tm.delta * u + tm.c2
    return x, v


def _zoh_expm(a, b, h):
    """Exact discretization of [x1, x2, u]' = [[0, 1, 0], [0, a, b], [0, 0, 0]] over h (Van Loan)."""
    e = expm(np.array([[0.0, 1.0, 0.0], [0.0, a, b], [0.0, 0.0, 0.0]]) * h)
    return e[0, 1], e[1, 1], e[0, 2], e[1, 2]  # alpha, beta, gamma, delta


@pytest.mark.parametrize(("a", "b", "h"), [(-0.95, 0.0475, 1e-3), (0.0, 1.0, 1e-3), (1.0, 2.0, 1e-3),
                                           (-40.0, 3.0, 0.01), (1e-9, 1.0, 0.02)])
def test_zero_order_hold_is_the_matrix_exponential(a, b, h):
    tm = TickMap.zero_order_hold(a, b, h)
    want = _zoh_expm(a, b, h)
    assert (tm.alpha, tm.beta, tm.gamma, tm.delta) == pytest.approx(want, rel=1e-13, abs=0.0)


@given(beta=st.floats(0.5, 1.5), alpha=st.floats(1e-4, 1e-2), gamma=st.floats(-1e-3, 1e-3),
       delta=st.floats(1e-4, 1.0), c1=st.floats(-1e-6, 1e-6), c2=st.floats(-1e-6, 1e-6),
       x=st.floats(-1.0, 1.0), v=st.floats(-1.0, 1.0), u=st.floats(-5.0, 5.0), n=st.integers(0, 60))
def test_closed_form_equals_iteration(beta, alpha, gamma, delta, c1, c2, x, v, u, n):
    tm = TickMap(1e-3, alpha, beta, gamma, delta, c1, c2)
    got = tm.advance(x, v, u, n)
    want = _iterate(tm, x, v, u, n)
    # rounding of n iterations, relative to the largest term that moved
    size = (1.0 + abs(x) + abs(v) + abs(delta * u) + abs(gamma * u)) * max(1.0, beta ** n) * (n + 1) ** 2
    assert got == pytest.approx(want, abs=1e-12 * size)


def test_semi_implicit_euler_double_integrator_by_hand():
    # MuJoCo's Euler on x'' = u: v+ = v + h u, x+ = x + h v+ = x + h v + h^2 u. After n steps from rest under u = 1:
    # v = n h, x = h^2 (1 + 2 + ... + n) = h^2 n (n + 1) / 2.
    h = 1e-3
    tm = TickMap(h, h, 1.0, h * h, h)
    x, v = tm.advance(0.0, 0.0, 1.0, 1000)
    assert v == pytest.approx(1.0, rel=1e-14)
    assert x == pytest.approx(h * h * 1000 * 1001 / 2, rel=1e-13)


def test_input_response_is_the_derivative():
    tm = TickMap(1e-3, 9.9e-4, 0.999, 4e-7, 8e-4, 1e-9, -2e-9)
    gx, gv = tm.input_response(37)
    x1, v1 = _iterate(tm, 0.0, 0.0, 1.0, 37)
    x0, v0 = _iterate(tm, 0.0, 0.0, 0.0, 37)
    assert (gx, gv) == pytest.approx((x1 - x0, v1 - v0), rel=1e-12)


@pytest.mark.parametrize(("kw", "match"), [
    ({"beta": 0.0}, "beta = dv\\+/dv must be > 0"),
    ({"beta": -0.5}, "beta = dv\\+/dv must be > 0"),
    ({"delta": 0.0}, "delta = dv\\+/du must be nonzero"),
    ({"alpha": math.nan}, "alpha must be a finite number"),
    ({"period": 0.0}, "period must be > 0"),
])
def test_bad_maps_are_refused(kw, match):
    args = {"period": 1e-3, "alpha": 1e-3, "beta": 1.0, "gamma": 5e-7, "delta": 1e-3} | kw
    with pytest.raises(InvalidParameter, match=match):
        TickMap(**args)


def test_lead_of_semi_implicit_euler_is_half_a_period():
    # a = 0, semi-implicit Euler: v+ = v + h*b*u, x+ = x + h*v+, so from rest x_n = b*u*h^2*n*(n+1)/2
    # = b*u*(n*h)^2/2 + (h/2)*v_n: the positions lead the continuous arc by h/2 per unit of velocity gained
    h, b = 1e-3, 2.0
    euler = TickMap(h, h, 1.0, h * h * b, h * b)
    assert euler.lead == pytest.approx(h / 2, rel=1e-9)
    assert TickMap.zero_order_hold(-0.95, 0.05, h).lead == 0.0
    x, v = euler.advance(0.0, 0.0, 3.0, 40)
    assert x == pytest.approx(b * 3.0 * (40 * h) ** 2 / 2 + euler.lead * v, rel=1e-12)


# --- friction, advance_many, hold_input, min_ticks (the survivors of a mutation run) ----------------------------------

def _segment(a, acc, x, v, t):
    """x' = v, v' = a*v + acc for t seconds, by hand."""
    if a == 0.0:
        return x + v * t + 0.5 * acc * t * t, v + acc * t
    e1 = math.expm1(a * t)
    return x + v * e1 / a + acc * (e1 / a - t) / a, v * (e1 + 1.0) + acc * e1 / a


def _stop_time(a, acc, v):
    """When v' = a*v + acc brings v to 0 (inf if never)."""
    if a == 0.0:
        t = -v / acc if acc != 0.0 else math.inf
    else:
        ratio = acc / (acc + a * v) if acc + a * v != 0.0 else -1.0
        t = math.log(ratio) / a if ratio > 0.0 else math.inf
    return t if t > 0.0 else math.inf


def _continuous_friction(a, b, coulomb, x, v, u, t):
    """The continuous axis x'' = a*x' + b*u - sign(x')*|b|*coulomb, stuck at rest while |u| <= coulomb."""
    for _ in range(4):
        if v == 0.0:
            if abs(u) <= coulomb:
                return x, 0.0
            sigma = math.copysign(1.0, b * u)
        else:
            sigma = math.copysign(1.0, v)
        acc = b * u - sigma * abs(b) * coulomb
        ts = _stop_time(a, acc, v) if v != 0.0 else math.inf
        if ts >= t:
            return _segment(a, acc, x, v, t)
        x, _ = _segment(a, acc, x, v, ts)
        v, t = 0.0, t - ts
    raise AssertionError("more than three segments")


def _iterate_sliding(tm, x, v, u, n, sigma):
    """n ticks of the affine map with the input u - sigma*offset (the friction offset has delta's sign)."""
    ue = u - sigma * math.copysign(tm.coulomb, tm.delta)
    for _ in range(n):
        x, v = x + tm.alpha * v + tm.gamma * ue + tm.c1, tm.beta * v + tm.delta * ue + tm.c2
    return x, v


# --- friction ----------------------------------------------------------------------------------------------------

FRICTION_CASES = [
    # a, b, coulomb, (x, v), u, n   (h = 0.01)
    (-0.5, 2.0, 0.3, (0.1, 0.4), -1.0, 120),   # brakes, stops mid-tick, slides back (|u| > coulomb)
    (-0.5, 2.0, 0.3, (0.1, 0.4), -0.2, 120),   # brakes, stops, sticks (|u| <= coulomb)
    (-0.5, 2.0, 0.3, (0.1, 0.4), -0.3, 120),   # stops, sticks: |u| == coulomb is still stuck
    (0.0, -1.5, 0.5, (-0.2, -0.3), -2.0, 90),  # b < 0: u = -2 pushes toward +; stops, slides on
    (0.4, 1.0, 1.0, (0.0, -0.2), 2.5, 70),     # unstable, coulomb exactly 1
    (-2.0, 3.0, 0.2, (0.0, 0.0), 1.0, 50),     # from rest, slides
    (-2.0, 3.0, 0.2, (0.5, 0.0), -0.2, 50),    # from rest, stuck at |u| == coulomb
    (-1.0, 2.0, 0.25, (0.3, 0.6), 1.0, 40),    # slides the whole time (no stop)
    (-1.0, 2.0, 0.25, (0.3, -0.6), 0.5, 40),   # slides against the input, stops, slides on
]


@pytest.mark.parametrize(("a", "b", "coulomb", "x0", "u", "n"), FRICTION_CASES)
def test_friction_advance_is_the_continuous_axis(a, b, coulomb, x0, u, n):
    h = 0.01
    tm = TickMap.zero_order_hold(a, b, h, coulomb=coulomb)
    assert tm.coulomb == coulomb
    assert tm.friction_offset == math.copysign(coulomb, b)
    for k in (0, 1, 7, n // 2, n):
        want = _continuous_friction(a, b, coulomb, x0[0], x0[1], u, k * h)
        got = tm.advance(x0[0], x0[1], u, k)
        assert got == pytest.approx(want, rel=1e-11, abs=1e-13)
    xs, vs = tm.advance_many(x0[0], x0[1], u, [0, 1, 7, n])
    assert xs.shape == vs.shape == (4,)
    for k, xk, vk in zip((0, 1, 7, n), xs, vs, strict=True):
        assert (xk, vk) == tm.advance(x0[0], x0[1], u, k)


def test_friction_sliding_on_a_general_map_is_the_iterated_map():
    # A semi-implicit-like map with constant terms: kappa != 1 and the per-period drift do not vanish. Sliding the
    # whole time (v stays > 0), so each tick is the affine map with u - offset.
    tm = TickMap(0.01, 0.0102, 0.995, 6e-5, 0.0119, 2e-6, -3e-6, coulomb=0.4)
    for u in (2.0, -0.2):
        for n in (1, 5, 30):
            got = tm.advance(0.2, 1.5, u, n)
            want = _iterate_sliding(tm, 0.2, 1.5, u, n, 1.0)
            assert want[1] > 0.0
            assert got == pytest.approx(want, rel=1e-12, abs=1e-15)
            assert tm.sliding(0.2, 1.5, u, n, 1.0) == pytest.approx(want, rel=1e-12, abs=1e-15)
            # the other sign, as if sliding backward (no check that it does)
            assert tm.sliding(0.2, 1.5, u, n, -1.0) == pytest.approx(_iterate_sliding(tm, 0.2, 1.5, u, n, -1.0),
                                                                     rel=1e-12, abs=1e-15)


def test_friction_stop_with_a_constant_term_is_an_input_offset():
    # c1 = gamma*s, c2 = delta*s is the zero-order hold of the input u + s: the crossing instant must use it.
    a, b, h, c, s = -0.8, 1.5, 0.01, 0.3, 0.25
    zoh = TickMap.zero_order_hold(a, b, h)
    tm = TickMap(h, zoh.alpha, zoh.beta, zoh.gamma, zoh.delta, zoh.gamma * s, zoh.delta * s, coulomb=c)
    for u, n in ((-1.5, 60), (-0.4, 60), (1.0, 3)):
        want = _continuous_friction(a, b, c, 0.0, 0.5, u + s, n * h)
        assert tm.advance(0.0, 0.5, u, n) == pytest.approx(want, rel=1e-10, abs=1e-12)


@pytest.mark.parametrize("v", [0.7, -0.7, 0.0])
def test_hold_input_keeps_the_velocity(v):
    tm = TickMap(0.01, 0.0102, 0.995, 6e-5, -0.0119, 2e-6, -3e-6, coulomb=0.4)  # delta < 0
    u = tm.hold_input(v)
    if v == 0.0:
        assert u == 3e-6 / -0.0119  # by hand: delta*u + c2 = 0, no friction term at rest
    else:
        # one tick of the map with u - sign(v)*offset keeps v
        assert _iterate_sliding(tm, 0.0, v, u, 1, math.copysign(1.0, v))[1] == pytest.approx(v, rel=1e-13)
        assert tm.advance(0.0, v, u, 1)[1] == pytest.approx(v, rel=1e-13)
    assert TickMap(0.01, 0.0102, 0.995, 6e-5, 0.0119).hold_input(2.0) == pytest.approx(0.005 * 2.0 / 0.0119)


# --- advance_many without friction, input_response, refusals -----------------------------------------------------


def test_advance_many_is_the_iterated_map():
    tm = TickMap(0.01, 0.0102, 0.995, 6e-5, 0.0119, 2e-6, -3e-6)
    ns = [0, 1, 4, 25]
    xs, vs = tm.advance_many(0.3, -0.8, 1.7, ns)
    for k, xk, vk in zip(ns, xs, vs, strict=True):
        x, v = 0.3, -0.8
        for _ in range(k):
            x, v = x + tm.alpha * v + tm.gamma * 1.7 + tm.c1, tm.beta * v + tm.delta * 1.7 + tm.c2
        assert (xk, vk) == pytest.approx((x, v), rel=1e-12, abs=1e-15)


def test_input_response_of_zero_ticks_is_zero():
    assert TickMap(0.01, 0.0102, 0.995, 6e-5, 0.0119, 2e-6, -3e-6).input_response(0) == (0.0, 0.0)


@pytest.mark.parametrize(("kw", "message"), [
    ({"beta": -0.5}, "tick map beta = dv+/dv must be > 0, got -0.5: the period is too long for this axis's damping "
                     "(the integrator reverses the velocity within one period)"),
    ({"delta": 0.0}, "tick map delta = dv+/du must be nonzero: the input does not move the axis"),
    ({"coulomb": -0.1}, "tick map coulomb must be >= 0 (input units), got -0.1"),
])
def test_refusal_messages_in_full(kw, message):
    args = {"period": 1e-3, "alpha": 1e-3, "beta": 1.0, "gamma": 5e-7, "delta": 1e-3} | kw
    with pytest.raises(InvalidParameter) as info:
        TickMap(**args)
    assert str(info.value) == message


def test_zero_order_hold_keeps_the_drift_exactly():
    # Written, not recovered as log(exp(a*h))/h (which costs ulps of a for some a: the ones picked here).
    h = 1e-3
    picked = [a for a in np.linspace(0.5, 3.0, 400).tolist() if math.log(math.exp(a * h)) / h != a][:5]
    assert picked
    for a in picked:
        assert TickMap.zero_order_hold(a, 2.0, h).effective_drift == a


# --- min_ticks -----------------------------------------------------------------------------------------------------

UNIT = TickMap(1.0, 1.0, 1.0, 0.5, 1.0)  # the double integrator's zero-order hold, h = b = 1: exact arithmetic


def _hand_min_ticks(d):
    """Rest to rest over d > 0 with |u| <= 1 on UNIT: sum(u) = 0 and sum((N-1-k)*u_k) = d, whose largest value
    with |u_k| <= 1 is floor(N^2/4) (+1 on the first half, -1 on the second): the fewest N with floor(N^2/4) >= d."""
    n = 1
    while n * n // 4 < d:
        n += 1
    return n


@pytest.mark.parametrize("d", [1.0, 2.0, 2.5, 4.0, 6.0, 6.25, 9.0, 9.5, 12.0, 16.0, 16.5, 30.0, 56.0, 64.0, 100.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_min_ticks_double_integrator_by_hand(d, sign):
    want = _hand_min_ticks(d)
    # the full scan (no switch guess) from a guess within extra of the answer, either side
    for n_guess in {max(1, want - 8), want, want + 3}:
        assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), sign * d, n_guess) == want
    # the continuous switch as the guess: T* = 2 sqrt(d), the switch at sqrt(d)
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), sign * d, want, int(math.sqrt(d))) == want


def test_min_ticks_searches_exactly_n_guess_plus_minus_extra():
    d, want = 16.0, 8
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), d, want, extra=0) == want
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), d, want - 1, extra=0) is None
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), d, want - 9) is None  # default extra = 8
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), d, want - 8) == want
    # a guess above: the first N of the range that lands (holding at the target is feasible), not the minimum
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), d, want + 9) == want + 1


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_min_ticks_near_window_is_three_either_side(sign):
    # d = N^2/4 for N = 8: the only landings at N are n1 = 3 (free input at +1) and n1 = 4 (free input at -1).
    # With the full scan off (scan_limit below n_guess) and extra = 0 only the window k1 +- 3 is tried.
    def near(k1):
        return min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), sign * 16.0, 8, k1, extra=0, scan_limit=0)

    assert near(7) == 8    # window 4..6: n1 = 4, free input at the bound of the second arc
    assert near(8) is None  # window 5..6
    assert near(0) == 8    # window 0..3: n1 = 3, free input at the bound of the first arc
    assert near(-1) is None
    assert near(None) is None  # no guess: no window
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), sign * 16.0, 8, None, extra=0) == 8  # the full scan finds it


def test_min_ticks_two_ticks_switch_at_zero():
    # N = 2 over d = 1: the only landing is n1 = 0 (u = +1, -1), the edge of both the window and the full scan.
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), 1.0, 2, None, extra=0) == 2
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), 1.0, 2, 0, extra=0, scan_limit=0) == 2
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), 1.0, 2, 3, extra=0, scan_limit=0) == 2  # window max(0, 0)..0


def test_min_ticks_scan_limit():
    # The full scan runs while n_guess <= scan_limit (default 5000); beyond, only the window.
    d = 4993 * 4993 // 4  # N = 4993 on UNIT
    assert _hand_min_ticks(d) == 4993
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), d, 5000) == 4993
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), d, 5001) is None
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), 16.0, 8, scan_limit=8) == 8
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), 16.0, 8, scan_limit=7) is None


def test_min_ticks_zero_ticks_only_at_rest_on_the_target():
    assert min_ticks(UNIT, -1.0, 1.0, (3.0, 0.0), 3.0, 5) == 0
    # by hand: one tick needs u = -1 and ends at 3.5; two need u0 = -1.5; three: u = (-1, -0.5, 0.5)
    assert min_ticks(UNIT, -1.0, 1.0, (3.0, 1.0), 3.0, 1) == 3
    assert min_ticks(UNIT, -1.0, 1.0, (3.0, 0.0), 4.0, 2) == 2


def _one_tick_start(u, v):
    """The start from which the input u lands on (0, 0) in one tick of UNIT: v + u = 0, x + v + u/2 = 0."""
    assert v == -u
    return (-v - 0.5 * u, v)


@pytest.mark.parametrize("u", [0.5, -0.75, 1.0, -1.0])
def test_min_ticks_one_tick(u):
    x0 = _one_tick_start(u, -u)
    assert min_ticks(UNIT, -1.0, 1.0, x0, 0.0, 1) == 1
    assert min_ticks(UNIT, -1.0, 1.0, x0, 0.0, 1, extra=0) == 1
    assert min_ticks(UNIT, -1.0, 1.0, (x0[0] + 10.0, x0[1]), 10.0, 2) == 1  # relative to the target
    assert min_ticks(UNIT, -1.0, 1.0, x0, 0.0, 10) == 2  # the range starts at n_guess - 8 = 2: not the minimum
    # the velocity is met in one tick but not the position: two ticks at best, and never one
    assert min_ticks(UNIT, -1.0, 1.0, (x0[0] + 0.25, x0[1]), 0.0, 1) not in (None, 0, 1)
    # out of bounds: u = 1.5 would land in one tick
    assert min_ticks(UNIT, -1.0, 1.0, _one_tick_start(1.5 * math.copysign(1.0, u), -1.5 * math.copysign(1.0, u)),
                     0.0, 1, extra=0) is None


def test_min_ticks_one_tick_position_tolerance():
    # a one-tick landing is accepted within 1e-12*max(1, |x - target|) of the target (at rest: the input is 0)
    assert min_ticks(UNIT, -1.0, 1.0, (1e-12, 0.0), 0.0, 1, extra=0) == 1
    assert min_ticks(UNIT, -1.0, 1.0, (0.5e-12, 0.0), 0.0, 1, extra=0) == 1
    assert min_ticks(UNIT, -1.0, 1.0, (1.5e-12, 0.0), 0.0, 1, extra=0) is None
    assert min_ticks(UNIT, -1.0, 1.0, (0.5, 0.0), 0.0, 1, extra=0) is None
    # from (64, -128), u = 128 lands in one tick (bounds +-200): the tolerance is 1e-12*64 there
    assert min_ticks(UNIT, -200.0, 200.0, (64.0, -128.0), 0.0, 1, extra=0) == 1
    assert min_ticks(UNIT, -200.0, 200.0, (64.0 + 0.5e-12 * 64.0, -128.0), 0.0, 1, extra=0) == 1
    assert min_ticks(UNIT, -200.0, 200.0, (64.0 + 1.5e-12 * 64.0, -128.0), 0.0, 1, extra=0) is None


def test_min_ticks_slack_is_relative_to_the_bounds():
    # bounds [-4, 4]: slack 4e-9. The one-tick input 4 + 3e-9 is accepted, 4 + 5e-9 is not.
    for excess, ok in ((3e-9, True), (5e-9, False)):
        u = 4.0 + excess
        got = min_ticks(UNIT, -4.0, 4.0, _one_tick_start(u, -u), 0.0, 1, extra=0)
        assert got == (1 if ok else None)


def test_min_ticks_uncontrollable_map_never_lands():
    # beta = 1/2, alpha = 1, input direction (gamma, delta) = (-2, 1): an eigenvector of the map (eigenvalue 1/2), so
    # by hand every reachable state is A^N x0 + s*(-2, 1); from (1, 0) (eigenvector, eigenvalue 1) never (0, 0).
    tm = TickMap(1.0, 1.0, 0.5, -2.0, 1.0)
    for n_guess in (1, 2, 3, 10):
        assert min_ticks(tm, -1.0, 1.0, (1.0, 0.0), 0.0, n_guess) is None


def test_min_ticks_one_tick_on_a_damped_map():
    # by hand: one tick with input u ends at rest iff v = -(delta*u + c2)/beta and x = -(alpha*v + gamma*u + c1)
    tm = TickMap(0.01, 0.0102, 0.995, 6e-5, 0.0119, 2e-6, -3e-6)
    for u in (0.8, -0.3):
        v = -(tm.delta * u + tm.c2) / tm.beta
        x = -(tm.alpha * v + tm.gamma * u + tm.c1)
        assert min_ticks(tm, -1.0, 1.0, (x + 2.0, v), 2.0, 1, extra=0) == 1
        assert min_ticks(tm, -0.25, 0.25, (x + 2.0, v), 2.0, 1, extra=0) is None  # u out of these bounds


def test_min_ticks_bounds_are_inclusive_to_the_slack():
    # Exact ties on UNIT (dyadic numbers, exact arithmetic): an input of exactly u_max + slack or u_min - slack is
    # accepted (slack = 1e-9*max(|u_min|, |u_max|)).
    slack = 1e-9
    for tie in (1.0 + slack, -1.0 - slack):
        x0 = _one_tick_start(tie, -tie)
        assert min_ticks(UNIT, -1.0, 1.0, x0, 0.0, 1, extra=0) == 1
    # two ticks, n1 = 0: by hand u_a = -x - 1.5 v, u_b = x + 0.5 v (the free inputs of ticks 0 and 1)
    for p, q in ((1.0 + slack, 0.5), (-1.0 - slack, 0.5), (0.5, 1.0 + slack), (0.5, -1.0 - slack)):
        v = -(p + q)
        x = q - 0.5 * v
        assert -x - 1.5 * v == p and x + 0.5 * v == q  # the construction is exact
        assert min_ticks(UNIT, -1.0, 1.0, (x, v), 0.0, 2, None, extra=0) == 2


def test_min_ticks_no_window_without_a_guess():
    # N = 2 over d = 1 lands only with n1 = 0; with no switch guess and the full scan off nothing is tried
    assert min_ticks(UNIT, -1.0, 1.0, (0.0, 0.0), 1.0, 2, None, extra=0, scan_limit=0) is None


def test_zero_order_hold_advance_is_the_continuous_arc_bit_for_bit():
    # documented: the n-period form of the zero-order hold is the continuous arc itself (a' = a, A' = b*u, kappa = 1,
    # no drift term), not recovered from the six rounded numbers
    from tmc_mujoco.core.arcs import arc_f

    for a in (-3.7, -0.95, 0.0, 0.3, 1.3):
        for b in (0.0475, 0.7, 1.9, 3.3):
            tm = TickMap.zero_order_hold(a, b, 1e-3)
            for u, n in ((1.0, 7), (-2.3, 333), (0.37, 1000)):
                dx, v = arc_f(a, b * u, 0.0, 0.25, n * 1e-3)
                assert tm.advance(0.5, 0.25, u, n) == (0.5 + dx, v)


@pytest.mark.parametrize("u", [0.4, -0.4])
def test_friction_stuck_at_the_coulomb_input_despite_a_constant_term(u):
    # at rest with |u| <= coulomb the axis sticks: the state is kept, whatever the map's constant terms
    tm = TickMap(0.01, 0.0102, 0.995, 6e-5, 0.0119, 2e-6, -3e-6, coulomb=0.4)
    assert tm.advance(0.2, 0.0, u, 10) == (0.2, 0.0)
