"""Tests of tmc_mujoco.core.arcs against independent references.

References (none taken from the code under test):
* exact rational Taylor series (``fractions.Fraction``, 60 terms) at small arguments;
* the direct closed forms evaluated in 60-digit ``decimal`` arithmetic at moderate arguments;
* scipy ``solve_ivp`` (DOP853, rtol 1e-12) for the arcs themselves.

The tests below the mutation-run mark were written against that run's survivors (issue #17).

References, none taken from the code under test: exact rational arithmetic (``fractions``) for the error-free
transformations, the double-double operations and the Taylor series; 60-digit ``decimal`` for exp, log1p, the
switching curve (``tests/decimal_ref.py``) and the explicit solution of the ODE; hand-solved closed forms.
"""
from __future__ import annotations

import decimal
import math
import random
import warnings
from decimal import Decimal, localcontext
from fractions import Fraction
from math import factorial

import numpy as np
import pytest
from decimal_ref import ARC_CASES as BASE_ARC_CASES
from decimal_ref import D, exact_series
from decimal_ref import _arc as decimal_arc
from decimal_ref import curve as decimal_curve
from scipy.integrate import solve_ivp

from tmc_mujoco.core import arcs

EPS = np.finfo(float).eps
_CTX = decimal.Context(prec=60, Emax=decimal.MAX_EMAX, Emin=decimal.MIN_EMIN)
_N_SERIES = 60


# --- independent references ------------------------------------------------------------------------------------
def _series(coef, z: float) -> float:
    """sum_k coef(k) z^k in exact rational arithmetic, rounded once."""
    return exact_series(coef, z, _N_SERIES)


SERIES = {
    "phi1": lambda z: _series(lambda k: Fraction(1, factorial(k + 1)), z),
    "phi2": lambda z: _series(lambda k: Fraction(1, factorial(k + 2)), z),
    "psi": lambda w: _series(lambda k: Fraction((-1) ** k, k + 2), w),
    "log1p_ratio": lambda w: _series(lambda k: Fraction((-1) ** k, k + 1), w),
}


def _direct(name: str, x: float) -> float:
    with decimal.localcontext(_CTX):
        z = Decimal(x)  # exact
        if name == "phi1":
            out = (z.exp() - 1) / z
        elif name == "phi2":
            out = (z.exp() - 1 - z) / (z * z)
        elif name == "psi":
            out = (z - (1 + z).ln()) / (z * z)
        else:
            out = (1 + z).ln() / z
        return float(out)


FUNCS = {"phi1": arcs.phi1, "phi2": arcs.phi2, "psi": arcs.psi, "log1p_ratio": arcs.log1p_ratio}
# the scalar (math-module) twins used on the per-tick path, if present: same references, same tolerances
SCALAR = {name: getattr(arcs, name + "_f") for name in FUNCS if hasattr(arcs, name + "_f")}
# Worst relative error allowed: phi1 and log1p_ratio are a quotient of two correctly rounded-ish values; phi2 and
# psi cancel (w - log1p(w) ~ w^2/2), which costs ~ eps/|w| just above the series cutoff (0.05): ~ 1e-14.
TOL = {"phi1": 2 * EPS, "phi2": 32 * EPS, "psi": 32 * EPS, "log1p_ratio": 2 * EPS}


def _rel(got, ref):
    return abs(got - ref) / abs(ref)


SMALL = np.concatenate(
    [
        np.array([5e-324, 1e-300, 1e-200, 1e-20, 1e-16, 1e-12, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2]),
        np.linspace(0.01, 0.1, 19),
        np.nextafter(0.05, [0.0, 1.0]),  # both sides of the module's series cutoff
    ]
)
SMALL = np.concatenate([SMALL, -SMALL])


@pytest.mark.parametrize("name", list(FUNCS))
def test_small_arguments_match_exact_series(name):
    worst = 0.0
    for z in SMALL:
        ref = SERIES[name](float(z))
        got = float(FUNCS[name](z))
        worst = max(worst, _rel(got, ref))
    assert worst <= TOL[name], f"{name}: worst rel err {worst:.3e} at small args"


