"""T* with a velocity cap and Coulomb friction over arrays of states: :func:`.limits.duration` vectorized.

The plan's structure is the one of :func:`.limits.pieces` (see :mod:`.limits`): a state on the curve takes the
braking arc of its branch; one moving away from the target, or too fast to stop before it, first brakes to rest at
``xi = s``; then, with ``sigma`` the direction of the move, a state beyond the cap brakes back to it and cruises (or
is planned from the cap), one that reaches the cap before the curve accelerates and cruises, and every other state
is the two-arc plan of :func:`.planner.solve` with the friction-shifted accelerations. Each branch is evaluated on
the states that take it, with the same formulas in the same order, and the pieces' durations are added in plan
order, so the result is the scalar one up to the last bits of numpy's transcendental functions against the math
module's (they differ in ~5% of arguments; next to the curve and where t1 comes from a cancelling invariant these
bits are amplified, as between :func:`.planner.solve` and :func:`.planner.solve_one`).

This module does not import :mod:`.limits` (which delegates its ``min_time`` here): the few one-line formulas both
need (the braking branches, the hold acceleration, the branch position, the velocity time) are written again here.
"""

from __future__ import annotations

import math

import numpy as np

from . import arcs, planner
from .arcs import ARRAY_OPS, SCALAR_OPS
from .planner import NEAR_REL, ON_CURVE_REL, on_curve_time, refined_s

# As limits._CAP_SLACK: a velocity this close to the cap (relative) is on it.
_CAP_SLACK = 1e-12
# As limits.pieces: t1 is recomputed (see _first_arc_times) where |A2| exceeds this multiple of |A1|.
_SMALL_FIRST_ACC = 16.0


def min_time(ax, xi, v, xi_lo=None) -> np.ndarray:
    """:func:`.limits.duration` elementwise over broadcast arrays; inf where infeasible, nan where an input is nan.

    Args:
        ax: the axis (a :class:`.limits.LimitAxis`).
        xi, v: position relative to the target [m] and velocity [m/s], broadcastable.
        xi_lo: optional low part [m] of ``xi`` (broadcastable to ``xi``), used next to the curve.
    """
    xi, v = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(v, dtype=float))
    shape = xi.shape
    lo = np.zeros(shape) if xi_lo is None else np.broadcast_to(np.asarray(xi_lo, dtype=float), shape)
    xi, v, lo = np.ravel(xi), np.ravel(v), np.ravel(lo)
    if ax.fric == 0.0 and ax.v_max == math.inf:  # the two-arc plans
        return planner.solve(ax.a, ax.acc_pos, ax.acc_neg, xi, v, lo).duration.reshape(shape)
    bp, bn = ax.acc_pos + ax.fric, ax.acc_neg - ax.fric
    with np.errstate(all="ignore"):
        ok = np.isfinite(xi) & np.isfinite(v) & planner.in_band(ax.a, bp, bn, v)
        out = np.where(np.isnan(xi) | np.isnan(v), np.nan, np.inf)
        # at rest on the target: no piece (and no curve refinement, which every such state would trigger)
        idx = np.flatnonzero(ok & ~((xi == 0.0) & (v == 0.0) & (lo == 0.0)))
        out[ok] = 0.0
        out[idx] = _durations(ax, xi[idx], v[idx], lo[idx])
    return out.reshape(shape)


def _durations(ax, xi, v, lo):
    """T* of feasible, finite states that are not at rest on the target (1-d arrays)."""
    s, acc_b, on_curve = _switching(ax, xi, v, lo)
    t_brake = on_curve_time(ARRAY_OPS, ax.a, v, acc_b)  # the braking arc to rest of v's branch
    brake = ~on_curve & (v != 0.0) & ((s > 0.0) == (v > 0.0))
    t = np.where(on_curve | brake, t_brake, 0.0)
    # after the brake the state is at rest at xi = s (exactly, in double-double where s was refined)
    xi = np.where(brake, s, xi)
    v = np.where(brake, 0.0, v)
    lo = np.where(brake, 0.0, lo)
    for sigma in (1.0, -1.0):
        idx = np.flatnonzero(~on_curve & ((s < 0.0) if sigma > 0.0 else ~(s < 0.0)))
        if idx.size:
            t[idx] = _monotone(ax, sigma, xi[idx], v[idx], lo[idx], s[idx], t[idx])
    return t


def _switching(ax, xi, v, lo):
    """``(s, acc_b, on_curve)`` as :func:`.limits._switching`, elementwise (the refinement next to the curve is a
    loop over the few states there)."""
    a = ax.a
    acc_b = np.where(v < 0.0, ax.acc_pos + ax.fric, ax.acc_neg - ax.fric)
    w_b = a * v / acc_b
    gamma = v * v / acc_b * arcs.psi(w_b)
    s = xi - gamma
    scale = np.maximum(np.abs(xi), np.abs(gamma))
    near = np.flatnonzero(np.abs(s) <= NEAR_REL * scale * (1.0 + 1.0 / (1.0 + w_b)))
    if near.size == 0:
        return s, acc_b, np.zeros(s.shape, dtype=bool)
    for i in near:
        s[i] = refined_s(a, float(acc_b[i]), float(xi[i]), float(lo[i]), float(v[i]))
    on = np.zeros(s.shape, dtype=bool)
    on[near] = np.abs(s[near]) <= ON_CURVE_REL * scale[near]
    s[on] = 0.0
    return s, acc_b, on & (v != 0.0)


