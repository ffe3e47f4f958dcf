"""Exact minimum-time solution for one axis ``x1' = x2, x2' = a*x2 + b*u, u in [u_min, u_max]``.

Notation. ``A_pos > 0 > A_neg`` are the two extreme accelerations ``b*u`` (which bound gives which depends on the
sign of b). Coordinates are relative to the target: ``xi = x1 - target``, ``v = x2``. The optimal control is
bang-bang with at most one switch: a first arc with acceleration ``A1`` for ``t1`` seconds, then a final arc with
``A2 = -r*A1`` (r > 0) for ``t2`` seconds along the switching curve into the target.

The two conditions that fix ``(t1, t2)``:

* ``a*x1 - x2`` changes at the constant rate ``-A`` under input ``A``, so ``A1*t1 + A2*t2 = a*xi - v``: linear, it
  gives t1 once t2 is known;
* ``a*x2 + A`` changes by the factor ``e^(a*t)``. Eliminating t1 with the first condition and dividing by ``a^2``
  (the O(a) terms cancel identically, which is where naive closed forms lose all precision) leaves one scalar
  equation in the final-arc duration,

      K(t2) = r*t2^2*phi2(-a*t2) + r^2*t2^2*phi1(-a*t2)^2*psi(r*a*t2*phi1(-a*t2)) = -G,
      G = xi/A1 - (v/A1)^2 * psi(a*v/A1),

  with K increasing from K(0) = 0 and K(t2) = r(1+r)t2^2/2 exactly at a = 0 (the double integrator, same code).

Solving for a *duration* keeps the problem well conditioned where solving for the switch velocity is not: when the
first arc cruises at a terminal velocity (a < 0, far target) t2 is moderate and t1 comes from the linear relation;
when the final arc hovers near ``-A2/a`` (a > 0 close to the feasibility boundary) K is nearly linear in t2.

For a < 0 a state can also move faster than the first input's terminal velocity ``-A1/a`` (``1 + a*v/A1 <= 0``);
the same elimination, without the division by a^2 (|a| is then bounded away from 0), gives a second monotone
equation in ``x = -a*t2``. For symmetric bounds (r = 1) K is a quadratic in ``e^(-a*t2)`` and has a closed form;
for asymmetric bounds it is transcendental in general. Both are solved to machine precision by the safeguarded
Newton iteration of :mod:`.roots` (bisection fallback inside a bracket): :func:`solve` over arrays of states,
:func:`solve_one` for one state on plain floats. The equations and the closed-form pieces are written once, as
functions over a namespace of math functions (``arcs.ARRAY_OPS`` / ``arcs.SCALAR_OPS``), and serve both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import arcs, roots
from .arcs import ARRAY_OPS, SCALAR_OPS
from .checks import in_band, velocity_band  # noqa: F401 - velocity_band: planner.velocity_band, as before

# Next to the curve T* moves like sqrt(|s|) on the side that must overshoot, so a float s (error ~ eps*scale, and
# ~ eps*scale/(1 + w) near the band edge of an unstable axis, w = a*v/A of the branch) is recomputed in double-double
# below this relative size: above it, its error moves T* by less than ~1e-11 relative.
NEAR_REL = 2.0**-26
# A double-double s this small (relative) is the curve itself, to the evaluation's accuracy (~1e-20): such a state is
# on the curve (the single arc, switch_time == 0); taking it so moves T* by at most ~sqrt(2^-64) = 2e-10 relative.
ON_CURVE_REL = 2.0**-64


def curve_position(a: float, a_pos: float, a_neg: float, v):
    """Position (relative to the target) of the switching curve at velocity ``v``.

    The branch for ``v < 0`` ends at the target under ``A_pos``, the one for ``v > 0`` under ``A_neg``:
    ``Gamma(v) = v^2/A * psi(a*v/A)``. Outside the feasible velocity band (a > 0) the curve runs off to
    ``+inf`` (v below the band) and ``-inf`` (v above it).
    """
    v = np.asarray(v, dtype=float)
    acc = np.where(v < 0.0, a_pos, a_neg)
    w = a * v / acc
    with np.errstate(invalid="ignore", over="ignore"):
        gamma = _branch_position(ARRAY_OPS, v, acc, w)
    out_of_band = w <= -1.0
    return np.where(out_of_band, np.where(v < 0.0, np.inf, -np.inf), gamma)


def _branch_position(ops, v, acc, w):
    """``Gamma(v) = v^2/A * psi(w)``, ``w = a*v/A``: the branch of the curve that ends at the target under ``A``."""
    return v * v / acc * ops.psi(w)


def switching_function(a: float, a_pos: float, a_neg: float, xi, v):
    """``s = xi - Gamma(v)``: positive right of the curve (brake with A_neg), negative left of it."""
    xi = np.asarray(xi, dtype=float)
    with np.errstate(invalid="ignore"):
        return xi - curve_position(a, a_pos, a_neg, v)


# --- the formulation, written once over ``ops`` (arcs.SCALAR_OPS for floats, arcs.ARRAY_OPS for arrays) ---------


def _k_terms(ops, a, r, t2):
    """``(K(t2), numerator, denominator)`` of the case 1 equation: ``dK/dt2 = numerator/denominator``.

    The denominator ``1 + y`` vanishes where t2 reaches ``t2c`` (a < 0), K = inf there; each form guards it.
    """
    z = -a * t2
    p1 = ops.phi1(z)
    y = r * a * t2 * p1
    k = r * t2 * t2 * ops.phi2(z) + (r * t2 * p1) ** 2 * ops.psi(y)
    return k, r * (1.0 + r) * t2 * p1, 1.0 + y


def _final_arc_target(ops, xi, v, acc1, w1):
    """``-G`` of the module docstring (>= 0): the value K takes at the final-arc duration.

    When A1 is the input of the curve's branch at v, ``G = s/A1``: next to the curve the solvers use that form,
    with s in double-double, since this one inherits the float error of Gamma.
    """
    return ops.maximum(-(xi / acc1 - (v / acc1) ** 2 * ops.psi(w1)), 0.0)


def _double_integrator_time(ops, target, r):
    """Root of ``K = target`` at a = 0, ``sqrt(2*target/(r*(1+r)))``: exact there, a bound for a != 0."""
    return ops.sqrt(2.0 * target / (r * (1.0 + r)))


def _terminal_time(ops, a, r):
    """``log1p(1/r)/|a|`` (a < 0): final arc from the first input's terminal velocity, ``t2c`` of case 1."""
    return ops.log1p(1.0 / r) / -a