MODERATE = np.concatenate(
    [
        np.geomspace(1e-3, 0.2, 15),
        np.geomspace(0.2, 30.0, 25),
        np.array([0.049, 0.0501, 0.051, 1.0, 2.0, 5.0, 10.0]),
    ]
)


@pytest.mark.parametrize("name", list(FUNCS))
def test_moderate_arguments_match_decimal_closed_form(name):
    zs = list(MODERATE) + list(-MODERATE)
    if name in ("phi1", "phi2"):
        zs += [100.0, 300.0, 700.0, -100.0, -700.0]
    else:  # log-type: domain w > -1
        zs = [z for z in zs if z > -1.0] + [-0.9, -0.99, -0.999999, -1.0 + 2**-40, 1e3, 1e6, 1e12]
    worst = 0.0
    where = None
    for z in zs:
        ref = _direct(name, float(z))
        got = float(FUNCS[name](z))
        e = _rel(got, ref)
        if e > worst:
            worst, where = e, z
    assert worst <= TOL[name], f"{name}: worst rel err {worst:.3e} at z={where!r}"


@pytest.mark.parametrize("name", list(SCALAR))
def test_scalar_twins_match_references(name):
    f = SCALAR[name]
    zs = [float(z) for z in SMALL] + [float(z) for z in MODERATE] + [float(-z) for z in MODERATE if name[0] == "p"]
    if name in ("psi", "log1p_ratio"):
        zs = [z for z in zs if z > -1.0] + [-0.9, -0.999999]
    worst = 0.0
    for z in zs:
        ref = SERIES[name](z) if abs(z) <= 0.1 else _direct(name, z)
        err = _rel(f(z), ref)
        assert not math.isnan(err), f"{name}_f({z!r}) is nan"  # max() would skip it
        worst = max(worst, err)
    assert worst <= TOL[name], f"{name}_f: worst rel err {worst:.3e}"
    assert f(0.0) == float(FUNCS[name](0.0))


def test_series_and_direct_references_agree():
    """The two references cross-check each other where both are accurate (guards the references themselves)."""
    for name in FUNCS:
        for z in (0.003, 0.02, 0.07, -0.004, -0.06):
            assert _rel(SERIES[name](z), _direct(name, z)) < 1e-15


@pytest.mark.parametrize("name", list(FUNCS))
def test_values_and_continuity_at_zero(name):
    f = FUNCS[name]
    at0 = {"phi1": 1.0, "phi2": 0.5, "psi": 0.5, "log1p_ratio": 1.0}[name]
    assert float(f(0.0)) == at0
    assert float(f(-0.0)) == at0
    # first derivative at 0 from the series: phi1' = 1/2, phi2' = 1/6, psi' = -1/3, log1p_ratio' = -1/2
    d0 = {"phi1": 0.5, "phi2": 1.0 / 6.0, "psi": -1.0 / 3.0, "log1p_ratio": -0.5}[name]
    for h in (5e-324, 1e-300, 1e-15, 1e-10, 1e-7):
        for z in (h, -h):
            got = float(f(z))
            assert np.isfinite(got)
            assert abs(got - at0 - d0 * z) <= 4 * EPS * at0 + abs(z) ** 2, (name, z, got)


@pytest.mark.parametrize("name", list(FUNCS))
def test_vectorized_equals_scalar_and_keeps_shape(name):
    f = FUNCS[name]
    z = np.array([[-0.5, -1e-9, 0.0], [1e-9, 0.04, 3.0]])
    out = f(z)
    assert out.shape == z.shape
    for idx in np.ndindex(z.shape):
        assert out[idx] == float(f(z[idx]))


def test_psi_domain_edges():
    assert float(arcs.psi(-1.0)) == np.inf
    with np.errstate(invalid="ignore"):
        assert np.isnan(float(arcs.psi(-1.5)))
    assert np.isnan(float(arcs.phi1(np.nan)))
    assert np.isnan(float(arcs.phi2(np.nan)))


