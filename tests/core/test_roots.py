"""Tests of tmc_mujoco.core.roots: safeguarded Newton and the bracketed Illinois/bisection method.

Oracles are independent of the finders: equations with known roots (``x^3 = c``: ``c^(1/3)``; ``cos x = x``: the
Dottie number to 40 digits; ``log x = c``: ``e^c``), and, for the array forms, the scalar forms elementwise.
"""

from __future__ import annotations

import math
import struct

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