def _beyond_constant(ops, a, xi, acc1, w1):
    """Right-hand side ``c2`` of the case 2 equation ``(1+r)*x + log(r - (1+r)*e^(-x)) = c2``."""
    return ops.log(-(1.0 + w1)) + a * a * xi / acc1 - w1


def _beyond_start(ops, r, c2):
    """``(x_c, start)`` for case 2: the lower bracket end ``log1p(1/r)`` (where the log is -inf) and a start."""
    xc = ops.log1p(1.0 / r)
    return xc, ops.maximum((c2 - ops.log(r)) / (1.0 + r), xc * (1.0 + 1e-3) + 1e-300)


def _beyond_residual(ops, r, x, c2):
    """Residual and slope in ``x = -a*t2`` of the case 2 equation, and ``r - (1+r)*e^(-x)`` (its log's argument)."""
    e = ops.exp(-x)
    inner = r - (1.0 + r) * e
    return (1.0 + r) * x + ops.log(inner) - c2, (1.0 + r) * (1.0 + e / inner), inner


def on_curve_time(ops, a, v, acc2):
    """Time from ``v`` to rest along the curve's branch of input ``acc2``: ``-(1/a)*log1p(a*v/acc2)``."""
    return -v / acc2 * ops.log1p_ratio(a * v / acc2)


