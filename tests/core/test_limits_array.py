"""The vectorized T* with a cap and friction (core/limits_array.py) against the scalar plan (limits.duration) and
the 50-digit reference (tests/limits_ref.py).

Elementwise equality is to the last bits of numpy's transcendental functions against the math module's (they differ
in ~5% of arguments, as between planner.solve and planner.solve_one); at a = 0 there are none and the two agree to
an ulp or two (Python's ``x**2`` is libm's pow, numpy's is ``x*x``).
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

import numpy as np
import pytest
from limits_ref import Ref

from tmc_mujoco.core import arcs, limits, limits_array
from tmc_mujoco.core.axis import AxisModel

EPS = 2.0**-52


def _axis(a, acc_pos, acc_neg, fric=0.0, v_max=math.inf):
    return limits.LimitAxis(a, acc_pos, acc_neg, acc_pos, acc_neg, fric, v_max)


def _scalar(ax, xi, v):
    """limits.duration elementwise (inf where infeasible, as limits.min_time promises)."""
    return np.array([limits.duration(ax, x, w) if limits.feasible(ax, w) else math.inf
                     for x, w in zip(xi.tolist(), v.tolist(), strict=True)])


def _axes(a):
    """Stable, a = 0 and unstable axes: symmetric and asymmetric bounds, friction up to 0.9 of the smaller bound
    (there |A2| > 16 |A1|: the first arc's time is recomputed), caps reachable, holdable or not, and none."""
    out = []
    for acc_pos, acc_neg in ((2.0, -2.0), (1.0, -3.0), (6.8, -26.3)):
        for share, v_max in ((0.0, 0.3), (0.3, math.inf), (0.3, 2.0), (0.9, 0.3), (0.9, 50.0)):
            out.append(_axis(a, acc_pos, acc_neg, share * min(acc_pos, -acc_neg), v_max))
    return out


def _states(ax, rng, n):
    """Random states over three length scales, with rest, cap and on-curve states (a cap that cannot be held is
    left out of those: see test_beyond_an_unholdable_cap_next_to_the_curve) and, for a > 0, the band's edges."""
    bp, bn = ax.acc_pos + ax.fric, ax.acc_neg - ax.fric
    lo, hi = (-bp / ax.a, -bn / ax.a) if ax.a > 0.0 else (-5.0, 5.0)
    v = rng.uniform(1.1 * lo, 1.1 * hi, n)
    xi = rng.uniform(-5.0, 5.0, n) * rng.choice([1e-3, 1.0, 100.0], n)
    cap = ax.v_max if math.isfinite(ax.v_max) else 1.0
    v[:40] = np.repeat([0.0, cap, -cap, np.nextafter(lo, 0.0), np.nextafter(hi, 0.0)], 8)
    xi[:4] = 0.0
    k = slice(40, 40 + n // 10)  # on the curve, to rounding
    holdable = all(ax.acc_neg <= s * (ax.fric - ax.a * ax.v_max) <= ax.acc_pos for s in (1.0, -1.0))
    w_lo, w_hi = (0.999 * lo, 0.999 * hi) if holdable else (max(0.999 * lo, -cap), min(0.999 * hi, cap))
    w = np.clip(v[k], w_lo, w_hi)
    acc = np.where(w < 0.0, bp, bn)
    v[k], xi[k] = w, w * w / acc * arcs.psi(ax.a * w / acc)
    return xi, v


def _ulps(got, want):
    return np.abs(got - want) / np.spacing(np.abs(want))


def test_double_integrator_matches_the_scalar_to_two_ulps():
    rng = np.random.default_rng(1)
    for ax in _axes(0.0):
        xi, v = _states(ax, rng, 1500)
        assert _ulps(limits_array.min_time(ax, xi, v), _scalar(ax, xi, v)).max() <= 2.0


@pytest.mark.parametrize("a", [-6.0, -1.3, -0.3, 1e-9, 0.5, 1.5])
def test_random_arrays_match_the_scalar(a):
    rng = np.random.default_rng(int(abs(a) * 10) + (a > 0))
    d = []
    for ax in _axes(a):
        xi, v = _states(ax, rng, 1000)
        got, want = limits_array.min_time(ax, xi, v), _scalar(ax, xi, v)
        assert np.array_equal(np.isinf(got), np.isinf(want)) and not np.isnan(got).any()
        fin = np.isfinite(want)
        d.append(_ulps(got[fin], want[fin]))
    d = np.concatenate(d)
    # the rare large ones are amplified by the plan's own conditioning (s = xi - Gamma cancelling, t1 from the
    # invariant with A2/A1 up to 16), as between planner.solve and planner.solve_one
    assert np.mean(d == 0.0) > 0.6 and np.mean(d <= 4.0) > 0.95 and d.max() * EPS < 1e-12


def test_beyond_an_unholdable_cap_next_to_the_curve():
    # A state faster than a cap it cannot hold, a few 1e-17 m left of the curve: both forms brake to the cap and
    # plan from there, where the planner recomputes s from x_cap; its rounding (~eps*|Gamma(v)|) counts like
    # sqrt(|s|) there, in the scalar form as in this one. Both stay within 1e-7 of the reference.
    ax = _axis(-1.3, 1.0, -3.0, 0.9, 2.0)
    xi, v = -1.616245881019245, 5.069591282862042
    ref = float(Ref(ax.a, ax.acc_pos, ax.acc_neg, ax.fric, ax.v_max).min_time(xi, v))
    got = float(limits_array.min_time(ax, xi, v))
    assert got == pytest.approx(ref, rel=1e-7) and limits.duration(ax, xi, v) == pytest.approx(ref, rel=1e-7)


@pytest.mark.parametrize(("axis", "xi", "v"), [
    ((0.0, 3.0, -3.0, 0.6, 0.8), [-2.0, -3.0, 1.0], [0.0, 1.2, 0.5]),  # cruise, back from above the cap, split arc
    ((-0.7, 2.0, -1.5, 0.4, 0.6), [-3.0, 2.5, 0.3, -40.0], [0.1, -0.9, 0.6, 0.6]),
    ((-2.0, 1.2, -2.8, 0.9, None), [1.5, -0.2, 4.0], [0.4, -0.7, -1.3]),  # |A2| > 16 |A1| on one side
    ((0.5, 2.5, -1.0, 0.6, 0.7), [-2.0, 1.0, 0.05], [0.3, -2.0, 0.69]),  # unstable, a cap inside the band
    ((1.5, 1.0, -2.0, 0.3, None), [-0.4, 0.8], [0.5, -0.8]),
])
def test_matches_the_50_digit_reference(axis, xi, v):
    a, acc_pos, acc_neg, fric, v_max = axis
    ax = _axis(a, acc_pos, acc_neg, fric, math.inf if v_max is None else v_max)
    ref = Ref(a, acc_pos, acc_neg, fric, v_max)
    want = [float(ref.min_time(x, w)) for x, w in zip(xi, v, strict=True)]
    assert limits_array.min_time(ax, xi, v) == pytest.approx(want, rel=1e-12)


def test_shapes_nan_inf_rest_and_xi_lo():
    ax = _axis(0.4, 2.0, -1.0, 0.3, 0.9)  # the band is (-5.75, 3.25)
    t = limits_array.min_time(ax, np.linspace(-1.0, 1.0, 3)[:, None], [-6.0, -1.0, 0.0, 1.0, 3.25])
    assert t.shape == (3, 5) and np.isinf(t[:, [0, 4]]).all() and np.isfinite(t[:, 1:4]).all()
    assert limits_array.min_time(ax, 0.0, 0.0).shape == () and float(limits_array.min_time(ax, 0.0, 0.0)) == 0.0
    t = limits_array.min_time(ax, [math.nan, 1.0, math.inf, 1.0], [0.0, math.nan, 0.0, -math.inf])
    assert np.isnan(t[:2]).all() and np.isinf(t[2:]).all()
    # xi_lo counts next to the curve: a state an ulp off it, with the low part of its position
    xi, lo = arcs.two_sum(0.3, -0.1)
    v = -math.sqrt(2.0 * 2.3 * xi)  # the a = 0 branch for v < 0: xi = v^2/(2*(A_pos + F))
    flat = _axis(0.0, 2.0, -1.0, 0.3, 0.9)
    got = limits_array.min_time(flat, [xi, xi], [v, v], [lo, 0.0])
    assert got.tolist() == [limits.duration(flat, xi, v, lo), limits.duration(flat, xi, v)]


def test_axis_model_min_time_is_the_vectorized_form():
    m = AxisModel(-1.3245, 0.3311, 20.57, -79.43, coulomb=1.5)  # the gantry's z axis
    x1, x2 = np.linspace(-0.5, 0.5, 7)[:, None], np.linspace(-1.0, 1.0, 5)[None, :]
    assert np.array_equal(m.min_time(x1, x2), limits_array.min_time(m._lim_axis, x1, x2))


# --- written against the mutation run's survivors: the frictionless uncapped axis, the low part, one state ----------


def _ref_time(ax, xi, v, xi_lo=0.0):
    with localcontext() as c:
        c.prec = 50
        ref = Ref(ax.a, ax.acc_pos, ax.acc_neg, ax.fric, None if ax.v_max == math.inf else ax.v_max)
        return float(ref.min_time(Decimal(xi) + Decimal(xi_lo), v))


def _on_curve(ax, v):
    """``(xi, xi_lo)``: the curve's position at v in 50 digits, as a float and the float of the remainder."""
    with localcontext() as c:
        c.prec = 50
        ref = Ref(ax.a, ax.acc_pos, ax.acc_neg, ax.fric, None if ax.v_max == math.inf else ax.v_max)
        g = ref.curve(v)
        return float(g), float(g - Decimal(float(g)))


# bounds and friction in binary fractions: A -+ F is exact in floats, as in the reference's 50 digits
@pytest.mark.parametrize("ax", [_axis(-1.25, 2.0, -1.5), _axis(0.0, 1.0, -3.0), _axis(0.75, 2.5, -1.0)],
                         ids=["stable", "double-integrator", "unstable"])
def test_a_frictionless_uncapped_axis_is_the_two_arc_plan(ax):
    xi = np.array([[-0.8, 0.3, 2.0], [0.05, -1.5, 0.0]])
    v = np.array([[0.4, -0.6, 0.0], [0.7, 0.2, -0.5]])
    want = [[_ref_time(ax, x, w) for x, w in zip(r, s, strict=True)] for r, s in zip(xi, v, strict=True)]
    got = limits_array.min_time(ax, xi, v)
    assert got.shape == (2, 3)
    np.testing.assert_allclose(got, want, rtol=1e-12)


@pytest.mark.parametrize("ax", [_axis(-0.5, 2.0, -1.5), _axis(0.0, 1.0, -2.0, 0.25), _axis(0.8, 3.0, -2.5, 0.125, 4.0)],
                         ids=["frictionless", "friction", "friction-and-cap"])
@pytest.mark.parametrize("offset", [3e-18, -3e-18])
def test_the_low_part_decides_next_to_the_curve(ax, offset):
    """(xi + xi_lo) 3e-18 (relative) off the curve: T* moves like sqrt(offset) (~1e-9 relative), so a low part
    dropped anywhere is visible against the 50-digit reference; the moving-away state brakes first, then plans."""
    for v in (0.7, -0.45):
        xi, lo0 = _on_curve(ax, v)
        xi_lo = lo0 + offset * abs(xi)
        got = limits_array.min_time(ax, [xi, xi], [v, v], [xi_lo, xi_lo])
        np.testing.assert_allclose(got, _ref_time(ax, xi, v, xi_lo), rtol=1e-12)


COAST = 1.0 - 2.0**-20  # F: the first arc's acceleration A_pos - F = 2^-20, the final arc's ~ -2


@pytest.mark.parametrize(("a", "xi", "v"), [
    (0.0, -0.3, 0.5),  # coasting toward the target: the first arc's time from the position
    (-0.3, -0.3, 0.5),
    (0.4, -0.3, 0.5),
    (0.4, -1.0, 0.0),  # unstable, from rest: the velocity runs away from -A1/a; its time from the velocity
    (0.4, -0.2, 0.001),
    (1.5, -0.2, 0.001),
])
def test_one_state_whose_friction_nearly_cancels_the_input(a, xi, v):
    # the first arc's time from the invariant has an error ~eps*|A2*t2|/|A1| ~ 2^20 eps: recomputed, one state alone
    # as within an array
    ax = _axis(a, 1.0, -1.0, COAST)
    want = _ref_time(ax, xi, v)
    assert float(limits_array.min_time(ax, xi, v)) == pytest.approx(want, rel=2e-14)
    got = limits_array.min_time(ax, [xi, 0.5, xi], [v, 0.0, v])
    assert got[[0, 2]] == pytest.approx([want, want], rel=2e-14)


def test_only_the_target_at_rest_takes_no_time():
    # unit positions and velocities next to the rest-at-target test: each of them moves
    ax = _axis(-0.5, 2.0, -1.5, 0.25, 0.9)
    xi, v = [1.0, 0.0, 0.0, -1.0, 0.0], [0.0, 1.0, -0.5, 0.0, 0.0]
    want = [_ref_time(ax, x, w) for x, w in zip(xi, v, strict=True)]
    got = limits_array.min_time(ax, xi, v)
    assert got[4] == 0.0 and min(want[:4]) > 0.5
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_a_friction_of_one_without_a_cap_is_in_the_plan():
    # friction 1 m/s^2 exactly on an uncapped axis (no special value: the frictional branch, not the two-arc one)
    ax = _axis(-0.75, 3.0, -2.0, 1.0)
    xi, v = [-0.6, 0.4, 1.5], [0.3, 0.5, -0.8]
    want = [_ref_time(ax, x, w) for x, w in zip(xi, v, strict=True)]
    np.testing.assert_allclose(limits_array.min_time(ax, xi, v), want, rtol=1e-12)


def test_a_cap_at_the_first_inputs_terminal_velocity_is_never_reached():
    # a = -1, A_pos - F = 1: the accelerating arc approaches v = 1 only as t -> inf, and the cap is there (holding it
    # takes the whole upper bound); moving forward the plan is the uncapped one. Backward the first input's terminal
    # velocity is -2 and the cap binds: the 50-digit reference with the cap.
    capped, free = _axis(-1.0, 2.0, -3.0, 1.0, 1.0), _axis(-1.0, 2.0, -3.0, 1.0)
    xi, v = [-0.8, -2.5, -0.3], [0.2, 0.9, 0.0]
    want = [_ref_time(free, x, w) for x, w in zip(xi, v, strict=True)] + [_ref_time(capped, 3.0, 0.0)]
    np.testing.assert_allclose(limits_array.min_time(capped, [*xi, 3.0], [*v, 0.0]), want, rtol=1e-12)

