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
    if abs(z) < _SERIES_CUTOFF:
        return _horner_f(_PHI2_C, z)
    try:
        return (math.expm1(z) - z) / (z * z)
    except OverflowError:
        return math.inf


def psi_f(w: float) -> float:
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
