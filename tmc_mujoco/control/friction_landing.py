"""Two free inputs of a tick sequence on a map with the simulator's dry friction near standstill.

A tick map that carries ``soft`` (:class:`~tmc_mujoco.core.soft_friction.SoftFriction`) is affine in the input only
while the axis slides clear of the friction's unsaturated band (Coulomb's law: the frictionless map with the input
offset of the velocity's sign). Near standstill the acceleration is the constraint's reference ``-r*v`` whatever the
input, so a stop ends later than Coulomb's law says, and an input has no effect on the ticks it spends in the band.

:func:`exact_pair` finds the two free inputs ``(u_a, u_b)`` of the sequence ``u_a``, ``n`` ticks of a fixed input,
``u_b`` that end exactly on a target state of :meth:`~tmc_mujoco.core.discrete.TickMap.advance`: Newton from the
sliding (affine) solutions, in input units (the residual mapped through the sliding map's inverse Jacobian), with
least-squares steps (an input spent in the band has a zero column) projected onto the bounds. The map is piecewise
affine in the two inputs, so the iteration ends once it stays in one piece; clear of the band the sliding solution
is exact and is returned after one evaluation. Where Newton cycles between pieces (a stop whose band falls across
the tick boundary), the pair is bracketed instead: for each ``u_a`` the ``u_b`` that ends at the target's velocity,
then the ``u_a`` that ends at its position.

:func:`landing_ticks` is how many ticks before a planned stop an axis must leave the plan to land exactly on it: the
band weakens the last tick's brake by up to twice the friction, which a binding axis, braking on its bound, cannot
make up in the last two ticks; it brakes on its bound a few ticks earlier instead, and the last two ticks are free.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..core.discrete import TickMap
from ..core.roots import illinois_f

#: Accepted residual, in input units relative to the larger bound: the inputs' own rounding is ~1e-11 of it.
TOL = 1e-9
_ITER = 12
#: Finite-difference step of the Jacobian, relative to the larger bound (exact within one affine piece).
_DU = 1e-7
#: The bracketed roots' width relative to the bounds' span (well inside TOL) and their evaluations at most.
_ROOT_TOL = 1e-13
_ROOT_ITER = 80

Pair = tuple[float, float]


def _final(step: Callable, x: float, v: float, ua: float, middle: tuple[float, int], ub: float) -> tuple[float, float]:
    x, v = step(x, v, ua, 1)
    if middle[1]:
        x, v = step(x, v, middle[0], middle[1])
    return step(x, v, ub, 1)


def exact_pair(tm: TickMap, x: float, v: float, target: Sequence[float], lo: float, hi: float, *,
               middle: tuple[float, int] = (0.0, 0), sigma: float = 0.0,
               guesses: Sequence[Pair] = ()) -> tuple[Pair | None, Pair]:
    """The free inputs of ``u_a``, ``middle`` (input, ticks), ``u_b`` from ``(x, v)`` onto ``target`` (x, v).

    Args:
        tm: the axis's map (with or without ``soft``).
        x, v: the state [m], [m/s].
        target: the state after the sequence.
        lo, hi: the bounds of the free inputs.
        middle: the fixed input between them and its ticks.
        sigma: the velocity's sign the sliding solution assumes (0: no friction offset).
        guesses: further starts, after the sliding solution.

    Returns:
        (the exact pair within the bounds, or None; the sliding pair with sign ``sigma``, unclipped).
    """
    scale = max(abs(lo), abs(hi))
    xt, vt = float(target[0]), float(target[1])

    def slide(s):
        return lambda x_, v_, u_, n_: tm.sliding(x_, v_, u_, n_, s)

    # the sliding map's Jacobian in (u_a, u_b): the same for every sign (friction only shifts the input)
    f0 = _final(slide(sigma), x, v, 0.0, middle, 0.0)
    fa, fb = _final(slide(sigma), x, v, scale, middle, 0.0), _final(slide(sigma), x, v, 0.0, middle, scale)
    j00, j10, j01, j11 = ((fa[0] - f0[0]) / scale, (fa[1] - f0[1]) / scale, (fb[0] - f0[0]) / scale,
                          (fb[1] - f0[1]) / scale)
    det = j00 * j11 - j01 * j10

    def through_inverse(rx, rv):
        return np.array([(j11 * rx - j01 * rv) / det, (j00 * rv - j10 * rx) / det])

    def sliding_pair(s):
        f = f0 if s == sigma else _final(slide(s), x, v, 0.0, middle, 0.0)
        return through_inverse(xt - f[0], vt - f[1])

    def residual(u):  # in input units: the sliding map's inverse applied to the exact map's miss
        xe, ve = _final(tm.advance, x, v, float(u[0]), middle, float(u[1]))
        return through_inverse(xe - xt, ve - vt)

    affine = sliding_pair(sigma)
    # the other regimes' sliding solutions too: the band lies between them
    starts = [np.clip(g, lo, hi) for g in [affine, *(np.asarray(g, dtype=float) for g in guesses),
                                           *(sliding_pair(s) for s in ((-sigma, 0.0) if sigma else ()))]]
    found = next((u for u in starts if np.max(np.abs(residual(u))) <= TOL * scale), None)
    if found is None:
        found = next((u for u in (_newton(residual, g, lo, hi, scale) for g in starts) if u is not None), None)
    slides = _final(slide(sigma), x, v, float(starts[0][0]), middle, float(starts[0][1]))
    if found is None and _final(tm.advance, x, v, float(starts[0][0]), middle, float(starts[0][1])) != slides:
        # the band is in reach (clear of it the exact map is the sliding one, whose solution is out of bounds)
        found = _bracketed(tm, x, v, (xt, vt), lo, hi, middle)
        if found is not None and np.max(np.abs(residual(found))) > TOL * scale:
            found = None
    pair = None if found is None else (float(found[0]), float(found[1]))
    return pair, (float(affine[0]), float(affine[1]))


def _newton(residual, u, lo, hi, scale) -> np.ndarray | None:
    du, best = _DU * scale, math.inf
    for _ in range(_ITER):
        r = residual(u)
        size = float(np.max(np.abs(r)))
        if size <= TOL * scale:
            return u
        if size >= best:  # no progress: a bound holds the solution out, or the band takes the input
            return None
        best = size
        jac = np.column_stack([(residual(u + (du, 0.0)) - r) / du, (residual(u + (0.0, du)) - r) / du])
        u = np.clip(u - np.linalg.lstsq(jac, r, rcond=1e-9)[0], lo, hi)
    return None


def _bracketed(tm: TickMap, x: float, v: float, target, lo: float, hi: float, middle) -> Pair | None:
    """The pair by bracketing, where Newton cycles between the map's pieces: for each ``u_a`` the ``u_b`` whose
    tick ends at the target's velocity (the end velocity is monotone in ``u_b``; the bound nearest to it where
    none does, so the position's miss stays continuous and keeps its sign), and then the ``u_a`` whose end is at
    the target's position; None without a sign change within the bounds."""

    def before_last(ua):
        x1, v1 = tm.advance(x, v, ua, 1)
        return tm.advance(x1, v1, middle[0], middle[1])

    def last_input(ua):
        x1, v1 = before_last(ua)

        def miss_v(ub):
            return tm.advance(x1, v1, ub, 1)[1] - target[1]

        ub = _root(miss_v, lo, hi)
        return ub if ub is not None else min((lo, hi), key=lambda u: abs(miss_v(u)))

    def miss(ua):
        return tm.advance(*before_last(ua), last_input(ua), 1)[0] - target[0]

    ua = _root(miss, lo, hi)
    return None if ua is None else (ua, last_input(ua))


