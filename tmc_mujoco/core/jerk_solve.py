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
algebraic in the phase durations: it gives q from p, and p from q, in closed form (a square root on a ramp, linear
on a hold). The remaining condition, the position, is a scalar residual, solved by a bracketed root (Illinois) on
geometric scans of p and of q (each well conditioned where the other is not). With a cap each half is a monotone
scalar root of its own (reach V with ``c = -a*V``, and stop from there) and the cruise takes the rest of the
distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import roots
from .jerk_arcs import peak_speed, propagate

RAMP, HOLD, CRUISE = "ramp", "hold", "cruise"
# The scan of a duration runs in factors of 2 from 2^-20 of the shortest of the problem's time scales to 2^8 of the
# longest: every phase duration lies between (a phase much shorter than every scale does not change the move).
_BELOW, _ABOVE = 20, 8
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
    def time_scales(self) -> list[float]:
        """The problem's nonzero time scales [s]: ramp times, the time to cover the distance or to stop from the
        speed at either bound or the rate, the cruise at a terminal velocity ``|a|*|xi|/A``."""
        xi, v, c = (abs(s) for s in self.start)
        acc = min(self.hi, -self.lo)
        j = self.jerk
        return [s for s in (self.hi / j, -self.lo / j, c / j, math.sqrt(v / j), math.cbrt(xi / j),
                            math.sqrt(xi / acc), v / acc, abs(self.a) * xi / acc) if s > 0.0]

    @property
    def scan(self) -> tuple[float, ...]:
        """Durations [s] in factors of 2 over the time scales."""
        scales = self.time_scales
        lo = math.floor(math.log2(min(scales))) - _BELOW
        hi = math.ceil(math.log2(max(scales))) + _ABOVE
        return tuple(2.0**k for k in range(lo, hi + 1))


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


def _pulse_for_area(pr: Problem, area: float, rising: bool):
    """``(t1, t2, c_peak)`` of a drive pulse whose part of ``integral(c)`` (``(2*c_peak^2 - c0^2)/(2J) + hi*t2``) is
    ``area``, or None. That part falls while c_peak < 0, so a start with c0 < 0 has a second, ``rising=False``, pulse
    that peaks below 0."""
    c0 = pr.start[2]
    sq = (2.0 * pr.jerk * area + c0 * c0) / 2.0
    if sq < 0.0:
        return None
    c_peak = math.sqrt(sq) if rising else -math.sqrt(sq)
    if c_peak < c0:
        return None
    if c_peak <= pr.hi:
        return (c_peak - c0) / pr.jerk, 0.0, c_peak
    return (pr.hi - c0) / pr.jerk, (area - (2.0 * pr.hi * pr.hi - c0 * c0) / (2.0 * pr.jerk)) / pr.hi, pr.hi


def _peak_candidate(pr: Problem, pulse, brake):
    """``(residual, solution)`` of the peak family for a pulse ``(t1, t2, c_peak)`` and a brake ``(t6, t7, c_low)``,
    or None where either is missing or the down ramp between them would be negative.

    The residual is the gap in position where the head (run forward) meets the tail (run backward from the
    target): the two halves are each run in the direction their own end is known.
    """
    if pulse is None or brake is None:
        return None
    (t1, t2, c_peak), (t6, t7, c_low) = pulse, brake
    t3 = (c_peak - c_low) / pr.jerk
    if t3 < 0.0:
        return None
    sol = Solution(_head(pr, t1, t2, t3), _tail(pr, t6, t7))
    _, meet = run_forward(pr.a, pr.start, sol.head)
    back = run_backward(pr.a, sol.tail)[0]
    gap = meet[0] - back[0]
    # a candidate far from the root can overflow (a long brake run backward on a damped axis): not defined there
    return (gap, sol) if math.isfinite(gap) else None


def _areas(pr: Problem):
    """The area condition ``head + brake = a*xi0 - v0`` and the two parts as functions of their durations."""
    xi0, v0, c0 = pr.start
    total = pr.a * xi0 - v0

    def head(pulse):
        return (2.0 * pulse[2] * pulse[2] - c0 * c0) / (2.0 * pr.jerk) + pr.hi * pulse[1]

    def brake(b):
        return -b[2] * b[2] / pr.jerk + pr.lo * b[0]

    return total, head, brake