# --- arcs against numerical integration -------------------------------------------------------------------------
def _integrate(a, acc, x1, x2, t):
    sol = solve_ivp(
        lambda _t, y: [y[1], a * y[1] + acc],
        (0.0, t),
        [x1, x2],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
    )
    assert sol.success
    return sol.y[:, -1]


ARC_CASES = [*BASE_ARC_CASES, (-1e-5, -2.0, 0.0, 3.0, 5.0), (-4.0, 2.0, 0.0, 0.0, -0.4)]


@pytest.mark.parametrize(("a", "acc", "x1", "x2", "t"), ARC_CASES)
def test_arc_matches_solve_ivp(a, acc, x1, x2, t):
    ref = _integrate(a, acc, x1, x2, t)
    x, v = arcs.arc(a, acc, x1, x2, t)
    scale = max(1.0, abs(x1), abs(x2), float(np.max(np.abs(ref))))
    assert abs(float(x) - ref[0]) <= 1e-10 * scale
    assert abs(float(v) - ref[1]) <= 1e-10 * scale


def test_arc_at_zero_time_is_identity_and_broadcasts():
    x, v = arcs.arc(-1.3, 2.0, 0.25, -4.0, 0.0)
    assert (float(x), float(v)) == (0.25, -4.0)
    t = np.linspace(0.0, 2.0, 7)
    x, v = arcs.arc(0.5, -1.0, np.array([[0.0], [1.0]]), 0.5, t)
    assert x.shape == v.shape == (2, 7)
    for i, x1 in enumerate((0.0, 1.0)):
        for j, tj in enumerate(t):
            xs, vs = arcs.arc(0.5, -1.0, x1, 0.5, tj)
            assert x[i, j] == pytest.approx(float(xs), rel=1e-15, abs=1e-15)
            assert v[i, j] == pytest.approx(float(vs), rel=1e-15, abs=1e-15)


def test_arc_double_integrator_closed_form():
    # a = 0: x = x1 + x2 t + acc t^2/2, v = x2 + acc t (exact in binary for these numbers)
    x, v = arcs.arc(0.0, 2.0, 1.0, -3.0, 0.5)
    assert float(x) == 1.0 - 1.5 + 0.25
    assert float(v) == -2.0


@pytest.mark.parametrize(("a", "acc", "tau"), [(0.0, 1.0, 1.0), (-2.0, -3.0, 0.8), (1.5, 2.0, 1.1), (1e-10, -1.0, 3.0)])
def test_arc_to_origin_reaches_origin(a, acc, tau):
    x0, v0 = arcs.arc_to_origin(a, acc, tau)
    end = _integrate(a, acc, float(x0), float(v0), tau)
    scale = max(abs(float(x0)), abs(float(v0)), 1e-300)
    assert np.all(np.abs(end) <= 1e-10 * scale)
    # and the exact arc of the module composes to the origin too
    x, v = arcs.arc(a, acc, x0, v0, tau)
    assert abs(float(x)) <= 1e-14 * scale and abs(float(v)) <= 1e-14 * scale
    if a == 0.0:  # by hand: x0 = acc tau^2/2, v0 = -acc tau
        assert float(x0) == pytest.approx(acc * tau**2 / 2, rel=1e-15)
        assert float(v0) == pytest.approx(-acc * tau, rel=1e-15)


# --- the survivors of a mutation run (issue #17) ----------------------------------------------------------------------

U = 2.0**-104  # unit of a double-double


def _exact_series(coef, z: float, terms: int = 24) -> float:
    """sum_k coef(k) z^k, exact in rationals, rounded once (the first omitted term at |z| = 0.05 is < 1e-31)."""
    return exact_series(coef, z, terms)


EXACT_SERIES = {
    "phi2": lambda z: _exact_series(lambda k: Fraction(1, factorial(k + 2)), z),
    "psi": lambda w: _exact_series(lambda k: Fraction((-1) ** k, k + 2), w),
}
BELOW_CUT = float(np.nextafter(0.05, 0.0))
SERIES_ARGS = [0.0499, 0.049, 0.047, 0.045, 0.04, 0.03, 0.02, 1e-3, BELOW_CUT]
SERIES_ARGS = SERIES_ARGS + [-z for z in SERIES_ARGS]


