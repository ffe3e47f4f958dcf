"""A 50-digit phase-plane reference for the minimum time along a straight line, written for the tests only.

It shares nothing with ``tmc_mujoco.core.line``: no arcs in time, no Newton, no switch-duration unknowns. Along
``p0 + s·d`` (unit d, s in [0, L]) with path speed v = s' > 0, axis i (``x'' = a x' + b u - F sgn(x')``,
``F = |b|·coulomb``) admits

    v' in a_i v + [min(b u_min, b u_max)/d_i, max(...)/d_i] - F_i/|d_i|

so the path obeys ``Lo(v) <= v' <= Up(v)`` with ``Up = min_i(...)``, ``Lo = max_i(...)``, and ``v <= V =
min_i v_max_i/|d_i|``. In the phase plane (s, v) the fastest profile rises on ``dv/ds = Up(v)/v`` from v0 and falls
on ``dv/ds = Lo(v)/v`` to rest at L; they meet at the speed w where the distances add up to L,

    F(w) + D(w) = L,   F(w) = ∫_{v0}^{w} v dv / Up(v),   D(w) = ∫_0^{w} v dv / (-Lo(v)),

(or they are joined by a cruise at V if F(V) + D(V) <= L), and T = ∫ dv/Up + ∫ dv/(-Lo) (+ the cruise). Up and Lo are
piecewise linear in v with breakpoints at the pairwise intersections of the lines, so each integral is a sum of
exact per-piece integrals (``∫ dv/(αv+β)`` and ``∫ v dv/(αv+β)``), evaluated in 50-digit decimal arithmetic; w is
found by bisection to 1e-40. Outside its domain (a start that cannot accelerate, a speed at or above a terminal or
brake-speed limit, a start too fast to stop in L) it raises :class:`OutsideDomain`.
"""

from __future__ import annotations

from decimal import Decimal, localcontext

DIGITS = 50


class OutsideDomain(ValueError):
    pass


def _D(x) -> Decimal:
    return Decimal(float(x))


def _lines(axes, d, upper: bool):
    """(alpha, beta) of each moving axis's bound line of v' (upper or lower), in Decimal."""
    out = []
    for (a, b, u_min, u_max, _v_max, coulomb), di in zip(axes, d, strict=True):
        if di == 0:
            continue
        push = sorted((_D(b) * _D(u_min) / di, _D(b) * _D(u_max) / di))
        fric = abs(_D(b)) * _D(coulomb) / abs(di)
        out.append((_D(a), (push[1] if upper else push[0]) - fric))
    return out


def _envelope(lines, upper: bool, v: Decimal) -> tuple[Decimal, Decimal]:
    vals = [(al * v + be, al, be) for al, be in lines]
    _, al, be = min(vals) if upper else max(vals)
    return al, be


def _breaks(lines, v_hi: Decimal) -> list[Decimal]:
    pts = set()
    for i, (a1, b1) in enumerate(lines):
        for a2, b2 in lines[i + 1:]:
            if a1 != a2:
                v = (b2 - b1) / (a1 - a2)
                if 0 < v < v_hi:
                    pts.add(v)
    return sorted(pts)


def _piece_integrals(al: Decimal, be: Decimal, v1: Decimal, v2: Decimal) -> tuple[Decimal, Decimal]:
    """(∫ dv/(al v + be), ∫ v dv/(al v + be)) over [v1, v2], exactly (the integrand keeps one sign there)."""
    if al == 0:
        return (v2 - v1) / be, (v2 * v2 - v1 * v1) / (2 * be)
    ratio = (al * v2 + be) / (al * v1 + be)
    if ratio <= 0:
        raise OutsideDomain("a piece reaches its equilibrium speed")
    lg = ratio.ln()
    return lg / al, (v2 - v1) / al - be / (al * al) * lg