def _symmetric_final_time(ops, a, target):
    """Case 1 final-arc duration t2 [s] in closed form for symmetric bounds (r = 1, a != 0), from ``-G`` [s^2].

    K is then a quadratic in e^(-a*t2). With S = sqrt(-G*phi1(a^2 G)) the root is t2 = S*L(-a*S) for a < 0 and
    a*(-G) + S*L(a*S) for a > 0 (the form without 1 - a*S, which cancels near the band edge), L(w) = log1p(w)/w;
    both tend to S at a = 0.
    """
    big_s = ops.sqrt(target * ops.phi1(-a * a * target))
    if a > 0.0:
        return a * target + big_s * ops.log1p_ratio(a * big_s)
    return big_s * ops.log1p_ratio(-a * big_s)


def _first_arc_time(ops, a, xi, v, acc1, acc2, t2):
    """t1 from the linear invariant ``A1*t1 + A2*t2 = a*xi - v`` (clipped at 0 against rounding)."""
    return ops.maximum((a * xi - v - acc2 * t2) / acc1, 0.0)


def _k_and_slope(a, r, t2):
    """K(t2) and dK/dt2 of the module docstring (case 1 equation), arrays."""
    k, num, den = _k_terms(ARRAY_OPS, a, r, t2)
    with np.errstate(divide="ignore"):  # 1 + y == 0 where t2 rounds onto t2c (K = inf there)
        return k, num / den


def _table_guess(a: float, r: float, target: np.ndarray) -> np.ndarray:
    """Initial t2 for ``K(t2) = target`` from a table of K for this (a, r), interpolated in log-log coordinates.

    A batch of states of one axis shares (a, r), so one table of 2000 K values serves all of them; the guess is good
    to ~1e-6 and Newton then needs two or three steps instead of ten or more. For a < 0 the table is laid out in
    ``u = -log(1 - t2/t2c)``, which resolves the logarithmic singularity of K at ``t2c``.
    """
    if a < 0.0:
        t2c = math.log1p(1.0 / r) / -a
        u = np.geomspace(1e-9, 60.0, 2000)
        t = -t2c * np.expm1(-u)
        coord = u
    else:
        t = np.geomspace(1e-9, 1e9, 2000) / a
        coord = t
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        k, _ = _k_and_slope(a, r, t)
        ok = np.isfinite(k) & (k > 0.0)
        lk, lc = np.log(k[ok]), np.log(coord[ok])
        keep = np.concatenate([[True], np.diff(lk) > 0.0])  # strictly increasing for interp
        c = np.exp(np.interp(np.log(target), lk[keep], lc[keep]))
    return -t2c * np.expm1(-c) if a < 0.0 else c


def _k_residual(a, r, root_target):
    """``fun(t2, idx)`` for :func:`roots.newton`: ``sqrt(K) - sqrt(target)`` and its slope, arrays.

    Where ``1 + y <= 0`` (t2 on or, by rounding, past t2c) the value is +inf, as in the scalar form.
    """

    def fun(t, sel):
        k, num, den = _k_terms(ARRAY_OPS, a, r[sel], t)
        past = den <= 0.0
        with np.errstate(invalid="ignore", divide="ignore"):
            sk = np.sqrt(k)
            slope = np.where(sk > 0.0, num / den / (2.0 * sk), np.inf)
            return np.where(past, np.inf, sk - root_target[sel]), np.where(past, np.inf, slope)

    return fun


def _beyond_residual_array(r, c2):
    """``fun(x, idx)`` for :func:`roots.newton` on the case 2 equation, arrays; -inf where the log's argument is
    not positive (x at x_c to rounding: the root lies above), as in the scalar form."""

    def fun(x, sel):
        with np.errstate(invalid="ignore", divide="ignore"):
            f, df, inner = _beyond_residual(ARRAY_OPS, r[sel], x, c2[sel])
        out = inner <= 0.0
        return np.where(out, -np.inf, f), np.where(out, np.inf, df)

    return fun


