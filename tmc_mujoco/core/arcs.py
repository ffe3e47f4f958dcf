"""Constant-input arcs of ``x1' = x2, x2' = a*x2 + A`` and the special functions they need.

Every arc is written with the entire functions

    phi1(z) = (e^z - 1)/z,    phi2(z) = (e^z - 1 - z)/z^2,
    psi(w)  = (w - log1p(w))/w^2,

which are smooth through 0 (phi1(0) = 1, phi2(0) = psi(0) = 1/2). With them a = 0 (the double integrator) is the
same code path as a != 0 and nothing cancels catastrophically as a -> 0. Near 0 the direct formulas lose relative
precision (phi2, psi: error ~ eps/|z|), so short Taylor series are used there.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

# Below this |z| the series are used; the truncation error of 12 terms at 0.05 is 0.05**12/14! << eps and the
# direct formula's error above it is ~ 2 eps/0.05 = 1e-14 relative.
_SERIES_CUTOFF = 0.05
_N_TERMS = 12
_PHI2_COEF = np.array([1.0 / np.prod(np.arange(1, k + 3, dtype=float)) for k in range(_N_TERMS)])  # 1/(k+2)!
_PSI_COEF = np.array([(-1.0) ** k / (k + 2) for k in range(_N_TERMS)])  # (-1)^k/(k+2)


def _horner(coef: np.ndarray, z: np.ndarray) -> np.ndarray:
    out = np.full_like(z, coef[-1])
    for c in coef[-2::-1]:
        out = out * z + c
    return out


def phi1(z):
    """(e^z - 1)/z, with phi1(0) = 1."""
    z = np.asarray(z, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        out = np.expm1(z) / z
    return np.where(z == 0.0, 1.0, out)


def _with_series(direct, z, coef):
    """``direct`` with the entries where |z| is small replaced by the series (evaluated only there)."""
    small = np.abs(z) < _SERIES_CUTOFF
    if direct.ndim == 0:
        return _horner(coef, z) if small else direct
    if small.any():
        direct[small] = _horner(coef, z[small])
    return direct


def phi2(z):
    """(e^z - 1 - z)/z^2, with phi2(0) = 1/2."""
    z = np.asarray(z, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        direct = (np.expm1(z) - z) / (z * z)
    return _with_series(direct, z, _PHI2_COEF)


def psi(w):
    """(w - log1p(w))/w^2 for w > -1, with psi(0) = 1/2; +inf at w = -1, nan below."""
    w = np.asarray(w, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        direct = (w - np.log1p(w)) / (w * w)
    return _with_series(direct, w, _PSI_COEF)


def log1p_ratio(w):
    """log1p(w)/w, with value 1 at w = 0."""
    w = np.asarray(w, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.log1p(w) / w
    return np.where(w == 0.0, 1.0, out)


def arc(a: float, acc, x1, x2, t):
    """State after time ``t`` under constant acceleration input ``acc`` from ``(x1, x2)``.

    Args:
        a: drift coefficient [1/s].
        acc: input acceleration b*u [m/s^2], broadcastable.
        x1, x2: initial position [m] and velocity [m/s], broadcastable.
        t: elapsed time [s], broadcastable; negative values run the arc backwards.

    Returns:
        ``(x1(t), x2(t))`` as arrays of the broadcast shape.
    """
    t = np.asarray(t, dtype=float)
    z = a * t
    p1 = phi1(z)
    with np.errstate(over="ignore", invalid="ignore"):
        v = x2 * np.exp(z) + acc * t * p1
        x = x1 + x2 * t * p1 + acc * t * t * phi2(z)
    x, v = np.broadcast_arrays(x, v)  # v does not depend on x1: give both the documented broadcast shape
    return x.copy(), v.copy()


def arc_to_origin(a: float, acc, tau):
    """State from which constant acceleration ``acc`` reaches the origin after ``tau`` [s] (the curve's branch).

    Returns ``(x1, x2) = (acc*tau^2*phi2(-a*tau), -acc*tau*phi1(-a*tau))``.
    """
    tau = np.asarray(tau, dtype=float)
    z = -a * tau
    return acc * tau * tau * phi2(z), -acc * tau * phi1(z)


# --- scalar versions (plain floats, math module) for the per-tick path: same formulas, ~20x faster than numpy on
# --- single values. Their agreement with the array versions is tested.
_PHI2_C = tuple(float(c) for c in _PHI2_COEF[::-1])
_PSI_C = tuple(float(c) for c in _PSI_COEF[::-1])


def _horner_f(coef, z):
    out = 0.0
    for c in coef:
        out = out * z + c
    return out


def phi1_f(z: float) -> float:
    if z == 0.0:
        return 1.0
    try:
        return math.expm1(z) / z
    except OverflowError:
        return math.inf


def phi2_f(z: float) -> float:
    if z == 0.0:  # the series' value there, without its loop (a = 0 and at rest are common)
        return 0.5
    if abs(z) < _SERIES_CUTOFF:
        return _horner_f(_PHI2_C, z)
    try:
        return (math.expm1(z) - z) / (z * z)
    except OverflowError:
        return math.inf


def psi_f(w: float) -> float:
    if w == 0.0:  # as phi2_f
        return 0.5
    if abs(w) < _SERIES_CUTOFF:
        return _horner_f(_PSI_C, w)
    if w <= -1.0:
        return math.inf if w == -1.0 else math.nan
    return (w - math.log1p(w)) / (w * w)


def log1p_ratio_f(w: float) -> float:
    return 1.0 if w == 0.0 else math.log1p(w) / w


def arc_f(a: float, acc: float, x1: float, x2: float, t: float) -> tuple[float, float]:
    """Scalar :func:`arc`."""
    z = a * t
    p1 = phi1_f(z)
    return x1 + x2 * t * p1 + acc * t * t * phi2_f(z), x2 * math.exp(z) + acc * t * p1


def arc_to_origin_f(a: float, acc: float, tau: float) -> tuple[float, float]:
    """Scalar :func:`arc_to_origin`."""
    z = -a * tau
    return acc * tau * tau * phi2_f(z), -acc * tau * phi1_f(z)


# --- one formula, two forms: a formula written over ``ops`` (``ops.psi(w)``, ``ops.sqrt(x)``, ...) runs on plain
# --- floats with SCALAR_OPS (math module, Python's max) and elementwise on arrays with ARRAY_OPS (numpy), so the two
# --- forms of a solver share the formula instead of keeping two copies of it. Python floats raise where numpy returns
# --- inf or nan (x/0, log(0)): guards at a formula's domain edge stay with the caller of each form.
SCALAR_OPS = SimpleNamespace(
    phi1=phi1_f, phi2=phi2_f, psi=psi_f, log1p_ratio=log1p_ratio_f,
    sqrt=math.sqrt, exp=math.exp, log=math.log, log1p=math.log1p, maximum=max,
)
ARRAY_OPS = SimpleNamespace(
    phi1=phi1, phi2=phi2, psi=psi, log1p_ratio=log1p_ratio,
    sqrt=np.sqrt, exp=np.exp, log=np.log, log1p=np.log1p, maximum=np.maximum,
)


# --- double-double evaluation of the switching curve ---------------------------------------------------------------
# Next to the curve T* depends on s = xi - Gamma(v) like sqrt(|s|) (the side that must overshoot), so a rounding
# error of one ulp in Gamma moves T* by ~sqrt(eps) ~ 1e-8 relative. There the curve is evaluated as an unevaluated
# sum hi + lo of two floats (error-free transformations without fma: Dekker's split and product, Knuth's sum),
# good to ~1e-22 relative; this costs ~20 us and runs only for states that close to the curve.
_SPLIT = 134217729.0  # 2^27 + 1
_LN2_HI = 6.93147180369123816490e-01  # ln 2 with 21 trailing zero bits: k*_LN2_HI is exact for |k| < 2^11
_LN2_LO = 1.90821492927058770002e-10
_EXP_HALVINGS = 10
# Terms k = 4..21 of psi's series, divided by w^4: the first omitted one is below 0.05^22/24 = 1e-30.
_PSI_TAIL_C = tuple((-1.0) ** k / (k + 2) for k in range(21, 3, -1))


def two_sum(x: float, y: float) -> tuple[float, float]:
    """``(s, e)`` with ``s = fl(x + y)`` and ``s + e == x + y`` exactly."""
    s = x + y
    yy = s - x
    return s, (x - (s - yy)) + (y - yy)


def _split(x: float) -> tuple[float, float]:
    c = _SPLIT * x
    hi = c - (c - x)
    return hi, x - hi


def two_prod(x: float, y: float) -> tuple[float, float]:
    """``(p, e)`` with ``p = fl(x*y)`` and ``p + e == x*y`` exactly (|x|, |y| below 2^996, no underflow)."""
    p = x * y
    xh, xl = _split(x)
    yh, yl = _split(y)
    return p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl


def dd_add(x, y):
    """Sum of two double-doubles ``(hi, lo)``."""
    s, e = two_sum(x[0], y[0])
    e += x[1] + y[1]
    hi = s + e
    return hi, e - (hi - s)


def dd_mul(x, y):
    """Product of two double-doubles."""
    p, e = two_prod(x[0], y[0])
    e += x[0] * y[1] + x[1] * y[0]
    hi = p + e
    return hi, e - (hi - p)


def dd_div(x, y):
    """Quotient of two double-doubles (two correction steps)."""
    q1 = x[0] / y[0]
    r = dd_add(x, dd_mul((-q1, 0.0), y))
    q2 = r[0] / y[0]
    r = dd_add(r, dd_mul((-q2, 0.0), y))
    return dd_add(two_sum(q1, q2), (r[0] / y[0], 0.0))


def _dd_exp(x: float):
    """``e^x`` for a float ``|x| <= 709`` as a double-double, ~1e-22 relative."""
    k = round(x / _LN2_HI)
    p, pe = two_prod(k, _LN2_LO)
    r = dd_add((x - k * _LN2_HI, 0.0), (-p, -pe))  # x - k*_LN2_HI is exact (Sterbenz)
    r = (math.ldexp(r[0], -_EXP_HALVINGS), math.ldexp(r[1], -_EXP_HALVINGS))  # |r| < 3.4e-4
    h = r[0]
    tail = h * h * h * (1.0 / 6.0 + h * (1.0 / 24.0 + h * (1.0 / 120.0 + h / 720.0)))
    e = dd_add(dd_add(r, dd_mul(r, (0.5 * r[0], 0.5 * r[1]))), (tail, 0.0))  # expm1(r)
    for _ in range(_EXP_HALVINGS):  # expm1(2y) = 2 expm1(y) + expm1(y)^2
        e = dd_add((2.0 * e[0], 2.0 * e[1]), dd_mul(e, e))
    one = dd_add((1.0, 0.0), e)
    return math.ldexp(one[0], k), math.ldexp(one[1], k)


def dd_log1p(w):
    """``log1p(w)`` of a double-double ``w > -1``: the float log1p corrected by one Newton step on ``e^y = 1 + w``."""
    u = dd_add((1.0, 0.0), w)
    y0 = math.log1p(w[0]) if u[0] > 0.5 else math.log(u[0]) + u[1] / u[0]
    d = dd_add(dd_mul(u, _dd_exp(-y0)), (-1.0, 0.0))  # u*e^(-y0) - 1, ~1e-16
    return two_sum(y0, d[0] + d[1] - 0.5 * d[0] * d[0])


def curve_position_dd(a: float, acc: float, v: float):
    """The curve's branch of input ``acc`` at velocity ``v``, ``v^2/A * psi(a*v/A)``, as a double-double.

    The caller keeps ``1 + a*v/acc > 0``. Series for ``|w| < 0.05`` (its first four terms in double-double, the
    rest in float), ``(A/a^2)*(w - log1p(w))`` above.
    """
    q = dd_div(two_prod(v, v), (acc, 0.0))  # v^2/A
    if a == 0.0:
        return (0.5 * q[0], 0.5 * q[1])
    w = dd_div(two_prod(a, v), (acc, 0.0))
    if abs(w[0]) < _SERIES_CUTOFF:
        h = w[0]
        w2 = dd_mul(w, w)
        # 1/2 - w/3 + w^2/4 - w^3/5 in double-double, the rest (below 4e-6 of the value) in float
        ps = dd_add((0.5, 0.0), dd_div((-w[0], -w[1]), (3.0, 0.0)))
        ps = dd_add(ps, dd_mul(w2, dd_add((0.25, 0.0), dd_div((-w[0], -w[1]), (5.0, 0.0)))))
        ps = dd_add(ps, (h**4 * _horner_f(_PSI_TAIL_C, h), 0.0))
        return dd_mul(q, ps)
    lg = dd_log1p(w)
    diff = dd_add(w, (-lg[0], -lg[1]))
    return dd_div(dd_div(dd_mul(diff, (acc, 0.0)), (a, 0.0)), (a, 0.0))
