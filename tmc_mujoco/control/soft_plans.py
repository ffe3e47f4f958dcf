"""Tick plans on a map with the simulator's dry friction near standstill: the free pair, exactly.

The exact law's tick plans (:class:`~tmc_mujoco.control.exact.ExactSampled`) end with two free inputs, a 2x2 linear
solve on an affine map. On a map that carries the simulator's regularized friction law
(:attr:`TickMap.soft <tmc_mujoco.core.discrete.TickMap>`) the end state is only piecewise affine in them: the sliding
solution is where the exact one starts from, and Newton (finite-difference Jacobian, projected onto the bounds)
settles in a few iterations once it stays in one piece.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import roots
from ..core.discrete import TickMap

__all__ = ["Sliding", "free_pair", "refine_pair", "stop_input"]

_ITER = 12  # Newton iterations per start


def refine_pair(tm: TickMap, xi, v, block1, block2, guesses, lo, hi, tol, bounds):
    """(u_a, u_b) of the sequence ``block1`` (input, ticks), u_a, ``block2``, u_b that ends at the target (0, 0)
    exactly on ``tm``, within [lo, hi], to ``tol`` (position, velocity); None if no start converges.

    Starts: each of ``guesses`` (sliding solutions, clipped to the bounds), the first with the landing input that
    stops the axis from where it leads, and either block's input for u_a (the switching tick often rides one).
    ``bounds`` are the input bounds the landing input is searched in."""
    x1, w1 = tm.advance(xi, v, *block1)

    def end(ua, ub):
        x, w = tm.advance(x1, w1, ua, 1)
        x, w = tm.advance(x, w, block2[0], block2[1])
        return np.array(tm.advance(x, w, ub, 1))

    def stop(ua):
        x, w = tm.advance(x1, w1, ua, 1)
        return stop_input(tm, *tm.advance(x, w, block2[0], block2[1]), *bounds)

    tol = np.asarray(tol, dtype=float)
    du = 1e-7 * max(abs(lo), abs(hi))
    guesses = [(min(max(g[0], lo), hi), min(max(g[1], lo), hi)) for g in guesses if g is not None]
    starts = [lambda g=g: g for g in guesses] + [lambda g=g: (g[0], stop(g[0])) for g in guesses[:1]] + \
        [lambda: (block1[0], stop(block1[0])), lambda: (block2[0], stop(block2[0]))]
    for start in (make() for make in starts):
        u, best = np.array(start), math.inf
        for _ in range(_ITER):
            f = end(*u)
            if np.all(np.abs(f) <= tol):
                return float(u[0]), float(u[1])
            size = float(np.max(np.abs(f) / tol))
            if size > 0.5 * best:  # not converging (a bound, or a piece where an input has no effect)
                break
            best = size
            jac = np.column_stack([(end(u[0] + du, u[1]) - f) / du, (end(u[0], u[1] + du) - f) / du])
            if not abs(np.linalg.det(jac)) > 0.0:
                break
            # projected onto the bounds: a plan that rides a bound for its free tick has its solution there
            u = np.clip(u - np.linalg.solve(jac, f), lo, hi)
    return None


def stop_input(tm: TickMap, xi, v, lo, hi) -> float:
    """The input in [lo, hi] whose tick ends at rest from (xi, v) on ``tm`` (bracketed root in u; the bound nearer
    to it where none brackets one)."""

    def v_end(u):
        return tm.advance(xi, v, u, 1)[1]

    f_lo, f_hi = v_end(lo), v_end(hi)
    if f_lo == 0.0 or f_hi == 0.0 or (f_lo > 0.0) == (f_hi > 0.0):
        return lo if abs(f_lo) <= abs(f_hi) else hi
    (u_pos, s_pos), (u_neg, s_neg) = ((lo, f_lo), (hi, f_hi)) if f_lo > 0.0 else ((hi, f_hi), (lo, f_lo))
    u, _ = roots.illinois_f(v_end, u_pos, s_pos, u_neg, s_neg, rtol=4e-16, bisect=True, max_iter=200)
    return u


def free_pair(tm, gp, gv, xi, v, first, n1, second, n2):
    """(u_a, u_b) of the sequence n1 x first, u_a, n2 x second, u_b that ends at the target on an affine map ``tm``
    (a 2x2 linear solve: the final state is affine in the two free inputs), or None if they do not determine it."""
    x, w = tm.advance(xi, v, first, n1)
    x, w = tm.advance(x, w, 0.0, 1)
    x, w = tm.advance(x, w, second, n2)
    fx, fv = tm.advance(x, w, 0.0, 1)  # final state with u_a = u_b = 0
    ga_x, ga_v = tm.propagate(gp, gv, n2 + 1)  # effect of u_a on the final state
    det = ga_x * gv - ga_v * gp
    if det == 0.0:
        return None
    return (-fx * gv + fv * gp) / det, (-ga_x * fv + ga_v * fx) / det


class Sliding:
    """A tick map seen sliding with one velocity sign: ``advance`` is :meth:`TickMap.sliding` (affine in u)."""

    def __init__(self, tm: TickMap, sigma: float):
        self._tm, self._sigma = tm, sigma
        self.propagate = tm.propagate

    def advance(self, x, v, u, n):
        return self._tm.sliding(x, v, u, n, self._sigma) if n else (x, v)
