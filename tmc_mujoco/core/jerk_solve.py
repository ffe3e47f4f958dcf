"""The switch times of the rate-limited minimum-time plan, in the frame where the move's velocity peak is positive.

Coordinates: ``xi = x1 - target``, ``v = x2``, ``c = b*u`` (input acceleration, ``c in [lo, hi]``, ``lo < 0 < hi``),
``|dc/dt| <= J = |b|*R``; the plan ends at ``(0, 0, 0)``. The caller mirrors the problem (``xi, v, c -> -xi, -v,
-c``, ``[lo, hi] -> [-hi, -lo]``) for the other direction and keeps the faster feasible plan.

The minimum principle for ``x' = A x + B w`` (``w = dc/dt``) gives the rate's costate ``l3 = k1 + k2*t + k3*e^(-a t)``
(``k3*t^2`` in place of the exponential at a = 0): a Chebyshev system, so l3 has at most two zeros and the rate is
``+J, -J, +J`` with holds where c meets a bound and a cruise where the velocity meets the cap. In this frame:

* **peak family**: ramp up (t1), hold at hi (t2), ramp down (t3), hold at lo (t6), ramp up to 0 (t7);
* **cruise family**: the same with a cruise at ``v = V``, ``c = -a*V`` between two down ramps (t3, t5).

The unknowns are two durations, ``p = t1 + t2`` (the drive pulse) and ``q = t6 + t7`` (the brake), never velocities.
``a*xi - v`` changes at the rate ``-c``, so the area ``integral(c) = a*xi0 - v0`` is one condition, exact and
algebraic in the phase durations: it gives q from p in closed form (a square root on the ramp, linear on the hold).
The remaining condition, the position, is a scalar residual in p, solved by a bracketed root (Illinois) on a
geometric scan of p. With a cap each half is a monotone scalar root of its own (reach V with ``c = -a*V``, and stop
from there) and the cruise takes the rest of the distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import roots
from .jerk_arcs import peak_speed, propagate

RAMP, HOLD, CRUISE = "ramp", "hold", "cruise"
_SCAN = tuple(2.0**k for k in range(-45, 9))  # the pulse scan, in units of the problem's time scale
_ITER = 200


@dataclass(frozen=True)
class Problem:
    """One direction's problem: axis ``a``, rate bound ``jerk`` = J, bounds ``lo < 0 < hi`` on c, cap (inf: none)."""

    a: float
    jerk: float
    lo: float
    hi: float
    start: tuple[float, float, float]
    cap: float

    @property
    def scale(self) -> float:
        """A duration [s] of the move's size: every phase duration is a modest multiple of it."""
        xi, v, c = (abs(s) for s in self.start)
        acc = min(self.hi, -self.lo)
        j = self.jerk
        return max(self.hi / j, -self.lo / j, c / j, math.sqrt(v / j), math.cbrt(xi / j), math.sqrt(xi / acc),
                   v / acc, abs(self.a) * xi / acc)


@dataclass(frozen=True)
class Segment:
    """A phase in the solver's frame: rate ``j`` for ``t`` seconds; a hold or a cruise keeps c at ``level``."""

    j: float
    t: float
    kind: str
    level: float | None = None


@dataclass(frozen=True)
class Solution:
    """A candidate plan: ``head`` runs forward from the start, ``tail`` backward from the target at rest."""

    head: tuple[Segment, ...]
    tail: tuple[Segment, ...]

    @property
    def duration(self) -> float:
        return math.fsum(s.t for s in self.head + self.tail)


def run_forward(a: float, state, segments):
    """The start state of each segment and the state after the last, run forward from ``state``."""
    starts = []
    for s in segments:
        if s.level is not None and s.t > 0.0:
            state = (state[0], state[1], s.level)
        starts.append(state)
        state = propagate(a, state, s.j, s.t)
    return starts, state


def run_backward(a: float, segments):
    """The start state of each segment, run backward from the target at rest."""
    state = (0.0, 0.0, 0.0)
    starts = []
    for s in reversed(segments):
        state = propagate(a, state, s.j, -s.t)
        if s.level is not None and s.t > 0.0:
            state = (state[0], state[1], s.level)
        starts.append(state)
    return starts[::-1]


