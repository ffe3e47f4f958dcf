"""A 60-digit reference for the minimum time T* of ``x1' = x2, x2' = a*x2 + A``, written for the tests only.

Independent of the package's planner: no durations equation, no Newton, no phi/psi functions. The first arc is
followed in time with the explicit solution of the ODE, and the switch is the instant where it meets the switching
curve (the set of states that reach the target on the final arc), found by bisection in t1. The final arc's
duration is the time to bring the switch velocity to 0. With 60 digits the cancellations of these forms as a -> 0
(terms of size 1/a^2) cost at most 2*log10(1/a) digits, far above double precision for |a| >= 1e-12.

For a = 0 the double integrator's closed form is used (and is checked against the bisection in the tests).
"""

from __future__ import annotations

from decimal import Decimal, localcontext
from fractions import Fraction

PREC = 60


def D(x) -> Decimal:
    """The exact binary value of a float (or an int / Decimal) as a Decimal."""
    return x if isinstance(x, Decimal) else Decimal(float(x)) if not isinstance(x, int) else Decimal(x)


def _arc(a: Decimal, acc: Decimal, x: Decimal, v: Decimal, t: Decimal) -> tuple[Decimal, Decimal]:
    """Explicit solution of x' = v, v' = a v + acc after time t."""
    if a == 0:
        return x + v * t + acc * t * t / 2, v + acc * t
    e = (a * t).exp()
    c = v + acc / a
    return x + c * (e - 1) / a - acc * t / a, c * e - acc / a


def curve(a: Decimal, a_pos: Decimal, a_neg: Decimal, v: Decimal) -> Decimal | None:
    """Position of the switching curve at velocity v: the final arc under A (A_pos for v < 0, A_neg for v > 0)
    that ends at the origin, x(v) = integral_0^v w/(a w + A) dw. None where the arc never reaches v (a > 0,
    outside the band)."""
    acc = a_pos if v < 0 else a_neg
    if a == 0:
        return v * v / (2 * acc)
    arg = 1 + a * v / acc
    if arg <= 0:
        return None
    return v / a - acc / (a * a) * arg.ln()


def _final_time(a: Decimal, acc: Decimal, vs: Decimal) -> Decimal:
    """Time for v' = a v + acc to go from vs to 0."""
    if a == 0:
        return -vs / acc
    return -(1 + a * vs / acc).ln() / a


def _s(a, a_pos, a_neg, x, v):
    """Switching function x - curve(v), with +-inf (as +-1e999) outside the band."""
    g = curve(a, a_pos, a_neg, v)
    if g is None:
        return Decimal("-1e999") if v < 0 else Decimal("1e999")
    return x - g


def min_time_double_integrator(a_pos, a_neg, xi, v) -> Decimal:
    """Closed form for a = 0 (asymmetric bounds): switch velocity from x_first(vs) = curve(vs)."""
    with localcontext() as ctx:
        ctx.prec = PREC
        a_pos, a_neg, xi, v = map(D, (a_pos, a_neg, xi, v))
        s = _s(Decimal(0), a_pos, a_neg, xi, v)
        if s == 0:
            return _final_time(Decimal(0), a_pos if v < 0 else a_neg, v)
        a1, a2 = (a_neg, a_pos) if s > 0 else (a_pos, a_neg)
        # xi + (vs^2 - v^2)/(2 A1) = vs^2/(2 A2)
        vs2 = (v * v / (2 * a1) - xi) / (1 / (2 * a1) - 1 / (2 * a2))
        vs = vs2.sqrt()
        vs = -vs if a2 > 0 else vs  # the A_pos branch has v < 0
        return (vs - v) / a1 + (0 - vs) / a2


def min_time(a, a_pos, a_neg, xi, v, digits: int = 45) -> Decimal:
    """T* from (xi, v) to the origin, to ``digits`` significant digits of t1 (bisection)."""
    with localcontext() as ctx:
        ctx.prec = PREC
        a, a_pos, a_neg, xi, v = map(D, (a, a_pos, a_neg, xi, v))
        s0 = _s(a, a_pos, a_neg, xi, v)
        if s0 == 0:
            return _final_time(a, a_pos if v < 0 else a_neg, v)
        a1, a2 = (a_neg, a_pos) if s0 > 0 else (a_pos, a_neg)
        sign0 = s0 > 0

        def s_at(t):
            x, w = _arc(a, a1, xi, v, t)
            return _s(a, a_pos, a_neg, x, w)

        lo, hi = Decimal(0), Decimal(1)
        while (s_at(hi) > 0) == sign0:
            lo, hi = hi, 2 * hi
            if hi > Decimal("1e12"):
                raise ArithmeticError("no crossing of the switching curve")
        tol = Decimal(10) ** (-digits)
        while hi - lo > tol * hi:
            mid = (lo + hi) / 2
            sm = s_at(mid)
            if sm == 0:
                lo = hi = mid
                break
            if (sm > 0) == sign0:
                lo = mid
            else:
                hi = mid
        t1 = (lo + hi) / 2
        _, vs = _arc(a, a1, xi, v, t1)
        return t1 + _final_time(a, a2, vs)


def on_curve_state(a, a_pos, a_neg, v, rel_offset) -> tuple[float, float]:
    """A float state (xi, v) whose position is ``rel_offset`` (relative) off the switching curve at velocity v."""
    with localcontext() as ctx:
        ctx.prec = PREC
        g = curve(D(a), D(a_pos), D(a_neg), D(v))
        return float(g * (1 + D(rel_offset))), float(v)


def exact_series(coef, z: float, terms: int) -> float:
    """``sum_{k < terms} coef(k) z^k`` in exact rational arithmetic (``coef(k)`` a Fraction), rounded once."""
    zf, total, p = Fraction(z), Fraction(0), Fraction(1)
    for k in range(terms):
        total += coef(k) * p
        p *= zf
    return float(total)


#: Arcs (a [1/s], acc [m/s^2], x1 [m], x2 [m/s], t [s]) the arc tests check against the explicit solution: each
#: sign of a, a ~ 0, and t < 0 (backwards in time).
ARC_CASES = [
    (0.0, 1.0, 0.0, 0.0, 2.0),
    (0.0, -3.0, 1.5, 2.0, 1.3),
    (-2.0, 4.0, 0.3, -1.0, 3.0),
    (-10.0, -0.5, 10.0, 7.0, 2.5),
    (1.0, 6.0, -3.0, 5.0, 0.7),
    (3.0, -2.0, 1.0, 0.5, 1.2),
    (1e-9, 1.0, -1.0, 0.2, 4.0),
    (0.7, 1.0, 2.0, -1.0, -1.5),
]
