"""Tests of tmc_mujoco.core.roots written against the survivors of a mutation run (issue #17).

Each expected value is worked out by hand from the documented rules (the iterates of a few steps on polynomials with
small exact values, the bracket-width and step-size stopping rules at equality, the halving of Illinois) or is a
root known in closed form; the array forms are held to the same hand-worked values as the scalar forms.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from tmc_mujoco.core import roots
from tmc_mujoco.errors import InvalidParameter

CBRT2 = 1.2599210498948731647672106072782283505702514647015  # 2^(1/3)
DOTTIE = 0.7390851332151606416553120876738734040134117589007  # root of cos x = x
BELOW_ONE = 1.0 - 2.0**-53  # the float just below 1.0


def recorded(scalar_fun):
    """``(scalar form, array form, list of evaluated points)`` of one scalar function (one batch element)."""
    points = []

    def scalar(x):
        points.append(x)
        return scalar_fun(x)

    def array(x, idx):
        vals = [scalar(float(xi)) for xi in x]
        if vals and isinstance(vals[0], tuple):
            return np.array([v[0] for v in vals]), np.array([v[1] for v in vals])
        return np.array(vals)

    return scalar, array, points


def newton_both(scalar_fun, x, lo, hi, **kw):
    """The scalar and the array form on one element: ``[(result, evaluated points), ...]``."""
    out = []
    for form in ("scalar", "array"):
        scalar, array, points = recorded(scalar_fun)
        if form == "scalar":
            got = roots.newton_f(scalar, x, lo, hi, **kw)
        else:
            got = float(roots.newton(array, np.array([x]), np.array([lo]), np.array([hi]), **kw)[0])
        out.append((got, list(points)))
    return out


def illinois_both(scalar_fun, x_pos, f_pos, x_neg, f_neg, **kw):
    """The scalar and the array form on one element: ``[((x, converged), evaluated points), ...]``."""
    out = []
    for form in ("scalar", "array"):
        scalar, array, points = recorded(scalar_fun)
        if form == "scalar":
            got = roots.illinois_f(scalar, x_pos, f_pos, x_neg, f_neg, **kw)
        else:
            x, ok = roots.illinois(array, np.array([x_pos]), np.array([f_pos]), np.array([x_neg]),
                                   np.array([f_neg]), **kw)
            assert x.dtype == np.float64 and ok.dtype == np.bool_
            got = (float(x[0]), bool(ok[0]))
        out.append((got, list(points)))
    return out


def never(x):
    pytest.fail(f"evaluated at {x!r}")


# --- Newton ------------------------------------------------------------------------------------------------------


def test_newton_expansion_of_an_unbounded_bracket_is_2x_plus_1():
    """A flat stretch (zero slope, value -1) below 4, then x - 5: no Newton point until x >= 4, so the iterates are
    the expansion points 2*lo + 1 from 0 (1, 3, 7); at 7 the value 2 gives the Newton point 5, the root."""

    def fun(x):
        return (-1.0, 0.0) if x < 4.0 else (x - 5.0, 1.0)

    for got, points in newton_both(fun, 0.0, 0.0, math.inf):
        assert points == [0.0, 1.0, 3.0, 7.0, 5.0]
        assert got == 5.0


def test_newton_final_small_step_at_equality():
    """x^2 = 2 from 2 with rtol 1/4: the step f/df = 2/4 = 1/2 equals rtol*|x|, so it is taken and ends the
    iteration at 1.5 after one evaluation."""
    for got, points in newton_both(lambda x: (x * x - 2.0, 2.0 * x), 2.0, 0.0, math.inf, rtol=0.25,
                                   final_small_step=True):
        assert points == [2.0]
        assert got == 1.5


def test_newton_step_rule_at_equality():
    """x^2 = 3 from 3 with rtol 1/2: the step 6/6 = 1 to x = 2 moves by exactly rtol*|2|: converged at 2."""
    for got, points in newton_both(lambda x: (x * x - 3.0, 2.0 * x), 3.0, 0.0, math.inf, rtol=0.5):
        assert points == [3.0]
        assert got == 2.0


def test_newton_bracket_rule_at_equality():
    """x^2 = 1 from 2 on [1, 2] with rtol 1/2: the step 3/4 to 1.25 is too long for the step rule (0.75 > 0.625)
    but the bracket [1, 2] is exactly rtol*hi wide: converged at 1.25."""
    for got, points in newton_both(lambda x: (x * x - 1.0, 2.0 * x), 2.0, 1.0, 2.0, rtol=0.5):
        assert points == [2.0]
        assert got == 1.25


@pytest.mark.parametrize("inclusive", [False, True])
def test_newton_point_outside_the_bracket_is_replaced_by_bisection(inclusive):
    """x^3 = 2 from 0.1 on [0, 2]: the Newton point 0.1 + 1.999/0.03 = 66.7 lies outside, so the next iterate is
    the midpoint of [0.1, 2]; no iterate ever leaves the bracket."""
    for got, points in newton_both(lambda x: (x * x * x - 2.0, 3.0 * x * x), 0.1, 0.0, 2.0, inclusive=inclusive):
        assert points[1] == 0.5 * (0.1 + 2.0)
        assert all(0.0 <= p <= 2.0 for p in points)
        assert abs(got - CBRT2) <= 2 * math.ulp(CBRT2)


def test_newton_stop_rule_gets_the_bracket():
    """The custom rule is called with the current bracket: it holds the root (x = cos x) at every call."""
    seen = []

    def stop(x, new, lo, hi):
        seen.append((lo, hi))
        return abs(new - x) <= 1e-12

    def stop_array(x, new, lo, hi):
        seen.append((float(lo[0]), float(hi[0])))
        return np.abs(new - x) <= 1e-12

    fun = lambda x: (x - math.cos(x), 1.0 + math.sin(x))  # noqa: E731
    for stop_rule in (stop, stop_array):
        seen.clear()
        if stop_rule is stop:
            got = roots.newton_f(fun, 0.0, -1.0, 2.0, stop=stop_rule)
        else:
            _, array, _ = recorded(fun)
            got = roots.newton(array, np.zeros(1), -np.ones(1), np.full(1, 2.0), stop=stop_rule)[0]
        assert abs(got - DOTTIE) <= 2e-16
        assert len(seen) >= 3
        assert all(lo <= DOTTIE <= hi for lo, hi in seen)
        assert seen[0] == (0.0, 2.0)  # f(0) = -1 < 0 moved the lower end to 0


def test_newton_array_evaluates_floats_from_integer_starts():
    dtypes = []

    def fun(x, idx):
        dtypes.append(x.dtype)
        return x * x * x - 2.0, 3.0 * x * x

    got = roots.newton(fun, [1, 2], [0, 0], [2, 2])
    assert set(dtypes) == {np.dtype(np.float64)}
    assert got.dtype == np.float64
    np.testing.assert_allclose(got, CBRT2, rtol=4 * roots.EPS)


def test_newton_array_zero_slopes_raise_no_floating_point_warnings():
    """A zero slope (f/0) and a zero value with a zero slope (0/0) are no Newton point, silently."""

    def fun(x, idx):
        f = np.where(idx == 0, x - 1.0, -1.0)  # element 0: root at its start 1; element 1: flat at -1 below 3
        f = np.where((idx == 1) & (x >= 3.0), x - 4.0, f)
        df = np.where((idx == 1) & (x >= 3.0), 1.0, 0.0)
        return f, df

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = roots.newton(fun, np.array([1.0, 0.0]), np.zeros(2), np.full(2, np.inf))
    np.testing.assert_array_equal(got, [1.0, 4.0])


# --- Illinois / bisection ------------------------------------------------------------------------------------------


def test_illinois_latest_end_halves_on_the_first_step():
    """4 - x^2 between 0 (+4) and 4 (-12): the first secant point is 4 - 48/16 = 1 (+3). Called with latest="pos",
    the positive end is replaced twice in a row, so f_neg is halved to -6 and the next secant point is
    4 - 6*3/9 = 2, the root; without it (latest=None) it is 4 - 12*3/15 = 1.6."""
    g = lambda x: 4.0 - x * x  # noqa: E731  decreasing: the positive end is the left one
    for got, points in illinois_both(g, 0.0, 4.0, 4.0, -12.0, latest="pos"):
        assert points == [1.0, 2.0] and got == (2.0, True)
    for got, points in illinois_both(g, 0.0, 4.0, 4.0, -12.0, max_iter=2):
        assert points[0] == 1.0 and points[1] == pytest.approx(1.6, rel=1e-15)
        assert got[1] is False
    # The mirror: x^2 - 4 between 4 (+12) and 0 (-4), latest="neg": 1 (-3), f_pos halved to 6, then 2.
    for got, points in illinois_both(lambda x: x * x - 4.0, 4.0, 12.0, 0.0, -4.0, latest="neg"):
        assert points == [1.0, 2.0] and got == (2.0, True)


# Linear interpolation between (1, 0.2) and (0, -0.1): 1/3, rounded differently by the two ways to write it.
FROM_NEG = 0.0 - (-0.1) * (0.0 - 1.0) / (-0.1 - 0.2)
FROM_POS = 1.0 - 0.2 * (1.0 - 0.0) / (0.2 - (-0.1))


@pytest.mark.parametrize(
    ("kw", "expected"),
    [({}, FROM_NEG), ({"latest": "pos"}, FROM_NEG), ({"secant_from": "latest", "latest": "pos"}, FROM_POS),
     ({"secant_from": "latest", "latest": "neg"}, FROM_NEG), ({"secant_from": "latest"}, FROM_NEG)],
)
def test_illinois_secant_is_written_from_the_documented_end(kw, expected):
    assert FROM_NEG != FROM_POS and abs(FROM_NEG - 1 / 3) <= 2 * math.ulp(1 / 3)
    for got, points in illinois_both(lambda x: 0.3 * x - 0.1, 1.0, 0.2, 0.0, -0.1, max_iter=1, **kw):
        assert points == [expected]
        assert got[0] == expected


def test_illinois_width_rules_at_equality_need_no_evaluation():
    # Bracket [1, 1.5] exactly xtol = 0.5 wide: bisection returns its midpoint.
    for got, _ in illinois_both(never, 1.0, 1.0, 1.5, -1.0, xtol=0.5, bisect=True):
        assert got == (1.25, True)
    # Bracket [1, 2]: exactly rtol * max(|1|, |2|) = 1 wide (the larger end counts; xtol = 0.3 is smaller).
    for got, _ in illinois_both(never, 1.0, 1.0, 2.0, -1.0, xtol=0.3, rtol=0.5):
        assert got == (2.0, True)  # no end evaluated yet: the negative end
    for got, _ in illinois_both(never, 1.0, 1.0, 2.0, -1.0, xtol=0.3, rtol=0.5, latest="pos"):
        assert got == (1.0, True)


def test_illinois_one_ulp_bracket_ends_on_the_end():
    """[1 - 2^-53, 1]: every new point rounds onto an end (the midpoint ties to even: 1.0), which ends the
    iteration without an evaluation, converged, even with zero tolerances."""
    for got, _ in illinois_both(never, 1.0, 1.0, BELOW_ONE, -1.0, bisect=True):
        assert got == (1.0, True)
    for got, _ in illinois_both(never, 1.0, 1.0, BELOW_ONE, -1.0):
        assert got == (BELOW_ONE, True)  # the end evaluated last: neither, so the negative end
    for got, _ in illinois_both(never, 1.0, 1.0, BELOW_ONE, -1.0, latest="pos"):
        assert got == (1.0, True)


@pytest.mark.parametrize("inclusive", [False, True])
def test_illinois_overflowing_secant_is_replaced_by_the_midpoint(inclusive):
    """(x - 1) / 2^1000 on [-2^1023, 2^1023] (values -+2^23): the width overflows to inf and so does the secant
    point, so the midpoint 0 is evaluated (-2^-1000); from there the secant point is 0 + 2^23/2^23 = 1, the root.
    No floating-point warning on the way."""
    big = 2.0**1023
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for got, points in illinois_both(lambda x: (x - 1.0) * 2.0**-1000, big, 2.0**23, -big, -(2.0**23),
                                         inclusive=inclusive):
            assert points == [0.0, 1.0] and got == (1.0, True)


def test_illinois_infinite_end_raises_no_floating_point_warnings():
    f = lambda x: math.inf if x < 0.5 else 1.0 - x  # noqa: E731
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for got, _ in illinois_both(f, 0.0, math.inf, 2.0, -1.0, xtol=4 * roots.EPS):
            assert got[1] and abs(got[0] - 1.0) <= 4 * roots.EPS


def test_illinois_bracket_check_bounds():
    f = lambda x: x - 1.0  # noqa: E731
    # f_neg = 0 is a valid negative end (the root itself: the secant point lands on it and is replaced by the
    # midpoint, strictly inside; the iteration then closes in on 1 from above).
    for got, _ in illinois_both(f, 2.0, 1.0, 1.0, 0.0):
        assert got[1] and 1.0 <= got[0] <= 1.0 + 2 * roots.EPS
    for f_pos, f_neg in ((0.0, -1.0), (1.0, 0.5)):
        with pytest.raises(InvalidParameter) as err:
            roots.illinois_f(f, 2.0, f_pos, 1.0, f_neg)
        assert str(err.value) == (f"a bracketed root needs f(x_pos) > 0 >= f(x_neg), got f(x_pos) = {f_pos!r} and "
                                  f"f(x_neg) = {f_neg!r}")
        with pytest.raises(InvalidParameter, match=r"at element 1$"):
            roots.illinois(lambda x, i: x - 1.0, np.full(2, 2.0), np.array([1.0, f_pos]), np.ones(2),
                           np.array([-1.0, f_neg]))


def test_illinois_default_budget_is_100_evaluations():
    """Bisection of [0, 1e300] for x - 1 needs ~1050 halvings: the default budget ends it after 100."""
    for got, points in illinois_both(lambda x: x - 1.0, 1e300, 1e300 - 1.0, 0.0, -1.0, bisect=True):
        assert len(points) == 100 and got[1] is False
        assert got[0] == 1e300 * 2.0**-101  # the midpoint of the last bracket [0, 1e300 / 2^100]


def test_illinois_array_defaults_are_exact_tolerances():
    """Zero xtol and rtol by default: x^3 = 2 to an ulp-wide bracket."""
    x, ok = roots.illinois(lambda x, idx: x * x * x - 2.0, np.array([2.0]), np.array([6.0]), np.zeros(1),
                           np.array([-2.0]))
    assert ok[0] and abs(x[0] - CBRT2) <= 2 * math.ulp(CBRT2)


def test_illinois_array_integer_inputs():
    """Ends and values given as ints are floats inside: no truncation of the new ends or their values (a value
    truncated to 0 would turn Illinois into bisection: ~50 steps). x^3 = 2 from (2, 6) and (1, -1), and 2 - x^3
    from (1, 1) and (2, -6)."""
    calls = []

    def fun(x, idx):
        calls.append(idx.size)
        return np.where(idx == 0, x * x * x - 2.0, 2.0 - x * x * x)

    x, ok = roots.illinois(fun, [2, 1], [6, 1], [1, 2], [-1, -6], rtol=4 * roots.EPS)
    assert x.dtype == np.float64 and ok.dtype == np.bool_
    assert ok.all() and np.all(np.abs(x - CBRT2) <= 4 * math.ulp(CBRT2))
    assert len(calls) <= 15


def test_illinois_array_every_element_at_a_root():
    """1 - x between 0 and 2: the first secant point is the root, for every element: the loop ends there."""
    x, ok = roots.illinois(lambda x, idx: 1.0 - x, np.zeros(3), np.ones(3), np.full(3, 2.0), -np.ones(3))
    np.testing.assert_array_equal(x, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(ok, [True, True, True])


def test_illinois_array_budget_ends_some_elements_only():
    """Element 0 (x - 1 on [0, 2]) is at its root after one step; element 1 (x^3 - 2 from 2 (+6) and 0 (-2)) is
    not after two: 0 + 4/8 = 0.5 (-1.875), then 0.5 + 1.875*1.5/7.875 = 6/7 (still negative), its result."""

    def fun(x, idx):
        return np.where(idx == 0, x - 1.0, x * x * x - 2.0)

    x, ok = roots.illinois(fun, np.full(2, 2.0), np.array([1.0, 6.0]), np.zeros(2), np.array([-1.0, -2.0]),
                           max_iter=2)
    np.testing.assert_array_equal(ok, [True, False])
    assert x[0] == 1.0
    assert x[1] == pytest.approx(6.0 / 7.0, rel=4 * roots.EPS)


def test_illinois_inclusive_with_an_infinite_end_bisects_first():
    """As test_roots.py's infinite-end case, with inclusive=True: +inf at x_pos makes the secant point x_neg itself."""
    f = lambda x: math.inf if x < 0.5 else 1.0 - x  # noqa: E731
    x, ok = roots.illinois_f(f, 0.0, math.inf, 2.0, -1.0, xtol=4 * roots.EPS, inclusive=True)
    assert ok and abs(x - 1.0) <= 4 * roots.EPS


def test_illinois_array_inclusive_with_an_infinite_end_bisects_first():
    """The array form likewise: the root 1.0 of 1 - x, with +inf below 0.5, from the ends 0 and 2."""
    def fun(x, idx):
        return np.where(x < 0.5, np.inf, 1.0 - x)

    x, ok = roots.illinois(fun, np.zeros(3), np.full(3, np.inf), np.full(3, 2.0), np.full(3, -1.0),
                           xtol=4 * roots.EPS, inclusive=True)
    assert ok.all() and np.all(np.abs(x - 1.0) <= 4 * roots.EPS)