def _integrals(lines, upper: bool, v1: Decimal, v2: Decimal) -> tuple[Decimal, Decimal]:
    """(time, distance) to go from speed v1 to v2 (v1 <= v2) on Up (upper) or, reversed, to brake on -Lo."""
    sign = 1 if upper else -1
    t = s = Decimal(0)
    edges = [v1, *[v for v in _breaks(lines, v2) if v > v1], v2]
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        if hi <= lo:
            continue
        al, be = _envelope(lines, upper, (lo + hi) / 2)
        dt, ds = _piece_integrals(sign * al, sign * be, lo, hi)
        t, s = t + dt, s + ds
    return t, s


def _first_root(lines, upper: bool, v_hi: Decimal) -> Decimal:
    """The smallest speed in (0, v_hi] where Up (Lo) reaches 0, or v_hi if none."""
    edges = [Decimal(0), *_breaks(lines, v_hi), v_hi]
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        al, be = _envelope(lines, upper, (lo + hi) / 2)
        if al != 0:
            r = -be / al
            if lo <= r <= hi:
                return r
    return v_hi


def line_time(axes, start, goal, v0: float = 0.0) -> float:
    """T* along the straight line from ``start`` (path speed ``v0``) to ``goal`` at rest.

    Args:
        axes: per axis ``(a, b, u_min, u_max, v_max or None, coulomb)``.
        start, goal: points [m]; v0: the path speed at the start [m/s] (>= 0, along the line).
    """
    with localcontext() as ctx:
        ctx.prec = DIGITS
        delta = [_D(g) - _D(s) for s, g in zip(start, goal, strict=True)]
        length = sum(x * x for x in delta).sqrt()
        if length == 0:
            return 0.0
        d = [x / length for x in delta]
        up, lo = _lines(axes, d, True), _lines(axes, d, False)
        caps = [_D(ax[4]) / abs(di) for ax, di in zip(axes, d, strict=True) if di != 0 and ax[4] is not None]
        big = Decimal(10) ** 30
        cap = min(caps) if caps else big
        v0 = _D(v0)
        if v0 > cap:
            raise OutsideDomain("the start is faster than the path-speed cap")
        up_0 = min(al * v0 + be for al, be in up)
        if up_0 <= 0 and not (v0 == cap and v0 > 0):
            raise OutsideDomain("the start cannot accelerate")
        if max(be for _, be in lo) >= 0:
            raise OutsideDomain("some axis cannot brake at rest")
        v_term = _first_root(up, True, big)
        v_brake = _first_root(lo, False, big)
        if v0 >= min(v_term, v_brake) and v0 > 0:
            raise OutsideDomain("the start is at or beyond a terminal or brake-speed limit")

        def brake(w):
            return _integrals(lo, False, Decimal(0), w)

        def rise(w):
            return _integrals(up, True, v0, w)

        tb0, db0 = brake(v0)
        if db0 > length:
            raise OutsideDomain("the start is too fast to stop within the line")
        v_lim = min(cap, v_term, v_brake)
        if v_lim == cap and cap < min(v_term, v_brake):
            tr, dr = rise(cap) if cap > v0 else (Decimal(0), Decimal(0))
            tb, db = brake(cap)
            if dr + db <= length:
                return float(tr + (length - dr - db) / cap + tb)
        lo_w, hi_w = v0, v_lim
        for _ in range(200):
            mid = (lo_w + hi_w) / 2
            try:
                g = rise(mid)[1] + brake(mid)[1]
            except OutsideDomain:
                g = big
            if g > length:
                hi_w = mid
            else:
                lo_w = mid
            if hi_w - lo_w <= Decimal(10) ** -40 * hi_w:
                break
        w = lo_w
        return float(rise(w)[0] + brake(w)[0])


def path_time(axes, waypoints) -> float:
    """T* through ``waypoints`` at rest at each: the sum of the segments' line times."""
    return sum(line_time(axes, p, q) for p, q in zip(waypoints[:-1], waypoints[1:], strict=True))