def _monotone(ax, sigma, xi, v, lo, s, t):
    """``t`` plus the duration of the move in direction ``sigma`` from ``(xi, v)`` (v is 0 or of sign sigma, or
    beyond the cap): the cap's pieces where they apply, the two-arc plan of :func:`.planner.solve` elsewhere."""
    a, vm = ax.a, ax.v_max
    fs = sigma * ax.fric
    acc1 = (ax.acc_pos if sigma > 0.0 else ax.acc_neg) - fs
    acc2 = (ax.acc_neg if sigma > 0.0 else ax.acc_pos) - fs
    if not math.isfinite(vm):
        return _two_arc(ax, fs, xi, v, lo, t)
    hold = sigma * (ax.fric - a * vm)
    can_hold = ax.acc_neg <= hold <= ax.acc_pos
    cap = sigma * vm
    over = sigma * v > vm * (1.0 + _CAP_SLACK)
    # beyond the cap toward the target: brake back to it (the brake to rest above took the others)
    t = np.where(over, t + _velocity_time(a, acc2, v, cap), t)
    done = np.zeros(t.shape, dtype=bool)
    if can_hold:
        # from the cap a cruise of |s| (the curve's point at the cap is s away)
        length = np.where(over, -sigma * s, 0.0)
        if 1.0 + a * cap / acc1 > 0.0:  # the first input reaches the cap
            # the cruise's length, > 0 exactly when the unconstrained switch velocity is beyond the cap
            g_cap = _branch_f(cap, acc1, a)
            # at the cap exactly (a cruise in progress) x_cap is xi, as in the scalar plan: numpy's psi can differ
            # from the float one in the last bit, and the cruise's length next to the switch would inherit it
            x_cap = xi + (g_cap - np.where(v == cap, g_cap, _branch(v, acc1, a)))
            length = np.where(over, length, sigma * (_branch_f(cap, acc2, a) - x_cap))
            accel = ~over & (length > 0.0) & (sigma * v < vm * (1.0 - _CAP_SLACK))
            t = np.where(accel, t + _velocity_time(a, acc1, v, cap), t)
        done = over | (length > 0.0)
        if done.any():  # then the cruise and the final arc from the curve's point at the cap
            t_final = on_curve_time(SCALAR_OPS, a, cap, acc2)
            t = np.where(done, (t + length / abs(cap)) + t_final, t)
    else:  # the cap cannot be held: planned from the cap
        xi = np.where(over, xi + (_branch_f(cap, acc2, a) - _branch(v, acc2, a)), xi)
        v = np.where(over, cap, v)
        lo = np.where(over, 0.0, lo)
    rest = np.flatnonzero(~done)
    if rest.size:
        t[rest] = _two_arc(ax, fs, xi[rest], v[rest], lo[rest], t[rest])
    return t


def _two_arc(ax, fs, xi, v, lo, t):
    """``t`` plus the two-arc plan with the accelerations shifted by ``-fs`` (friction for the move's sign)."""
    a = ax.a
    sol = planner.solve(a, ax.acc_pos - fs, ax.acc_neg - fs, xi, v, lo)
    t1, t2, a1, a2 = sol.t1, sol.t2, sol.acc1, sol.acc2
    fix = np.flatnonzero((t1 > 0.0) & (np.abs(a2) > _SMALL_FIRST_ACC * np.abs(a1)))
    if fix.size:
        t1 = t1.copy()
        t1[fix] = _first_arc_times(a, a1[fix], xi[fix], v[fix], t1[fix], a2[fix], t2[fix])
    # as in the scalar plan, a first arc is a piece only if t1 > 0 (the recomputed t1 can round below 0)
    return (t + np.where(t1 > 0.0, t1, 0.0)) + t2


def _first_arc_times(a, acc, xi, v, t1, acc2, t2):
    """:func:`.limits._first_arc_time` elementwise: t1 where the first arc's acceleration is small against the
    final arc's (the invariant's error ~eps*|A2*t2|/|A1| is then large). A coast has its time from the position,
    by the same Newton steps; on an unstable axis a non-coast has it from the velocity."""
    x_sw, v_sw = arcs.arc_to_origin(a, acc2, t2)
    coast = np.abs(acc) * t1 < 0.5 * np.abs(v)
    out = t1.copy()
    if a > 0.0:
        fast = ~coast
        out[fast] = _velocity_time(a, acc[fast], v[fast], v_sw[fast])
    active = np.flatnonzero(coast)
    for _ in range(8):
        if active.size == 0:
            break
        x_t, v_t = arcs.arc(a, acc[active], xi[active], v[active], out[active])
        step = (x_t - x_sw[active]) / v_t
        out[active] -= step
        active = active[~(np.abs(step) <= 2e-16 * out[active])]
    return out


def _branch(v, acc, a):
    """``Gamma_A(v) = v^2/A * psi(a*v/A)`` [m] (as :func:`.limits._branch`), arrays."""
    return v * v / acc * arcs.psi(a * v / acc)


def _branch_f(v: float, acc: float, a: float) -> float:
    """:func:`_branch` of one velocity (the cap), on floats as in the scalar plan."""
    return v * v / acc * arcs.psi_f(a * v / acc)


def _velocity_time(a, acc, v0, v1):
    """Time [s] for ``v' = a*v + acc`` to go from v0 to v1 (as :func:`.limits._velocity_time`), arrays."""
    den = acc + a * v0
    d = v1 - v0
    return d / den * arcs.log1p_ratio(a * d / den)


__all__ = ["min_time"]