def _pulse(pr: Problem, p: float):
    """``(t1, t2, c_peak)`` of the drive pulse of duration p: a ramp up to hi, then a hold there."""
    t_up = (pr.hi - pr.start[2]) / pr.jerk
    if p < t_up:
        return p, 0.0, pr.start[2] + pr.jerk * p
    return t_up, p - t_up, pr.hi


def _brake(pr: Problem, q: float):
    """``(t6, t7, c_low)`` of the brake of duration q: a hold at lo (if q is long enough), then the ramp up to 0."""
    t_dn = -pr.lo / pr.jerk
    if q < t_dn:
        return 0.0, q, -pr.jerk * q
    return q - t_dn, t_dn, pr.lo


def _brake_for_area(pr: Problem, area: float) -> float:
    """The brake duration q whose part of ``integral(c)`` (``-c_low^2/J + lo*t6``) is ``area`` <= 0."""
    full = -pr.lo * pr.lo / pr.jerk
    if area >= full:
        return math.sqrt(-area / pr.jerk)
    return -pr.lo / pr.jerk + (area - full) / pr.lo


def _head(pr: Problem, t1: float, t2: float, t3: float):
    return (Segment(pr.jerk, t1, RAMP), Segment(0.0, t2, HOLD, pr.hi), Segment(-pr.jerk, t3, RAMP))


def _tail(pr: Problem, t6: float, t7: float):
    return (Segment(0.0, t6, HOLD, pr.lo), Segment(pr.jerk, t7, RAMP))


def _peak_candidate(pr: Problem, p: float):
    """``(residual, solution)`` of the peak family for pulse p, or None where no brake meets the area condition.

    The residual is the gap in position where the head (run forward) meets the tail (run backward from the
    target): the two halves are each run in the direction their own end is known.
    """
    xi0, v0, c0 = pr.start
    t1, t2, c_peak = _pulse(pr, p)
    head_area = (2.0 * c_peak * c_peak - c0 * c0) / (2.0 * pr.jerk) + pr.hi * t2
    brake_area = (pr.a * xi0 - v0) - head_area
    if not brake_area <= 0.0:
        return None
    t6, t7, c_low = _brake(pr, _brake_for_area(pr, brake_area))
    t3 = (c_peak - c_low) / pr.jerk
    if t3 < 0.0:
        return None
    sol = Solution(_head(pr, t1, t2, t3), _tail(pr, t6, t7))
    _, meet = run_forward(pr.a, pr.start, sol.head)
    back = run_backward(pr.a, sol.tail)[0]
    return meet[0] - back[0], sol


def _peak_family(pr: Problem) -> list[Solution]:
    """Every peak-family solution the scan of p isolates.

    The residual exists only where a brake meets the area condition (and the down ramp is not negative); where the
    scan crosses the edge of that set, the edge itself (found by bisection) joins the scan: a root often lies just
    inside it (a start that needs almost no brake).
    """
    scale = pr.scale
    t_up = (pr.hi - pr.start[2]) / pr.jerk

    def res(p):
        got = _peak_candidate(pr, p)
        return math.nan if got is None else got[0]

    grid = sorted({0.0, t_up, *(scale * k for k in _SCAN)})
    values = [res(p) for p in grid]
    scan = []
    for k, (p, f) in enumerate(zip(grid, values, strict=True)):
        if k and math.isnan(f) != math.isnan(values[k - 1]):
            scan.append(_edge(res, grid[k - 1], p))
        scan.append((p, f))
    found = []
    for (p0, f0), (p1, f1) in zip(scan, scan[1:], strict=False):
        if f1 == 0.0:
            found.append(p1)
        elif math.isfinite(f0) and math.isfinite(f1) and (f0 > 0.0) != (f1 > 0.0) and f0 != 0.0:
            (xp, fp), (xn, fn) = ((p1, f1), (p0, f0)) if f1 > 0.0 else ((p0, f0), (p1, f1))
            found.append(roots.illinois_f(res, xp, fp, xn, fn, max_iter=_ITER)[0])
    if scan and scan[0][1] == 0.0:
        found.append(scan[0][0])
    return [got[1] for got in map(lambda p: _peak_candidate(pr, p), found) if got is not None]


