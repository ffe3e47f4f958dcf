"""Plans at the edges: T* is right or refused (one-line InvalidParameter), never a wrong finite number.

Expected values come from independent sources only:
* the 60-digit reference ``tests/decimal_ref.py`` (first arc followed in time, bisection for the switch);
* asymptotic forms derived by hand. From rest at distance d on a symmetric unstable axis (acceleration A, drift
  a > 0), in units of time 1/a and length A/a^2 (L = a^2 d/A): the first arc takes ln 2 to bring the velocity
  within e^(-L - ln 2) of the band edge, and the final arc hovers there for L + ln 2, so
  ``T* = (L + 2 ln 2)/a + O(e^(-L))``;
* the double integrator by hand: from (0, v) moving away, ``T* = (1 + sqrt 2)|v|/A``.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

import numpy as np
import pytest
from decimal_ref import D, curve, min_time, min_time_double_integrator

from tmc_mujoco import AxisModel, InvalidParameter
from tmc_mujoco.core import arcs

EPS = 2.0**-52


# --- overflow and underflow: the issue's cases --------------------------------------------------------------------
def test_tiny_acceleration_unstable_axis_is_refused_not_wrong():
    """Was 1.876e195 (plan) and 5.0e299 (min_time). Exact: T* = (L + 2 ln 2)/a with L = a^2*1/(2e-300) = 5e299,
    i.e. 5e299 s, whose square (entering the solver) is not a float: refused by both paths."""
    axis = AxisModel(1.0, 2.0, 1e-300)
    too_large = r"T\* ~ 5e\+299 s, too large to plan in double precision \(durations from 1\.5e-154 s to 5\.2e\+151 s"
    with pytest.raises(InvalidParameter, match=too_large) as e:
        axis.plan((0.0, 0.0), 1.0)
    assert "\n" not in str(e.value)
    with pytest.raises(InvalidParameter, match=r"state 0 .* T\* ~ 5e\+299 s"):
        axis.min_time(np.array([0.0]), np.array([0.0]), 1.0)


@pytest.mark.parametrize(("a", "b", "u"), [(1e308, 2.0, 3.0), (-1e308, 2.0, 3.0), (1e160, 1.0, 1.0), (-1e160, 1, 1)])
def test_drift_whose_length_scale_underflows_is_refused(a, b, u):
    """a = 1e308 gave 1.798 s (exact 1.67e307), a = 1e160 gave 111.8 (exact 1e160): the length scale |b*u|/a^2 of
    such an axis is below the smallest normal float, so no position of it is resolved."""
    with pytest.raises(InvalidParameter, match=r"a = .* is too large .* length scale \|b\*u\|/a\^2 underflows"):
        AxisModel(a, b, u)
    AxisModel(math.copysign(1e150, a), b, u)  # inside the range


@pytest.mark.parametrize(("b", "u_max", "u_min"), [(1e-200, 1e-200, None), (1e200, 1e200, None), (1.0, 1.0, -1e-320)])
def test_accelerations_that_over_or_underflow_are_refused(b, u_max, u_min):
    """``plan --a 1 --b 1e-200 --u-max 1e-200`` was a ZeroDivisionError: b*u_max = 1e-400 is 0 in double."""
    with pytest.raises(InvalidParameter, match=r"\|b\*u_m(ax|in)\| = .* (under|over)flows; .* must lie in"):
        AxisModel(1.0, b, u_max, u_min)


def test_durations_below_the_representable_range_are_refused():
    """T* ~ 1e-165 s and ~1e-306 s: their squares underflow; the old answers were 0.0 and 1/2.4 of the exact."""
    with pytest.raises(InvalidParameter, match=r"T\* ~ .*, too small to plan in double precision"):
        AxisModel(0.0, 1e300, 1.0).plan((1e-30, 0.0))
    v = 4.450147717014403e-307
    with pytest.raises(InvalidParameter, match=r"T\* ~ .*, too small to plan in double precision"):
        AxisModel(0.0, -1.0, 1.0).plan((0.0, v))
    # just inside: (1 + sqrt 2)|v|/A by hand
    v = 1e-150
    assert AxisModel(0.0, -1.0, 1.0).plan((0.0, v)).duration == pytest.approx((1 + math.sqrt(2)) * v, rel=1e-14)
    assert AxisModel(0.0, 1.0, 1.0).plan((1e200, 0.0)).duration == pytest.approx(2e100, rel=1e-15)


def test_far_target_on_the_paper_axis_is_exact_but_not_runnable_forward():
    """The paper axis (a = 1, A = 6) from rest: T* = L + 2 ln 2 (L = target/6) to e^(-L). Above ~4,259 m a*T* passes
    ln(DBL_MAX) = 709.78: the plan is still exact (evaluated backward from the target), but running it forward
    overflows; check_horizon refuses it in one line."""
    axis = AxisModel(1.0, 2.0, 3.0)
    for target in (4000.0, 4300.0, 2e4):
        p = axis.plan((0.0, 0.0), target)
        assert p.duration == pytest.approx(target / 6.0 + 2.0 * math.log(2.0), rel=1e-13)
    axis.check_horizon(axis.plan((0.0, 0.0), 4000.0).duration)
    with pytest.raises(InvalidParameter, match=r"a\*T\* = 718\.053 .* exceeds ln\(DBL_MAX\) = 709\.78") as e:
        axis.check_horizon(axis.plan((0.0, 0.0), 4300.0).duration)
    assert "\n" not in str(e.value)
    assert axis.horizon == pytest.approx(709.782712893384)
    assert AxisModel(-1.0, 2.0, 3.0).horizon == math.inf
    # damping = -1e6 N*s/m on a 1 kg carriage: a = 1e6 1/s, a 1 m move is 1.7e5 e-foldings
    strong = AxisModel(1e6, 1.0, 10.0)
    p = strong.plan((0.0, 0.0), 1.0)
    assert p.duration == pytest.approx((1e12 / 10.0 + 2 * math.log(2.0)) / 1e6, rel=1e-12)
    with pytest.raises(InvalidParameter, match=r"a\*T\* = 1e\+11"):
        strong.check_horizon(p.duration)


# --- next to the switching curve -------------------------------------------------------------------------------
def _ref(axis: AxisModel, xi, v) -> Decimal:
    if axis.a == 0.0:
        return min_time_double_integrator(axis.acc_pos, axis.acc_neg, xi, v)
    return min_time(axis.a, axis.acc_pos, axis.acc_neg, xi, v, digits=40)


def test_issue_state_32_ulps_off_the_curve():
    """Was 1.0 (snapped onto the curve); exact 1.0000001192092896 (50 digits, and Ruckig)."""
    axis = AxisModel(a=0.0, b=1.0, u_max=1.0)
    target = -0.49999999999999645
    ref = _ref(axis, D(0.0) - D(target), -1.0)
    assert abs(float(ref) - 1.0000001192092896) <= 1e-16
    p = axis.plan((0.0, -1.0), target)
    assert abs(D(p.duration) - ref) <= Decimal("1e-15") * ref
    assert abs(D(float(axis.min_time(0.0, -1.0, target))) - ref) <= Decimal("1e-15") * ref


@pytest.mark.parametrize(("axis", "v"), [
    (AxisModel(0.0, 1.0, 1.0), -1.0),
    (AxisModel(0.0, 2.0, 1.0, -2.0), 1.0),
    (AxisModel(0.0, 1.0, 1.0), 0.0),
])
def test_states_exactly_on_the_curve_keep_a_single_arc(axis, v):
    """a = 0: x = v^2/(2A) is exact in double for these v; at v = 0 the state is the target."""
    acc = axis.acc_pos if v < 0 else axis.acc_neg
    xi = v * v / (2.0 * acc) if v else 0.0
    p = axis.plan((xi + 0.0, v))
    assert p.switch_time == 0.0
    assert p.duration == abs(v / acc)
    assert float(axis.min_time(xi, v)) == abs(v / acc)


NEAR_AXES = [
    AxisModel(0.0, 1.0, 1.0),
    AxisModel(0.0, 2.0, 1.0, -3.0),
    AxisModel(-1.0, 1.0, 2.0),
    AxisModel(-2.0, -1.5, 1.0, -4.0),
    AxisModel(1.0, 2.0, 3.0),
    AxisModel(0.7, 1.0, 2.0, -0.5),
    AxisModel(1e-7, 1.0, 1.0),
]
ULPS = [1, 2, 3, 10, 100, 1000, 10**4, 10**5, 10**6]


@pytest.mark.parametrize("axis", NEAR_AXES, ids=lambda ax: f"a={ax.a},b={ax.b},u=[{ax.u_min},{ax.u_max}]")
def test_states_ulps_off_the_curve_against_reference(axis):
    """States 1..1e6 ulps off the curve on both sides, T* within 1e-9 (relative) of the 60-digit reference, by
    plan() and min_time(); once with a target whose x1 - target rounds (the planner gets it exactly)."""
    worst = 0.0
    for v in (-1.3, 0.4):
        if not axis.is_feasible(v):
            continue
        g = float(curve(D(axis.a), D(axis.acc_pos), D(axis.acc_neg), D(v)))
        ulp = math.ulp(g)
        xs = [g + sign * k * ulp for k in ULPS for sign in (1, -1)]
        refs = [_ref(axis, x, v) for x in xs]
        t_vec = axis.min_time(np.array(xs), np.full(len(xs), v))
        for x, ref, tv in zip(xs, refs, t_vec, strict=True):
            for t in (axis.plan((x, v)).duration, float(tv)):
                err = float(abs(D(t) - ref) / ref)
                worst = max(worst, err)
                assert err <= 1e-9, (x, v, t, float(ref))
        # x1 = x + 0.3 rounds; the exact x1 - target is what T* belongs to
        target = 0.3
        for x in xs[:6]:
            x1 = x + target
            ref = _ref(axis, D(x1) - D(target), v)
            for t in (axis.plan((x1, v), target).duration, float(axis.min_time(x1, v, target))):
                assert float(abs(D(t) - ref) / ref) <= 1e-9, (x1, v, t, float(ref))
    print(f"worst relative error {worst:.2e}")


def test_curve_in_double_double_against_reference():
    """arcs.curve_position_dd to 1e-19 relative (what 1e-9 in T* needs: T* moves like sqrt(ds)) on both sides of
    the series cutoff, next to the band edge (1 + w down to 1e-12) and far beyond the terminal velocity."""
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(400):
        a = float(rng.choice([0.0, 1.0, -1.0]) * 10 ** rng.uniform(-8, 2))
        acc = float(rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-3, 3))
        w = [-1 + 10 ** rng.uniform(-12, -0.1), rng.uniform(-0.06, 0.06), 10 ** rng.uniform(-2, 8)][rng.integers(3)]
        v = float(rng.normal() * 10) if a == 0.0 else float(w * acc / a)
        if a != 0.0 and 1.0 + a * v / acc <= 0.0:
            continue
        g = arcs.curve_position_dd(a, acc, v)
        with localcontext() as ctx:
            ctx.prec = 60
            da, dacc, dv = D(a), D(acc), D(v)
            dw = da * dv / dacc
            if a == 0.0:
                ref = dv * dv / (2 * dacc)
            elif abs(dw) < Decimal("1e-6"):  # the series, where the log form would cancel 60 digits away
                ref = dv * dv / dacc * sum((-dw) ** k / (k + 2) for k in range(12))
            else:
                ref = dv / da - dacc / (da * da) * (1 + dw).ln()
        if ref == 0:
            continue
        worst = max(worst, float(abs((D(g[0]) + D(g[1]) - ref) / ref)))
    assert worst <= 1e-19, worst


# --- next to the band edge of an unstable axis ---------------------------------------------------------------------
def test_issue_band_edge_case():
    """delta = 1.3e-4, a*T* = 9: was 1.6e-6 off (the float s had the wrong sign, 3.5e-11 m from the curve)."""
    axis = AxisModel(6.775075376060343, 34.522442263479114, 0.3009136361048921, -106.48411349466572)
    x0, target = (317.3373432064443, 542.5209805356022), 955.0136830745523
    ref = min_time(axis.a, axis.acc_pos, axis.acc_neg, D(x0[0]) - D(target), x0[1], digits=40)
    assert float(abs(D(axis.plan(x0, target).duration) - ref) / ref) <= 1e-12
    assert float(abs(D(float(axis.min_time(x0[0], x0[1], target))) - ref) / ref) <= 1e-12


def test_band_edge_accuracy_as_documented(monkeypatch):
    """The README's table: random unstable axes, velocities delta (relative) inside a band edge, positions up to
    30 length scales |A|/a^2 away; T* against the reference (run with 90 digits: it follows the first arc forward,
    which costs ~a*T*/2.3 digits). Documented: 1e-10 for delta >= 1e-7 and a*T* < 40."""
    import decimal_ref

    monkeypatch.setattr(decimal_ref, "PREC", 90)
    rng = np.random.default_rng(2026)
    worst, n = 0.0, 0
    while n < 40:
        a = float(np.exp(rng.uniform(np.log(0.1), np.log(10.0))))
        b = float(rng.choice([-1.0, 1.0]) * np.exp(rng.uniform(np.log(0.1), np.log(50.0))))
        u_max = float(np.exp(rng.uniform(np.log(0.1), np.log(10.0))))
        u_min = -u_max if rng.uniform() < 0.4 else -float(u_max * np.exp(rng.uniform(np.log(0.1), np.log(10.0))))
        axis = AxisModel(a, b, u_max, u_min)
        lo, hi = axis.velocity_bounds
        delta = float(10 ** rng.uniform(-7, -2))
        v = lo * (1 - delta) if rng.uniform() < 0.5 else hi * (1 - delta)
        xi = float(rng.choice([-1, 1]) * max(axis.acc_pos, -axis.acc_neg) / a**2 * 10 ** rng.uniform(-2, 1.5))
        t = axis.plan((xi, v)).duration
        if a * t >= 40.0:
            continue
        ref = min_time(a, axis.acc_pos, axis.acc_neg, xi, v, digits=30)
        for got in (t, float(axis.min_time(xi, v))):
            err = float(abs(D(got) - ref) / ref)
            worst = max(worst, err)
            assert err <= 1e-10, (axis, xi, v, delta, got, float(ref))
        n += 1
    print(f"worst {worst:.2e}")