@dataclass(frozen=True)
class Solution:
    """Vectorized result of :func:`solve` (all arrays of the broadcast input shape)."""

    t1: np.ndarray
    t2: np.ndarray
    acc1: np.ndarray
    acc2: np.ndarray
    feasible: np.ndarray

    @property
    def duration(self):
        return self.t1 + self.t2


def _switching(a, a_pos, a_neg, xi, v, xi_lo, shape, feasible):
    """``(s, acc_b, near, on_curve)`` for :func:`solve`: s (double-double next to the curve), the branch's input at
    v, the states near and on the curve (both None if none is near, the common case: its passes are skipped)."""
    gamma = curve_position(a, a_pos, a_neg, v)
    acc_b = np.where(v < 0.0, a_pos, a_neg)  # the input of the curve's branch at v
    with np.errstate(invalid="ignore", divide="ignore"):
        s = xi - gamma
        scale = np.maximum(np.abs(xi), np.abs(gamma))
        near = feasible & (np.abs(s) <= NEAR_REL * scale * (1.0 + 1.0 / (1.0 + a * v / acc_b)))
    idx = np.flatnonzero(near)
    if idx.size == 0:
        return s, acc_b, None, None
    lo = np.zeros_like(xi) if xi_lo is None else np.broadcast_to(np.asarray(xi_lo, dtype=float), shape).ravel()
    for i in idx:
        s[i] = refined_s(a, float(acc_b[i]), float(xi[i]), float(lo[i]), float(v[i]))
    return s, acc_b, near, near & (np.abs(s) <= ON_CURVE_REL * scale)