def _root(fun, lo: float, hi: float) -> float | None:
    """A root of ``fun`` on [lo, hi] (Illinois, to rounding), or None without a sign change there."""
    f_lo, f_hi = fun(lo), fun(hi)
    if (f_lo > 0.0) == (f_hi > 0.0):
        return lo if f_lo == 0.0 else (hi if f_hi == 0.0 else None)
    (x_pos, f_pos), (x_neg, f_neg) = ((lo, f_lo), (hi, f_hi)) if f_lo > 0.0 else ((hi, f_hi), (lo, f_lo))
    root, _ = illinois_f(fun, x_pos, f_pos, x_neg, f_neg, xtol=_ROOT_TOL * (hi - lo), max_iter=_ROOT_ITER)
    return root


def landing_ticks(tm: TickMap, states: Sequence[tuple[float, float]], goal: float, bound: float, lo: float,
                  hi: float, sigma: float) -> int:
    """The fewest ticks n >= 2 before a stop from whose planned state ``states[n]`` (at n ticks before the stop)
    the sequence ``u_a``, ``n - 2`` ticks of the braking ``bound``, ``u_b`` lands exactly at ``goal`` at rest, or 2
    if none does (the plan is then followed to its last two ticks, and the landing is late)."""
    for n in range(2, len(states)):
        x, v = states[n]
        pair, _ = exact_pair(tm, x, v, (goal, 0.0), lo, hi, middle=(bound, n - 2), sigma=sigma)
        if pair is not None:
            return n
    return 2


def lost_input(tm: TickMap, v_prev: float, u: float, v: float, lost: float = 0.0) -> tuple[float, float] | None:
    """(input lost, input the frictionless part saw) over a tick of input ``u`` from ``v_prev`` to ``v``, the map
    believed to lose ``lost`` of it (a disturbance observer's estimate): the map's miss in velocity over its own
    sensitivity to the input there (the affine loss while it slides, where it is exact). None where the input has
    less than half its sliding effect (the tick spent in the friction's band: the observer holds its estimate)."""
    u_eff = u - lost
    du = _DU * max(1.0, abs(u_eff))
    v_map = tm.advance(0.0, v_prev, u_eff, 1)[1]
    gain = (tm.advance(0.0, v_prev, u_eff + du, 1)[1] - v_map) / du
    if not abs(gain) >= 0.5 * abs(tm.delta):
        return None
    sigma = 1.0 if v_map + v_prev > 0.0 else -1.0  # the sign it slid with, for the frictionless part's input
    return lost + (v_map - v) / gain, u - sigma * tm.friction_offset


__all__ = ["TOL", "exact_pair", "landing_ticks", "lost_input"]
