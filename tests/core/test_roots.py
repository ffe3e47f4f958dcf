"""Tests of tmc_mujoco.core.roots: safeguarded Newton and the bracketed Illinois/bisection method.

Oracles are independent of the finders: equations with known roots (``x^3 = c``: ``c^(1/3)``; ``cos x = x``: the
Dottie number to 40 digits; ``log x = c``: ``e^c``), and, for the array forms, the scalar forms elementwise.

The tests below the mutation-run mark were written against that run's survivors (issue #17).

Each expected value is worked out by hand from the documented rules (the iterates of a few steps on polynomials with
small exact values, the bracket-width and step-size stopping rules at equality, the halving of Illinois) or is a
root known in closed form; the array forms are held to the same hand-worked values as the scalar forms.
"""
from __future__ import annotations

import math
import struct
import warnings

import numpy as np
import pytest

from tmc_mujoco.core import roots
from tmc_mujoco.errors import InvalidParameter

CBRT2 = 1.2599210498948731647672106072782283505702514647015  # 2^(1/3)
DOTTIE = 0.7390851332151606416553120876738734040134117589007  # root of cos x = x


def _ulps(x: float, ref: float) -> float:
    return abs(x - ref) / math.ulp(ref)


def _same_bits(x: np.ndarray, y: np.ndarray) -> bool:
    x, y = np.asarray(x, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
    pairs = zip(x.tolist(), y.tolist(), strict=True)
    return x.size == y.size and all(struct.pack("d", p) == struct.pack("d", q) or p != p and q != q for p, q in pairs)


def cube(c):
    return lambda x: (x * x * x - c, 3.0 * x * x)


def dottie(x):
    return x - math.cos(x), 1.0 + math.sin(x)


# --- Newton, scalar ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("final_small_step", [False, True])
@pytest.mark.parametrize("inclusive", [False, True])
def test_newton_known_roots(final_small_step, inclusive):
    kw = {"final_small_step": final_small_step, "inclusive": inclusive}
    assert _ulps(roots.newton_f(cube(2.0), 1.0, 0.0, math.inf, **kw), CBRT2) <= 1
    assert _ulps(roots.newton_f(dottie, 0.0, 0.0, 1.0, **kw), DOTTIE) <= 1
    # Far start with an unbounded bracket: the expansion 2x+1 is not needed, Newton overshoots downward first.
    assert _ulps(roots.newton_f(cube(2.0), 50.0, 0.0, math.inf, **kw), CBRT2) <= 1


def test_newton_expands_an_unbounded_bracket():
    """log(x) = 30 from x = 1 on [1, inf): the first Newton steps stay in the bracket only by expansion."""
    x = roots.newton_f(lambda x: (math.log(x) - 30.0, 1.0 / x), 1.0, 1.0, math.inf)
    assert x == pytest.approx(math.exp(30.0), rel=8 * roots.EPS)  # the step rule: a few ulps


def test_newton_decreasing_function_by_negation():
    # cos x - x is decreasing: Newton on its negation, same root.
    x = roots.newton_f(lambda x: (-(math.cos(x) - x), -(-math.sin(x) - 1.0)), 0.5, 0.0, 1.0)
    assert _ulps(x, DOTTIE) <= 1


def test_newton_zero_or_non_finite_slope_falls_back_to_bisection():
    """A zero, nan or infinite slope gives no Newton point: bisection still converges."""
    for bad in (0.0, math.nan, math.inf):
        x = roots.newton_f(lambda x, bad=bad: (x * x * x - 2.0, bad), 1.0, 0.0, 2.0)
        assert _ulps(x, CBRT2) <= 4


def test_newton_non_finite_values():
    """inf above the root and nan count as 'at or above the root'; -inf as below it."""

    def fun(x):
        if x > 3.0:
            return math.inf, math.inf
        if x < -1.0:
            return -math.inf, math.inf
        return x - 1.0, 1.0

    for start in (10.0, -5.0, 2.0):
        assert roots.newton_f(fun, start, -10.0, 20.0) == 1.0
    x = roots.newton_f(lambda x: ((math.nan, 1.0) if x > 1.5 else (x - 1.0, 1.0)), 5.0, 0.0, math.inf)
    assert x == 1.0


def test_newton_exact_zero_is_returned():
    assert roots.newton_f(lambda x: (x - 0.25, 1.0), 0.25, 0.0, 1.0) == 0.25


def test_newton_without_a_root_ends_at_the_bracket_end():
    """No sign change in [lo, hi]: the iterates go to the end where the function is closest to 0, and stop."""
    x = roots.newton_f(lambda x: (math.exp(x), math.exp(x)), 1.0, 0.0, 2.0)
    assert 0.0 <= x <= 1e-15
    x = roots.newton_f(lambda x: (x - 5.0, 1.0), 0.5, 0.0, 2.0)
    assert 2.0 - 8 * roots.EPS <= x <= 2.0  # stopped by the bracket width, 4 eps of hi


def test_newton_custom_stop_rule():
    calls = []

    def fun(x):
        calls.append(x)
        return cube(2.0)(x)

    x = roots.newton_f(fun, 1.0, 0.0, math.inf, stop=lambda x, new, lo, hi: abs(new - x) <= 1e-3)
    assert abs(x - CBRT2) < 1e-5
    assert len(calls) < 6


def test_newton_max_iter():
    calls = []

    def fun(x):
        calls.append(x)
        return cube(2.0)(x)

    roots.newton_f(fun, 100.0, 0.0, math.inf, max_iter=3)
    assert len(calls) == 3


# --- Newton, array = scalar ----------------------------------------------------------------------------------------


def _array_fun(scalar_fun_of_c, cs):
    """An array function ``fun(x, idx)`` made of the scalar ones, so both forms see the same values."""

    def fun(x, idx):
        pairs = [scalar_fun_of_c(cs[i])(float(xi)) for xi, i in zip(x, idx, strict=True)]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])

    return fun