@pytest.mark.parametrize("name", ["phi2", "psi"])
def test_series_region_is_within_an_ulp(name):
    """Below the cutoff |z| < 0.05 the 12-term series is accurate to rounding: 1 ulp of the exact series."""
    array_f, scalar_f = getattr(arcs, name), getattr(arcs, name + "_f")
    for z in SERIES_ARGS:
        ref = EXACT_SERIES[name](z)
        got = array_f(z)
        assert got.dtype == np.float64
        assert abs(float(got) - ref) <= math.ulp(ref), (name, z)
        assert abs(scalar_f(z) - ref) <= math.ulp(ref), (name, z)
    zs = np.array(SERIES_ARGS + [0.5, -0.5])  # the array path: series entries replaced inside a direct batch
    got = array_f(zs)
    for z, g in zip(zs[:-2], got[:-2], strict=True):
        assert abs(g - EXACT_SERIES[name](float(z))) <= math.ulp(EXACT_SERIES[name](float(z)))


def _decimal_psi(w: float) -> float:
    with localcontext() as c:
        c.prec = 60
        x = Decimal(w)
        return float((x - (1 + x).ln()) / (x * x))


def test_psi_f_domain_and_values():
    assert arcs.psi_f(-1.0) == math.inf
    assert math.isnan(arcs.psi_f(-1.5))
    for w in (-0.999999, -0.9, -0.5, -0.06, 0.06, 0.5, 1.0, 3.0, 1e3):
        ref = _decimal_psi(w)
        got = arcs.psi_f(w)
        assert abs(got - ref) <= 32 * EPS * ref, (w, got, ref)