def _peak_family(pr: Problem) -> list[Solution]:
    """Every peak-family solution the scans isolate: of the pulse p (the brake from the area condition), and of the
    brake q (the pulse from it, both branches). Each scan is well conditioned where the other is not: a far target
    on a damped axis has a pulse of ~|a|*xi/A seconds and a brake of a few 1/|a|, whose window of existence is far
    narrower than a step of the p scan; an unstable axis near its band edge has it the other way round.
    """
    total, head_area, brake_area = _areas(pr)

    def by_pulse(p):
        pulse = _pulse(pr, p)
        rest = total - head_area(pulse)
        return _peak_candidate(pr, pulse, _brake(pr, _brake_for_area(pr, rest)) if rest <= 0.0 else None)

    def by_brake(rising):
        def cand(q):
            brake = _brake(pr, q)
            return _peak_candidate(pr, _pulse_for_area(pr, total - brake_area(brake), rising), brake)
        return cand

    grids = (sorted({0.0, (pr.hi - pr.start[2]) / pr.jerk, *pr.scan}), sorted({0.0, -pr.lo / pr.jerk, *pr.scan}))
    out = []
    for cand, grid in ((by_pulse, grids[0]), (by_brake(True), grids[1]), (by_brake(False), grids[1])):
        res = _residual(cand)
        for x in _scan_roots(res, grid):
            got = cand(x)
            if got is not None:
                out.append(got[1])
    return out


def _residual(cand):
    """The residual of a candidate function, nan where it has none."""
    def res(x):
        got = cand(x)
        return math.nan if got is None else got[0]
    return res


def _scan_roots(res, grid) -> list[float]:
    """The roots of ``res`` (nan where undefined) isolated by its sign changes on ``grid``, each solved by a bracketed
    root to adjacent floats. Where the grid crosses the edge of the set where res is defined, the edge itself
    (found by bisection) joins the scan: a root often lies just inside it (a start that needs almost no brake)."""
    values = [res(x) for x in grid]
    scan = []
    for k, (x, f) in enumerate(zip(grid, values, strict=True)):
        if k and math.isnan(f) != math.isnan(values[k - 1]):
            scan.append(_edge(res, grid[k - 1], x, roots.EPS * grid[1]))
        scan.append((x, f))
    found = [x for x, f in scan[:1] if f == 0.0]
    for (x0, f0), (x1, f1) in zip(scan, scan[1:], strict=False):
        if f1 == 0.0:
            found.append(x1)
        elif math.isfinite(f0) and math.isfinite(f1) and (f0 > 0.0) != (f1 > 0.0) and f0 != 0.0:
            (xp, fp), (xn, fn) = ((x1, f1), (x0, f0)) if f1 > 0.0 else ((x0, f0), (x1, f1))
            found.append(roots.illinois_f(res, xp, fp, xn, fn, max_iter=_ITER)[0])
    return found


def _edge(res, x0: float, x1: float, floor: float):
    """``(x, res(x))`` at the edge of the set where ``res`` is defined (not nan), between x0 and x1 (one in it, one
    not), on its defined side, by bisection to a few ulps (or to ``floor`` [s], next to 0)."""
    inside, outside = (x0, x1) if not math.isnan(res(x0)) else (x1, x0)
    while abs(outside - inside) > max(4.0 * roots.EPS * max(abs(inside), abs(outside)), floor):
        mid = 0.5 * (inside + outside)
        if math.isnan(res(mid)):
            outside = mid
        else:
            inside = mid
    return inside, res(inside)


def _monotone_root(fun, lo: float, scan):
    """Least ``x >= lo`` with ``fun(x) = 0`` for an increasing ``fun`` (None if ``fun(lo) > 0`` or no sign change
    up to ``lo`` plus the longest of the durations ``scan``)."""
    f_lo = fun(lo)
    if f_lo > 0.0:
        return None
    if f_lo == 0.0:
        return lo
    prev = (lo, f_lo)
    for k in scan:
        x = lo + k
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

    scan = pr.scan
    p = _monotone_root(lambda p: run_forward(pr.a, pr.start, head(p))[1][1] - cap,
                       max((level - c0) / pr.jerk, 0.0), scan)
    q = _monotone_root(lambda q: run_backward(pr.a, tail(q))[0][1] - cap, max(-level / pr.jerk, 0.0), scan)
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