@pytest.mark.parametrize(
    "kw",
    [{}, {"final_small_step": True}, {"inclusive": True},
     {"stop": "custom"}, {"max_iter": 4}],
)
def test_newton_array_equals_scalar_elementwise(kw):
    rng = np.random.default_rng(1)
    cs = np.concatenate([10.0 ** rng.uniform(-6, 6, 60), [0.0, 1.0, 8.0]])
    x0 = np.concatenate([10.0 ** rng.uniform(-2, 2, 60), [1.0, 1.0, 3.0]])
    lo = np.zeros_like(cs)
    hi = np.where(rng.random(cs.size) < 0.5, np.inf, 1e12)
    kw = dict(kw)
    if kw.get("stop") == "custom":
        kw["stop"] = lambda x, new, lo, hi: abs(new - x) <= 1e-9 * max(1.0, x)
        kw_array = dict(kw, stop=lambda x, new, lo, hi: np.abs(new - x) <= 1e-9 * np.maximum(1.0, x))
    else:
        kw_array = kw

    def fc(c):
        # A slope of zero at x = 0 and inf beyond 1e10 exercise the fallbacks.
        return lambda x: (x * x * x - c, (3.0 * x * x if x < 1e10 else math.inf))

    got = roots.newton(_array_fun(fc, cs), x0, lo, hi, **kw_array)
    want = [roots.newton_f(fc(c), x, a, b, **kw) for c, x, a, b in zip(cs, x0, lo, hi, strict=True)]
    assert _same_bits(got, want)
    if not kw:  # the default rule is ulp-accurate (the others stop early on purpose)
        finite = cs > 0
        assert np.allclose(got[finite], np.cbrt(cs[finite]), rtol=8 * roots.EPS, atol=0.0)


def test_newton_array_nan_values_like_scalar():
    cs = np.array([1.0, 2.0, 3.0])

    def fc(c):
        return lambda x: ((math.nan, 1.0) if x > 2.0 * c else (x - c, 1.0))

    got = roots.newton(_array_fun(fc, cs), np.array([10.0, 10.0, 1.0]), np.zeros(3), np.full(3, np.inf))
    want = [roots.newton_f(fc(c), x, 0.0, math.inf) for c, x in zip(cs, [10.0, 10.0, 1.0], strict=True)]
    assert _same_bits(got, want)
    np.testing.assert_array_equal(got, cs)


def test_newton_array_does_not_modify_inputs():
    x, lo, hi = np.array([1.0, 2.0]), np.zeros(2), np.full(2, np.inf)
    roots.newton(lambda x, idx: (x * x * x - 2.0, 3.0 * x * x), x, lo, hi)
    np.testing.assert_array_equal(x, [1.0, 2.0])
    np.testing.assert_array_equal(hi, [np.inf, np.inf])


# --- bracketed, scalar -----------------------------------------------------------------------------------------


ILLINOIS_VARIANTS = [
    {},
    {"secant_from": "latest", "latest": "pos", "inclusive": True},
    {"secant_from": "latest", "latest": "neg"},
    {"bisect": True},
    {"ftol": 1e-300},
]


@pytest.mark.parametrize("kw", ILLINOIS_VARIANTS)
def test_illinois_known_roots(kw):
    f = lambda x: x * x * x - 2.0  # noqa: E731
    x, ok = roots.illinois_f(f, 2.0, f(2.0), 0.0, f(0.0), rtol=4 * roots.EPS, max_iter=200, **kw)
    assert ok and _ulps(x, CBRT2) <= 4
    g = lambda x: math.cos(x) - x  # noqa: E731  decreasing: the positive end is the left one
    x, ok = roots.illinois_f(g, 0.0, g(0.0), 1.0, g(1.0), rtol=4 * roots.EPS, max_iter=200, **kw)
    assert ok and _ulps(x, DOTTIE) <= 4