def _edge(res, x0: float, x1: float):
    """``(x, res(x))`` at the edge of the set where ``res`` is defined (not nan), between x0 and x1 (one in it, one
    not), on its defined side, by bisection to adjacent floats."""
    inside, outside = (x0, x1) if not math.isnan(res(x0)) else (x1, x0)
    while True:
        mid = 0.5 * (inside + outside)
        if mid in (inside, outside):
            return inside, res(inside)
        if math.isnan(res(mid)):
            outside = mid
        else:
            inside = mid


def _monotone_root(fun, lo: float, scale: float):
    """Least ``x >= lo`` with ``fun(x) = 0`` for an increasing ``fun`` (None if ``fun(lo) > 0`` or no sign change
    up to ``lo + 2^8*scale``)."""
    f_lo = fun(lo)
    if f_lo > 0.0:
        return None
    if f_lo == 0.0:
        return lo
    prev = (lo, f_lo)
    for k in _SCAN:
        x = lo + scale * k
        f = fun(x)
        if f >= 0.0:
            return roots.illinois_f(fun, x, f, prev[0], prev[1], max_iter=_ITER)[0] if f > 0.0 else x
        prev = (x, f)
    return None


def _cruise_family(pr: Problem) -> list[Solution]:
    """The cruise-family solution at ``v = cap``, if the cap is reached; empty otherwise."""
    cap = pr.cap
    level = -pr.a * cap
    if not (math.isfinite(cap) and pr.lo < level < pr.hi):
        return []
    c0 = pr.start[2]

    def head(p):
        t1, t2, c_peak = _pulse(pr, p)
        return _head(pr, t1, t2, max((c_peak - level) / pr.jerk, 0.0))

    def tail(q):
        t6, t7, c_low = _brake(pr, q)
        return (Segment(-pr.jerk, max((level - c_low) / pr.jerk, 0.0), RAMP),) + _tail(pr, t6, t7)

    scale = pr.scale
    p = _monotone_root(lambda p: run_forward(pr.a, pr.start, head(p))[1][1] - cap,
                       max((level - c0) / pr.jerk, 0.0), scale)
    q = _monotone_root(lambda q: run_backward(pr.a, tail(q))[0][1] - cap, max(-level / pr.jerk, 0.0), scale)
    if p is None or q is None:
        return []
    h, t = head(p), tail(q)
    meet = run_forward(pr.a, pr.start, h)[1]
    gap = run_backward(pr.a, t)[0][0] - meet[0]
    if gap < 0.0:
        return []
    return [Solution(h + (Segment(0.0, gap / cap, CRUISE, level),), t)]


def solutions(pr: Problem) -> list[Solution]:
    """The candidates of both families, with zero-length segments dropped, that keep the cap (checked per phase)."""
    out = []
    for sol in _peak_family(pr) + _cruise_family(pr):
        sol = Solution(tuple(s for s in sol.head if s.t > 0.0), tuple(s for s in sol.tail if s.t > 0.0))
        if keeps_cap(pr, sol):
            out.append(sol)
    return out


def keeps_cap(pr: Problem, sol: Solution) -> bool:
    """Whether ``|v| <= cap`` on every phase (to a relative 1e-12, the rounding of the cruise's own velocity).

    Each half is checked in the direction it was solved in: the head forward, the tail from its ends backward.
    """
    if not math.isfinite(pr.cap):
        return True
    heads, meet = run_forward(pr.a, pr.start, sol.head)
    tails = run_backward(pr.a, sol.tail)
    top = 0.0
    for st, end, s in zip(heads, heads[1:] + [meet], sol.head, strict=True):
        top = max(top, abs(st[1]) if s.kind == CRUISE else peak_speed(pr.a, st, end, s.j, s.t))
    for st, end, s in zip(tails, tails[1:] + [(0.0, 0.0, 0.0)], sol.tail, strict=True):
        top = max(top, peak_speed(pr.a, st, end, s.j, s.t, from_end=True))
    return top <= pr.cap * (1.0 + 1e-12)
