"""Tests of tmc_mujoco.arcs against independent references.

References (none taken from the code under test):
* exact rational Taylor series (``fractions.Fraction``, 60 terms) at small arguments;
* the direct closed forms evaluated in 60-digit ``decimal`` arithmetic at moderate arguments;
* scipy ``solve_ivp`` (DOP853, rtol 1e-12) for the arcs themselves.
"""

from __future__ import annotations

import decimal
import math
from decimal import Decimal
from fractions import Fraction
from math import factorial

import numpy as np
import pytest
from decimal_ref import ARC_CASES as BASE_ARC_CASES
from decimal_ref import exact_series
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