def test_illinois_is_superlinear_and_bisection_is_not():
    calls = {"illinois": 0, "bisect": 0}

    def counted(key):
        def f(x):
            calls[key] += 1
            return x * x * x - 2.0

        return f

    roots.illinois_f(counted("illinois"), 2.0, 6.0, 0.0, -2.0, rtol=4 * roots.EPS)
    roots.illinois_f(counted("bisect"), 2.0, 6.0, 0.0, -2.0, rtol=4 * roots.EPS, bisect=True)
    assert calls["illinois"] < 15
    assert 45 <= calls["bisect"] <= 60


def test_illinois_infinite_end_bisects_first():
    """An end with value +inf (e.g. an infeasible parameter) is approached by bisection, then Illinois."""
    f = lambda x: math.inf if x < 0.5 else 1.0 - x  # noqa: E731
    x, ok = roots.illinois_f(f, 0.0, math.inf, 2.0, -1.0, xtol=4 * roots.EPS)
    assert ok and abs(x - 1.0) <= 4 * roots.EPS


def test_illinois_rejects_a_bracket_that_does_not_bracket():
    expected = r"f\(x_pos\) > 0 >= f\(x_neg\), got f\(x_pos\) = 1.0 and f\(x_neg\) = 2.0"
    with pytest.raises(InvalidParameter, match=expected):
        roots.illinois_f(lambda x: x, 0.0, 1.0, 1.0, 2.0)
    with pytest.raises(InvalidParameter, match="got f\\(x_pos\\) = nan"):
        roots.illinois_f(lambda x: x, 0.0, math.nan, 1.0, -1.0)
    with pytest.raises(InvalidParameter, match="at element 1"):
        roots.illinois(lambda x, i: x, np.zeros(2), np.array([1.0, -1.0]), np.ones(2), np.array([-1.0, -2.0]))


def test_illinois_nan_values_count_as_negative():
    f = lambda x: math.nan if x > 1.5 else 1.0 - x  # noqa: E731  nan right of 1.5: treated like the negative side
    x, ok = roots.illinois_f(f, 0.0, 1.0, 3.0, math.nan, xtol=1e-12)
    assert ok and 1.0 - 1e-12 <= x <= 1.5


def test_illinois_reports_non_convergence():
    x, ok = roots.illinois_f(lambda x: x * x * x - 2.0, 2.0, 6.0, 0.0, -2.0, bisect=True, max_iter=5)
    assert not ok and 0.0 < x < 2.0


def test_illinois_exact_zero_and_narrow_bracket():
    x, ok = roots.illinois_f(lambda x: 1.0 - x, 0.0, 1.0, 2.0, -1.0)
    assert ok and x == 1.0  # the first secant point is the root
    # A bracket already within the tolerance: no evaluation, the end evaluated last (Illinois) or the midpoint.
    never = lambda x: pytest.fail("evaluated")  # noqa: E731
    assert roots.illinois_f(never, 1.0, 1.0, 1.0 + 1e-17, -1.0, xtol=1e-16) == (1.0, True)
    assert roots.illinois_f(never, 1.0, 1.0, 1.5, -1.0, xtol=1.0, bisect=True) == (1.25, True)


# --- bracketed, array = scalar -------------------------------------------------------------------------------------


@pytest.mark.parametrize("kw", ILLINOIS_VARIANTS + [{"bisect": True, "max_iter": 7}, {"max_iter": 3}])
def test_illinois_array_equals_scalar_elementwise(kw):
    rng = np.random.default_rng(2)
    cs = np.concatenate([10.0 ** rng.uniform(-6, 6, 50), [1.0, 8.0]])
    ends = np.cbrt(cs) * rng.uniform(1.01, 50.0, cs.size)

    def fc(c):
        return lambda x: (x * x * x - c if x >= 0.0 else math.inf)

    x_pos = ends
    x_neg = np.where(rng.random(cs.size) < 0.5, 0.0, np.cbrt(cs) * rng.uniform(0.0, 0.99, cs.size))
    f_pos = np.array([fc(c)(x) for c, x in zip(cs, x_pos, strict=True)])
    f_neg = np.array([fc(c)(x) for c, x in zip(cs, x_neg, strict=True)])

    def fun(x, idx):
        return np.array([fc(cs[i])(float(xi)) for xi, i in zip(x, idx, strict=True)])

    common = {"xtol": 1e-300, "rtol": 4 * roots.EPS}
    got, ok = roots.illinois(fun, x_pos, f_pos, x_neg, f_neg, **common, **kw)
    want = [roots.illinois_f(fc(c), p, fp, n, fn, **common, **kw) for c, p, fp, n, fn in
            zip(cs, x_pos, f_pos, x_neg, f_neg, strict=True)]
    assert _same_bits(got, [w[0] for w in want])
    np.testing.assert_array_equal(ok, [w[1] for w in want])
    if "max_iter" not in kw:
        assert np.allclose(got, np.cbrt(cs), rtol=1e-14)


# --- the survivors of a mutation run (issue #17) ----------------------------------------------------------------------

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