def solve(a: float, a_pos: float, a_neg: float, xi, v, xi_lo=None) -> Solution:
    """Arc durations of the minimum-time solution from ``(xi, v)`` to the origin.

    Args:
        a: drift [1/s]; ``a_pos > 0 > a_neg``: extreme accelerations [m/s^2].
        xi, v: position error [m] and velocity [m/s], broadcastable arrays.
        xi_lo: optional low part [m] of the position error (``xi + xi_lo`` exactly ``x1 - target``, from
            :func:`arcs.two_sum`), broadcastable to ``xi``; it matters only next to the switching curve.

    Returns:
        A :class:`Solution`; infeasible states have ``feasible == False`` and inf durations, nan inputs give nan.
    """
    xi, v = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(v, dtype=float))
    shape = xi.shape
    # Nothing below writes into xi or v: ravel copies only what is not contiguous (a broadcast input).
    xi, v = np.ravel(xi), np.ravel(v)
    # Masks that are all True or all False in the common case (every state feasible, none near the curve, none nan)
    # are tested once and their np.where passes skipped: on 10^6 states each full pass costs about one np.log1p.

    feasible = in_band(a, a_pos, a_neg, v) & np.isfinite(xi) & np.isfinite(v)
    all_feasible = bool(feasible.all())
    nan_in = np.isnan(xi) | np.isnan(v)
    any_nan = bool(nan_in.any())
    s, acc_b, near, on_curve = _switching(a, a_pos, a_neg, xi, v, xi_lo, shape, feasible)
    any_near = near is not None
    any_on_curve = any_near and bool(on_curve.any())
    if not any_near:
        near = on_curve = np.zeros(xi.shape, dtype=bool)
    right = s > 0.0
    acc1 = np.where(right, a_neg, a_pos)
    acc2 = np.where(right, a_pos, a_neg)
    if any_on_curve:
        # States on the curve take the single arc of their branch.
        acc2 = np.where(on_curve, np.where(v > 0.0, a_neg, a_pos), acc2)
        acc1 = np.where(on_curve, acc2, acc1)
    # Refined states whose first input is their branch's have -G = -s/A1 (see _final_arc_target), from the accurate s.
    refined_target = np.where(near & (acc1 == acc_b), np.maximum(-s / acc1, 0.0), np.nan) if any_near else None

    t1 = np.zeros_like(xi)
    t2 = np.zeros_like(xi)

    # On the curve: t2 = time from v to 0 along the branch, -(1/a)*log1p(a*v/A2).
    if any_on_curve:
        idx = np.flatnonzero(on_curve & feasible)
        t2[idx] = on_curve_time(ARRAY_OPS, a, v[idx], acc2[idx])

    r = -acc2 / acc1
    symmetric = a_pos == -a_neg
    w1 = a * v / acc1
    off = ~on_curve & feasible if any_on_curve or not all_feasible else None  # None: every state
    case1 = w1 > -1.0 if off is None else off & (w1 > -1.0)
    case2 = w1 < -1.0 if off is None else off & (w1 < -1.0)
    # Exactly at the first input's terminal velocity (a < 0): the first arc cruises at constant velocity onto the
    # curve, where the final arc from that velocity takes log1p(1/r)/|a| (the common limit of both equations).
    cruise = w1 == -1.0 if off is None else off & (w1 == -1.0)
    if cruise.any():
        t2[cruise] = _terminal_time(ARRAY_OPS, a, r[cruise])

    idx = np.flatnonzero(case1)
    if idx.size == xi.size:  # every state: the arrays themselves, no gather and scatter
        with np.errstate(invalid="ignore"):
            target = _final_arc_target(ARRAY_OPS, xi, v, acc1, w1)
        if any_near:
            target = np.where(np.isnan(refined_target), target, refined_target)
        t2 = _case1_final_time(a, r, target, symmetric)
    elif idx.size:
        with np.errstate(invalid="ignore"):
            target = _final_arc_target(ARRAY_OPS, xi[idx], v[idx], acc1[idx], w1[idx])
        if any_near:
            target = np.where(np.isnan(refined_target[idx]), target, refined_target[idx])
        t2[idx] = _case1_final_time(a, r[idx], target, symmetric)
    idx = np.flatnonzero(case2)
    if idx.size:  # only a < 0
        t2[idx] = _case2_final_time(a, r[idx], xi[idx], acc1[idx], w1[idx], symmetric)

    t1_off = _first_arc_time(ARRAY_OPS, a, xi, v, acc1, acc2, t2)
    t1 = t1_off if off is None else np.where(off, t1_off, t1)
    if not all_feasible:
        t1 = np.where(feasible, t1, np.inf)
        t2 = np.where(feasible, t2, np.inf)
    if any_nan:
        t1 = np.where(nan_in, np.nan, t1)
        t2 = np.where(nan_in, np.nan, t2)
    return Solution(
        t1=t1.reshape(shape),
        t2=t2.reshape(shape),
        acc1=acc1.reshape(shape),
        acc2=acc2.reshape(shape),
        feasible=feasible.reshape(shape),
    )