def test_no_floating_point_warnings_at_the_edges():
    """0/0 at z = 0, overflow of e^z, log1p(-1) = -inf and nan below -1 are handled without a RuntimeWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(arcs.phi1(np.array([0.0, 1000.0, np.inf])), [1.0, np.inf, np.nan])
        np.testing.assert_array_equal(arcs.phi2(np.array([0.0, 1e-200, 1000.0])), [0.5, 0.5, np.inf])
        assert np.isnan(arcs.phi2(np.inf))
        np.testing.assert_array_equal(arcs.psi(np.array([0.0, -1.0, -2.0])), [0.5, np.inf, np.nan])
        np.testing.assert_array_equal(arcs.log1p_ratio(np.array([0.0, -1.0, -2.0])), [1.0, np.inf, np.nan])
        x, v = arcs.arc(1.0, -1.0, 0.0, 1.0, 1000.0)  # e^1000 overflows: inf - inf in both components
        assert np.isnan(float(v))


def test_integer_arguments_are_floats():
    """Python ints are taken as floats: no int64 wrap-around of z^2 or t^2 at 1e10."""
    assert float(arcs.psi(10**10)) == float(arcs.psi(1e10))
    assert float(arcs.phi2(-(10**10))) == float(arcs.phi2(-1e10)) == pytest.approx(1e-10, rel=1e-9)
    x, v = arcs.arc(0.0, 1, 0, 0, 10**10)  # x = t^2/2, v = t: exact in binary
    assert (float(x), float(v)) == (5e19, 1e10)
    x0, v0 = arcs.arc_to_origin(0.0, 1, 10**10)  # x0 = acc tau^2/2, v0 = -acc tau
    assert (float(x0), float(v0)) == (5e19, -1e10)


# --- scalar arcs against the explicit solution in 60 digits ------------------------------------------------------

EXPLICIT_ARC_CASES = [*BASE_ARC_CASES, (0.01, 2.0, 0.5, -1.0, 3.0)]  # a*t = 0.03: the series branch of phi2


@pytest.mark.parametrize(("a", "acc", "x1", "x2", "t"), EXPLICIT_ARC_CASES)
def test_arc_f_matches_the_explicit_solution(a, acc, x1, x2, t):
    with localcontext() as c:
        c.prec = 60
        ref = [float(r) for r in decimal_arc(D(a), D(acc), D(x1), D(x2), D(t))]
    got = arcs.arc_f(a, acc, x1, x2, t)
    scale = max(1.0, abs(x1), abs(x2), *map(abs, ref))
    assert abs(got[0] - ref[0]) <= 1e-14 * scale and abs(got[1] - ref[1]) <= 1e-14 * scale


@pytest.mark.parametrize(("a", "acc", "tau"), [(0.0, 1.0, 1.0), (-2.0, -3.0, 0.8), (1.5, 2.0, 1.1), (0.01, -1.0, 3.0)])
def test_arc_to_origin_f_reaches_the_origin(a, acc, tau):
    x0, v0 = arcs.arc_to_origin_f(a, acc, tau)
    with localcontext() as c:
        c.prec = 60
        end = decimal_arc(D(a), D(acc), D(x0), D(v0), D(tau))
    scale = max(abs(x0), abs(v0))
    assert abs(float(end[0])) <= 1e-14 * scale and abs(float(end[1])) <= 1e-14 * scale
    if a == 0.0:
        assert (x0, v0) == (0.5 * acc * tau * tau, -acc * tau)
    assert v0 * acc < 0.0  # the arc runs toward the origin: its velocity opposes the acceleration


def test_ops_namespaces_hold_the_named_functions():
    for ops in (arcs.SCALAR_OPS, arcs.ARRAY_OPS):
        assert float(ops.sqrt(6.25)) == 2.5
        assert float(ops.exp(0.0)) == 1.0 and float(ops.log(1.0)) == 0.0 and float(ops.log1p(0.0)) == 0.0
        assert float(ops.exp(1.0)) == pytest.approx(math.e, rel=EPS)
        assert float(ops.log1p(1.0)) == pytest.approx(math.log(2.0), rel=EPS)
        assert float(ops.maximum(-1.0, 2.0)) == 2.0
        assert float(ops.phi1(0.0)) == 1.0 and float(ops.phi2(0.0)) == 0.5 and float(ops.psi(0.0)) == 0.5
        assert float(ops.log1p_ratio(0.0)) == 1.0
        assert float(ops.phi1(1.0)) == pytest.approx(math.e - 1.0, rel=2 * EPS)
        assert float(ops.phi2(1.0)) == pytest.approx(math.e - 2.0, rel=4 * EPS)
        assert float(ops.psi(1.0)) == pytest.approx(1.0 - math.log(2.0), rel=4 * EPS)
        assert float(ops.log1p_ratio(1.0)) == pytest.approx(math.log(2.0), rel=2 * EPS)


# --- double-double -------------------------------------------------------------------------------------------------


def _random_doubles(n, seed, spread=60):
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        out.append(rng.choice((-1.0, 1.0)) * rng.uniform(0.5, 2.0) * 2.0 ** rng.randint(-spread, spread))
    return out


def _dd(x) -> Fraction:
    return Fraction(x[0]) + Fraction(x[1])


def _random_dd(n, seed):
    rng = random.Random(seed + 1000)
    return [(h, h * rng.uniform(-1.0, 1.0) * 2.0**-54) for h in _random_doubles(n, seed)]


def test_two_sum_and_two_prod_are_error_free():
    xs, ys = _random_doubles(400, 1), _random_doubles(400, 2)
    ys[:100] = [-x * (1.0 + 2.0**-30) for x in xs[:100]]  # near cancellation
    for x, y in zip(xs, ys, strict=True):
        s, e = arcs.two_sum(x, y)
        assert s == x + y and Fraction(s) + Fraction(e) == Fraction(x) + Fraction(y)
        p, e = arcs.two_prod(x, y)
        assert p == x * y and Fraction(p) + Fraction(e) == Fraction(x) * Fraction(y)
    # The split behind two_prod at its documented range: products of 53-bit numbers near 2^±400.
    for x, y in ((2.0**400 * (1 + 3 * EPS), 2.0**-300 * (1 - 5 * EPS)), (1 / 3, 2.0**500 / 7)):
        p, e = arcs.two_prod(x, y)
        assert Fraction(p) + Fraction(e) == Fraction(x) * Fraction(y)


def test_double_double_arithmetic_to_2_pow_minus_104():
    xs, ys = _random_dd(600, 3), _random_dd(600, 4)
    for x, y in zip(xs, ys, strict=True):
        fx, fy = _dd(x), _dd(y)
        s = arcs.dd_add(x, y)
        assert abs(_dd(s) - (fx + fy)) <= U * (abs(fx) + abs(fy))
        assert s[0] == s[0] + s[1]  # normalized: the low part is below half an ulp of the high part
        p = arcs.dd_mul(x, y)
        assert abs(_dd(p) - fx * fy) <= U * abs(fx * fy)
        q = arcs.dd_div(x, y)
        assert abs(_dd(q) - fx / fy) <= U * abs(fx / fy)
        assert q[0] == q[0] + q[1]


def test_dd_exp_to_1e_22():
    """e^x in double-double, x in [-650, 650] (the low part stays a normal float), against 60-digit decimal."""
    rng = random.Random(6)
    xs = [rng.uniform(-650.0, 650.0) for _ in range(120)] + [0.0, 1e-12, -1e-12, 0.5, 1.0, -1.0, 2.0, 100.0]
    with localcontext() as c:
        c.prec = 60
        for x in xs:
            hi, lo = arcs._dd_exp(x)
            ref = Decimal(x).exp()
            assert abs(Decimal(hi) + Decimal(lo) - ref) <= Decimal("1e-22") * ref, x
            assert hi == hi + lo


def test_dd_log1p_to_1e_22():
    """log1p of a double-double, both branches (1 + w above and below 1/2), against 60-digit decimal."""
    rng = random.Random(7)
    ws = [rng.uniform(-0.99, 3.0) for _ in range(60)] + [10.0 ** rng.uniform(-8, 8) for _ in range(30)]
    ws += [-0.5, -0.7, -0.9, -0.999, 1e-9, -1e-9]
    with localcontext() as c:
        c.prec = 60
        for i, w0 in enumerate(ws):
            w = (w0, w0 * (-1) ** i * 2.0**-55 * (1 + i / 100))
            hi, lo = arcs.dd_log1p(w)
            ref = (1 + Decimal(w[0]) + Decimal(w[1])).ln()
            assert abs(Decimal(hi) + Decimal(lo) - ref) <= Decimal("1e-22") * abs(ref), w


def _curve_cases():
    rng = random.Random(8)
    cases = [(0.0, 2.0, 1.5), (0.0, -0.5, 0.3)]  # the double integrator: v^2/(2A)
    for _ in range(40):
        acc = rng.choice((-1.0, 1.0)) * 10.0 ** rng.uniform(-1, 1)
        v = rng.uniform(-3.0, 3.0)
        cases.append((rng.choice((-1.0, 1.0)) * 0.04 * rng.random() * abs(acc / v), acc, v))  # |a v / A| < 0.04
        a = rng.uniform(-3.0, 3.0)
        if 1.0 + a * v / acc > 0.0:
            cases.append((a, acc, v))
    cases.append((0.049 * 2.0 / 1.5, 2.0, 1.5))  # w = 0.049: the series branch near its cutoff
    cases.append((0.051 * 2.0 / 1.5, 2.0, 1.5))
    cases += [(1.0, 2.0, 1.5), (1.0, -1.0, 0.5), (-1.0, 1.0, 0.5)]  # a = +-1 exactly: no shortcut but a = 0's
    return cases


def test_curve_position_dd_against_the_decimal_curve():
    """v^2/A psi(a v/A) as a double-double: the series, log and a = 0 branches to ~1e-21 of the exact curve."""
    for a, acc, v in _curve_cases():
        hi, lo = arcs.curve_position_dd(a, acc, v)
        with localcontext() as c:
            c.prec = 60
            # the final arc under acc: curve() picks a_pos for v < 0 and a_neg for v > 0; give it acc for both
            ref = decimal_curve(D(a), D(acc), D(acc), D(v))
            err = abs(Decimal(hi) + Decimal(lo) - ref)
            assert err <= Decimal("1e-21") * abs(ref), (a, acc, v)
        assert hi == hi + lo
