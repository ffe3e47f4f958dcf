"""Exact arcs of the third-order axis ``x1' = x2, x2' = a*x2 + c, c' = j`` (``c = b*u`` the input acceleration,
``j = b*du/dt`` constant on a phase).

With the input linear in time the state after ``t`` seconds is, exactly,

    c(t)  = c + j*t
    x2(t) = x2*e^(a t) + c*t*phi1(a t) + j*t^2*phi2(a t)
    x1(t) = x1 + x2*t*phi1(a t) + c*t^2*phi2(a t) + j*t^3*phi3(a t),

with ``phi_k(z) = (e^z - sum_{i<k} z^i/i!)/z^k`` (``phi_k(0) = 1/k!``): the double integrator (a = 0) is the same
code path, and nothing cancels as a -> 0. A negative t runs a phase backward (the tail of a plan is evaluated from
the target at rest). phi1 and phi2 come from :mod:`.arcs`; phi3 cancels like ``eps/z^3`` in its direct form, so its
series runs up to |z| = 1.
"""

from __future__ import annotations

import math

from .arcs import log1p_ratio_f, phi1_f, phi2_f

# 1/(k+3)!, k = 0..24: at |z| <= 1 the first omitted term is below 1/28! ~ 3e-30 of phi3(0) = 1/6.
_PHI3_C = tuple(1.0 / math.factorial(k + 3) for k in range(24, -1, -1))
_PHI3_CUTOFF = 1.0


def phi3_f(z: float) -> float:
    """(e^z - 1 - z - z^2/2)/z^3, with phi3(0) = 1/6; inf where e^z overflows."""
    if abs(z) < _PHI3_CUTOFF:
        out = 0.0
        for c in _PHI3_C:
            out = out * z + c
        return out
    try:
        return (math.expm1(z) - z - 0.5 * z * z) / (z * z * z)
    except OverflowError:
        return math.inf


def propagate(a: float, state: tuple[float, float, float], j: float, t: float) -> tuple[float, float, float]:
    """State ``(x1, x2, c)`` after ``t`` seconds (negative: before) of the phase with input rate ``j``."""
    x1, x2, c = state
    z = a * t
    if z == 0.0:  # the double integrator (or t = 0): the polynomial itself
        return x1 + t * (x2 + t * (0.5 * c + t * j / 6.0)), x2 + t * (c + 0.5 * j * t), c + j * t
    p1, p2 = phi1_f(z), phi2_f(z)
    try:
        grow = math.exp(z)
    except OverflowError:
        grow = math.inf
    v = x2 * grow + c * t * p1 + j * t * t * p2
    x = x1 + x2 * t * p1 + c * t * t * p2 + j * t * t * t * phi3_f(z)
    return x, v, c + j * t


def peak_speed(a: float, start, end, j: float, t: float, from_end: bool = False) -> float:
    """Largest ``|x2|`` over the phase of duration ``t`` >= 0 with rate ``j`` from ``start`` to ``end``.

    The velocity is extremal at the ends or where the acceleration ``s = a*x2 + c`` vanishes; ``s' = a*s + j``, so
    on a ramp s has at most one zero, at ``-(s0/j)*log1p(a*s0/j)/(a*s0/j)``, and on a hold none (``s = s0*e^(a t)``).
    ``from_end``: the interior point is reached backward from ``end`` (a phase of an unstable axis known from its end,
    which a forward run would amplify by ``e^(a t)``).
    """
    best = max(abs(start[1]), abs(end[1]))
    s0 = a * start[1] + start[2]
    if j != 0.0 and s0 != 0.0:
        w = a * s0 / j
        if w > -1.0:
            tau = -(s0 / j) * log1p_ratio_f(w)
            if 0.0 < tau < t:
                inner = propagate(a, end, j, tau - t) if from_end else propagate(a, start, j, tau)
                best = max(best, abs(inner[1]))
    return best