def _case1_final_time(a, rr, target, symmetric):
    """Final-arc durations t2 [s] of states below the first input's terminal velocity (``1 + a*v/A1 > 0``), from
    the values ``-G`` [s^2] that K takes at them."""
    if a != 0.0 and symmetric:  # the closed form needs no start or bracket
        with np.errstate(over="ignore", invalid="ignore"):
            return _symmetric_final_time(ARRAY_OPS, a, target)
    root_target = np.sqrt(target)
    guess = _double_integrator_time(ARRAY_OPS, target, rr)
    if a > 0.0:
        lo = guess.copy()
        hi = np.full_like(guess, np.inf)
    elif a < 0.0:
        with np.errstate(over="ignore"):  # |a| tiny: t2c = inf, no bound
            t2c = _terminal_time(ARRAY_OPS, a, rr)  # K -> inf here
        lo = np.zeros_like(guess)
        hi = np.minimum(guess, t2c)
        guess = np.where(guess < t2c, guess, 0.5 * t2c)
    if a != 0.0 and not symmetric and rr.size > 64:
        for r_value in np.unique(rr):
            sel = (rr == r_value) & (target > 0.0)
            if sel.any():
                tab = _table_guess(a, float(r_value), target[sel])
                inside = np.isfinite(tab) & (tab > lo[sel]) & (tab < hi[sel])
                guess[sel] = np.where(inside, tab, guess[sel])
    if a == 0.0:
        return guess
    else:
        # A Newton step below the tolerance is final: the root can sit on an end of the bracket to rounding,
        # where a bisection/expansion step instead would leave T* off by 2x or 3x (a -> 0).
        root = roots.newton(_k_residual(a, rr, root_target), guess, lo, hi, final_small_step=True)
        return np.where(target > 0.0, root, 0.0)


def _case2_final_time(a, rr, xi, acc1, w1, symmetric):
    """Final-arc durations t2 [s] of states beyond the first input's terminal velocity (a < 0)."""
    c2 = _beyond_constant(ARRAY_OPS, a, xi, acc1, w1)
    if symmetric:
        # r = 1: e^(-a*t2) = 1 + sqrt(1 + e^c2), written with logaddexp so large c2 does not overflow.
        return np.logaddexp(0.0, 0.5 * np.logaddexp(0.0, c2)) / -a
    xc, guess = _beyond_start(ARRAY_OPS, rr, c2)
    x = roots.newton(_beyond_residual_array(rr, c2), guess, xc, np.full_like(guess, np.inf), final_small_step=True)
    return x / -a


# --- scalar path ---------------------------------------------------------------------------------------------------
# The same solution as :func:`solve` for one state, on plain floats (the per-tick controller and ``plan()`` call it
# once per state, where numpy's per-call overhead dominates). The formulas are the shared ones above, evaluated with
# arcs.SCALAR_OPS; only the branching and the guards at the domain edges (Python raises where numpy gives inf or nan)
# are written here. Tested elementwise against :func:`solve`.


def curve_position_f(a: float, a_pos: float, a_neg: float, v: float) -> float:
    """Scalar :func:`curve_position`: position [m] of the switching curve, relative to the target, at velocity
    ``v`` [m/s]; ``+inf`` below and ``-inf`` above the feasible velocity band (a > 0)."""
    acc = a_pos if v < 0.0 else a_neg
    w = a * v / acc
    if w <= -1.0:
        return math.inf if v < 0.0 else -math.inf
    return _branch_position(SCALAR_OPS, v, acc, w)


def switching_function_f(a: float, a_pos: float, a_neg: float, xi: float, v: float) -> float:
    """Scalar :func:`switching_function`."""
    return xi - curve_position_f(a, a_pos, a_neg, v)


def refined_s(a: float, acc_b: float, xi: float, xi_lo: float, v: float) -> float:
    """``s = (xi + xi_lo) - Gamma(v)`` [m] with the curve in double-double (:func:`arcs.curve_position_dd`)."""
    g_hi, g_lo = arcs.curve_position_dd(a, acc_b, v)
    hi, lo = arcs.two_sum(xi, -g_hi)
    s = hi + (lo + (xi_lo - g_lo))
    return s if math.isfinite(s) else xi - g_hi  # |Gamma| beyond 2^996: the float value


def solve_one(
    a: float, a_pos: float, a_neg: float, xi: float, v: float, xi_lo: float = 0.0
) -> tuple[float, float, float, float]:
    """``(t1, t2, acc1, acc2)`` for one feasible, finite state; see :func:`solve`. The caller checks feasibility."""
    if a == 0.0:
        found = _double_integrator_one(a, a_pos, a_neg, xi, v)
        if found is not None:
            return found
    return _solve_one(a, a_pos, a_neg, xi, v, xi_lo)


def _double_integrator_one(a, a_pos, a_neg, xi, v):
    """:func:`_solve_one` at a = 0 away from the curve (None next to it) with psi = 1/2 written out: the same
    operations in the same order, so the same bits (tested), without the calls."""
    acc_b = a_pos if v < 0.0 else a_neg
    gamma = v * v / acc_b * 0.5
    s = xi - gamma
    if abs(s) <= NEAR_REL * max(abs(xi), abs(gamma)) * 2.0:
        return None
    acc1, acc2 = (a_neg, a_pos) if s > 0.0 else (a_pos, a_neg)
    r = -acc2 / acc1
    t2 = math.sqrt(2.0 * max(-(xi / acc1 - (v / acc1) ** 2 * 0.5), 0.0) / (r * (1.0 + r)))
    return max((a * xi - v - acc2 * t2) / acc1, 0.0), t2, acc1, acc2


def _solve_one(a, a_pos, a_neg, xi, v, xi_lo):
    ops = SCALAR_OPS
    acc_b = a_pos if v < 0.0 else a_neg
    w_b = a * v / acc_b
    gamma = _branch_position(ops, v, acc_b, w_b)
    s = xi - gamma
    scale = max(abs(xi), abs(gamma))
    refined = abs(s) <= NEAR_REL * scale * (1.0 + 1.0 / (1.0 + w_b))
    if refined:
        s = refined_s(a, acc_b, xi, xi_lo, v)
        if abs(s) <= ON_CURVE_REL * scale:
            acc2 = a_neg if v > 0.0 else a_pos
            return 0.0, on_curve_time(ops, a, v, acc2), acc2, acc2
    acc1, acc2 = (a_neg, a_pos) if s > 0.0 else (a_pos, a_neg)
    r = -acc2 / acc1
    w1 = a * v / acc1
    if w1 > -1.0:
        if refined and acc1 == acc_b:  # -G = -s/A1 there (see _final_arc_target), from the accurate s
            target = max(-s / acc1, 0.0)
        else:
            target = _final_arc_target(ops, xi, v, acc1, w1)
        guess = _double_integrator_time(ops, target, r)
        if a == 0.0 or target == 0.0:
            t2 = guess
        elif a_pos == -a_neg:  # the closed form of the array path (see _symmetric_final_time)
            t2 = _symmetric_final_time(ops, a, target)
        else:
            root_target = math.sqrt(target)

            def fun(t):
                k, num, den = _k_terms(ops, a, r, t)
                sk = math.sqrt(k)
                if den <= 0.0:  # t rounds onto t2c, where K -> inf (a < 0, the root can sit within ulps of it)
                    return math.inf, math.inf
                dk = num / den
                return sk - root_target, (dk / (2.0 * sk) if sk > 0.0 else math.inf)

            if a > 0.0:
                t2 = roots.newton_f(fun, guess, guess, math.inf)
            else:
                t2c = _terminal_time(ops, a, r)
                start = guess if guess < t2c else 0.5 * t2c
                t2 = roots.newton_f(fun, start, 0.0, min(guess, t2c))
    elif w1 == -1.0:  # a < 0, cruising at the first input's terminal velocity (see solve)
        t2 = _terminal_time(ops, a, r)
    else:  # a < 0, faster than the first input's terminal velocity
        c2 = _beyond_constant(ops, a, xi, acc1, w1)
        xc, guess = _beyond_start(ops, r, c2)

        def fun2(x):
            try:
                f, df, _ = _beyond_residual(ops, r, x, c2)
            except ValueError:  # log of r - (1+r)*e^(-x) <= 0: x is at x_c to rounding, the root lies above
                return -math.inf, math.inf
            return f, df

        t2 = roots.newton_f(fun2, guess, xc, math.inf) / -a
    return _first_arc_time(ops, a, xi, v, acc1, acc2, t2), t2, acc1, acc2
