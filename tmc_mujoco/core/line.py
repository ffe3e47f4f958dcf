"""Exact time-optimal motion along a straight line, rest to rest (or from a path speed ``v0`` to rest).

Along ``p(s) = p0 + s*d`` (unit ``d``, ``s in [0, L]``) with path speed ``v = s' >= 0``, axis i with
``x_i'' = a_i x_i' + b_i u_i - F_i sgn(x_i')`` (dry friction ``F_i = |b_i| coulomb_i``) and ``x_i = p0_i + s d_i``
moves with ``sgn(x_i') = sgn(d_i)`` while v > 0, so ``v' = a_i v + (b_i u_i - F_i sgn(d_i)) / d_i`` and

    v' in [a_i v + lo_i, a_i v + hi_i],    (lo_i, hi_i) = sorted(b_i u_min_i / d_i, b_i u_max_i / d_i) - F_i/|d_i|

(an axis with ``d_i = 0`` holds and bounds nothing): friction opposes accelerating and helps braking, whatever the
sign of b_i. The admissible ``v'`` lies between the lower envelope
``Lo(v) = max_i (a_i v + lo_i)`` (convex) and the upper one ``Up(v) = min_i (a_i v + hi_i)`` (concave): both piecewise
linear in v with breakpoints at fixed speeds, and on each piece the path is a constant-input arc of one axis (the
*binding* one) in closed form, ``s'' = a s' + c``.

The optimum. The path is a one-dimensional system ``s'' in [Lo(s'), Up(s')]``: the fastest profile accelerates on
``Up`` from the start until it meets the curve of states that brake to rest at L on ``Lo``, and follows that curve.
Both curves are monotone in the phase plane, so ``G(w) = F(w) + D(w)`` (the distance to accelerate to speed w plus
the distance to brake from it) is increasing and the switch is the one root of ``G(w) = L``; a path-speed cap
``min_i v_max_i/|d_i|`` reached before it inserts a cruise. ``Up`` has at most one positive root (a damped binding
axis's terminal speed) and ``Lo`` at most one (an unstable axis, a_i > 0, cannot brake from above
``-lo_i/a_i``): both make G infinite there, so the root always lies below them; an unstable axis adds exactly that
brake-speed limit and nothing else. Near such a root an arc lingers at an equilibrium speed and solving for the
switch *speed* loses all precision, so the switch is solved for the *duration* of the lingering arc (the accelerating
one below a terminal speed, the braking one below a brake-speed limit) by safeguarded Newton, to machine precision.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleStateError, InvalidParameter
from . import roots
from .arcs import arc
from .checks import T_MAX, T_MIN
from .line_arcs import (
    ACCELERATE,
    BRAKE,
    CRUISE,
    arc_time,
    dist_down,
    dist_up,
    switch_on_accel,
    switch_on_brake,
)

_EPS = roots.EPS


@dataclass(frozen=True)
class LineArc:
    """One piece of a line profile: ``s'' = a*s' + acc`` for ``duration`` seconds (a constant-input arc).

    Attributes:
        kind: ``"accelerate"`` (on the upper envelope), ``"cruise"`` (at the path-speed cap) or ``"brake"``.
        axis: index of the binding axis (its input sits on a bound), or of the speed-capped axis when cruising.
        a: drift of the path speed [1/s].
        acc: path acceleration at zero speed [m/s^2] (0 when cruising, where ``a`` is 0 too).
        t0: start time [s]; duration: [s].
        s0, v0: path position [m] and speed [m/s] at the start; s1, v1: at the end.
    """

    kind: str
    axis: int
    a: float
    acc: float
    t0: float
    duration: float
    s0: float
    v0: float
    s1: float
    v1: float


def _envelope(lines: list[tuple[float, float, int]], upper: bool, v_stop: float):
    """Pieces ``(w0, w1, a, c, axis)`` of ``min`` (upper) or ``max`` of the lines ``a*v + c`` on ``[0, v_stop)``, cut
    at the envelope's root (where it stops accelerating, or braking) if that comes first; and that root (inf if
    none)."""
    sign = 1.0 if upper else -1.0
    # at v = 0 the smallest c binds (upper); ties go to the line that stays lowest for v > 0: the smallest a
    cur = min(lines, key=lambda ln: (sign * ln[1], sign * ln[0]))
    pieces, w0, root = [], 0.0, math.inf
    while True:
        a, c, i = cur
        nxt, w1 = None, v_stop
        for ln in lines:
            if sign * ln[0] < sign * a:
                w = (ln[1] - c) / (a - ln[0])
                if w0 < w < w1 or (w == w1 and nxt is not None and sign * ln[0] < sign * nxt[0]):
                    nxt, w1 = ln, w
        if sign * a < 0.0 and -c / a < w1:  # the envelope crosses zero on this piece
            root = -c / a
            pieces.append((w0, root, a, c, i))
            return pieces, root
        pieces.append((w0, w1, a, c, i))
        if nxt is None:
            return pieces, root
        cur, w0 = nxt, w1


def _piece_at(pieces, v: float):
    for p in pieces:
        if v < p[1]:
            return p
    return pieces[-1]


@dataclass(frozen=True)
class LinePlan:
    """The time-optimal motion along a line from ``start`` to ``goal``.

    Attributes:
        axes: the axis models.
        start, goal: end points [m], one coordinate per axis.
        length: L [m]; direction: unit d, one entry per axis.
        v0: path speed at the start [m/s] (0: from rest).
        v_peak: the highest path speed [m/s]; v_cap: the path-speed cap [m/s] (inf without velocity limits).
        arcs: the pieces in time order.
    """

    axes: tuple
    start: tuple[float, ...]
    goal: tuple[float, ...]
    length: float
    direction: tuple[float, ...]
    v0: float
    v_peak: float
    v_cap: float
    arcs: tuple[LineArc, ...]

    @property
    def duration(self) -> float:
        """T [s]: the minimum time along the line."""
        return self.arcs[-1].t0 + self.arcs[-1].duration if self.arcs else 0.0

    def path_at(self, t):
        """Path position s [m], speed v [m/s] and acceleration [m/s^2] at time(s) ``t`` [s]; shape ``t.shape + (3,)``.

        Braking arcs are evaluated backward from their end, so ``path_at(duration)`` is exactly ``(L, 0, 0)``.
        """
        t = np.asarray(t, dtype=float)
        out = np.empty(t.shape + (3,))
        out[..., 0], out[..., 1], out[..., 2] = self.length, 0.0, 0.0
        if not self.arcs:
            return out
        out[..., 0] = np.where(t < 0.0, 0.0, out[..., 0])
        out[..., 1] = np.where(t < 0.0, self.v0, out[..., 1])
        for arc_ in self.arcs:
            tau = t - arc_.t0
            sel = (tau >= 0.0) & (tau < arc_.duration)
            if not sel.any():
                continue
            if arc_.kind == BRAKE:  # backward from the arc's end
                s, v = arc(arc_.a, arc_.acc, arc_.s1, arc_.v1, tau[sel] - arc_.duration)
            else:
                s, v = arc(arc_.a, arc_.acc, arc_.s0, arc_.v0, tau[sel])
            out[sel, 0], out[sel, 1] = s, v
            out[sel, 2] = arc_.a * v + arc_.acc
        return out

    def state_at(self, t):
        """Per-axis position [m] and velocity [m/s] at time(s) ``t`` [s], exactly on the line; shape
        ``t.shape + (n_axes, 2)``. Positions are taken from the nearer end point, so the goal is exact at the end."""
        p = self.path_at(t)
        s, v = p[..., 0:1], p[..., 1:2]
        d = np.asarray(self.direction)
        start, goal = np.asarray(self.start), np.asarray(self.goal)
        x = np.where(s <= 0.5 * self.length, start + s * d, goal - (self.length - s) * d)
        return np.stack([x, v * d], axis=-1)

    def acceleration_at(self, t):
        """Per-axis acceleration [m/s^2] at time(s) ``t`` [s]: the path acceleration of the arc that runs then
        (``path_at``'s third column) along the direction; shape ``t.shape + (n_axes,)``; 0 at rest."""
        return self.path_at(t)[..., 2:3] * np.asarray(self.direction)

    def control_at(self, t):
        """Per-axis input u (above the hold) that keeps the axes on the line at time(s) ``t`` [s]; shape
        ``t.shape + (n_axes,)``: ``u_i = (d_i (v' - a_i v) + F_i sgn(d_i)) / b_i`` while moving, with
        ``F_i = |b_i| coulomb_i``, on a bound for the binding axis; 0 at rest (where friction holds the axis)."""
        p = self.path_at(t)
        v, dv = p[..., 1:2], p[..., 2:3]
        d = np.asarray(self.direction)
        a = np.array([ax.a for ax in self.axes])
        b = np.array([ax.b for ax in self.axes])
        fric = np.array([ax.friction_acc for ax in self.axes]) * np.sign(d)
        u = (d * (dv - a * v) + np.where((v > 0.0) | (dv != 0.0), fric, 0.0)) / b
        lo = np.array([ax.u_min for ax in self.axes])
        hi = np.array([ax.u_max for ax in self.axes])
        return np.clip(u, lo, hi)  # rounding only: the plan is admissible


def path_lines(axes: Sequence, direction: Sequence[float]):
    """The bounds of each moving axis along ``direction``: ``[(a_i, lo_i, hi_i, i)]`` and the path-speed cap [m/s].

    Raises:
        InfeasibleStateError: an axis whose dry friction is at least its push along the line (it cannot start).
    """
    out, cap = [], math.inf
    for i, (ax, di) in enumerate(zip(axes, direction, strict=True)):
        if di == 0.0:
            continue
        # moving along d, the axis's velocity has the sign of d_i, so friction is the constant -F_i*sgn(d_i)
        fric = ax.friction_acc / abs(di)
        e1, e2 = ax.acc_neg / di, ax.acc_pos / di
        lo, hi = min(e1, e2) - fric, max(e1, e2) - fric
        if not hi > 0.0:
            raise InfeasibleStateError(f"axis {i}: its friction {fric * abs(di)!r} m/s^2 is not below its push "
                                       f"{(hi + fric) * abs(di)!r} m/s^2 along the line: it cannot start")
        out.append((ax.a, lo, hi, i))
        cap = min(cap, ax.v_max / abs(di))
    return out, cap


def _points(axes, start, goal):
    n = len(axes)
    try:
        p0 = tuple(float(x) for x in start)
        p1 = tuple(float(x) for x in goal)
    except (TypeError, ValueError):
        raise InvalidParameter(f"start and goal must be sequences of numbers [m], got {start!r} and {goal!r}") from None
    if n == 0 or len(p0) != n or len(p1) != n:
        raise InvalidParameter(f"start and goal need one coordinate per axis ({n} axes), got {len(p0)} and {len(p1)}")
    if not all(map(math.isfinite, p0 + p1)):
        raise InvalidParameter(f"start and goal must be finite, got {p0!r} and {p1!r}")
    return p0, p1


def plan_line(axes: Sequence, start: Sequence[float], goal: Sequence[float], v0: float = 0.0) -> LinePlan:
    """The exact time-optimal straight-line move from ``start`` to ``goal`` (at rest at the goal).

    Args:
        axes: one :class:`~tmc_mujoco.core.axis.AxisModel` per coordinate (with its velocity cap ``v_max`` [m/s]
            and dry friction ``friction_acc`` [m/s^2]).
        start, goal: points [m], one coordinate per axis.
        v0: path speed at the start [m/s], >= 0 (0: rest to rest; a re-plan from a moving state).

    Returns:
        A :class:`LinePlan`; zero duration when ``start == goal`` and ``v0 == 0``.

    Raises:
        InvalidParameter: mismatched lengths, non-finite points, a negative or non-finite ``v0``, durations outside
            the representable range (as :meth:`~tmc_mujoco.core.axis.AxisModel.plan`).
        InfeasibleStateError: ``v0`` at or above the highest speed the line admits, or too fast to stop by the goal;
            a moving axis whose friction is not below its push along the line.
    """
    axes = tuple(axes)
    p0, p1 = _points(axes, start, goal)
    v0 = float(v0)
    if not (math.isfinite(v0) and v0 >= 0.0):
        raise InvalidParameter(f"v0 must be a finite path speed >= 0 [m/s], got {v0!r}")
    delta = [g - s for s, g in zip(p0, p1, strict=True)]
    length = math.hypot(*delta)
    if length == 0.0:
        if v0 != 0.0:
            raise InfeasibleStateError(f"start equals goal but v0 = {v0!r} m/s: no line to brake along")
        return LinePlan(axes, p0, p1, 0.0, tuple(0.0 for _ in axes), 0.0, 0.0, math.inf, ())
    d = tuple(x / length for x in delta)
    _check_scale(axes, p0, p1, delta, d, v0)
    bounds, cap = path_lines(axes, d)
    up, v_term = _envelope([(a, hi, i) for a, lo, hi, i in bounds], True, cap)
    down, v_brake = _envelope([(a, lo, i) for a, lo, hi, i in bounds], False, cap)
    v_top = min(cap, v_term, v_brake)
    if not v0 < v_top and not (v0 == cap < min(v_term, v_brake)):
        raise InfeasibleStateError(f"v0 = {v0!r} m/s is not below the line's highest admissible path speed "
                                   f"{v_top!r} m/s")
    arcs_ = _solve(up, down, v0, v_top, cap, length)
    if not arcs_[-1].t0 + arcs_[-1].duration <= T_MAX:  # a cruise at a low cap or terminal speed
        _refuse(p0, p1, 0.0, arcs_[-1].t0 + arcs_[-1].duration)
    v_peak = max(max(a_.v0, a_.v1) for a_ in arcs_)
    return LinePlan(axes, p0, p1, length, d, v0, v_peak, cap, arcs_)


def _check_scale(axes, p0, p1, delta, d, v0) -> None:
    """Refuse a line whose durations fall outside the axes' representable range (docs/limits.md): along the
    line, axis i moves ``delta_i`` with the path acceleration ``b_i u_i / d_i``, so its durations scale as its own
    move of ``delta_i`` (``sqrt(|delta_i|/|A_i|)``, ``|v_i|/|A_i|``, ``|a_i delta_i|/|A_i|``, as
    ``AxisModel.plan`` checks); the binding (slowest) axis sets the plan's scale."""
    low = high = 0.0
    for ax, di, ui in zip(axes, delta, d, strict=True):
        if ui != 0.0:
            small, large = sorted((ax.acc_pos, -ax.acc_neg))
            x, v = abs(di), v0 * abs(ui)
            low = max(low, math.sqrt(x / large), v / large)
            high = max(high, math.sqrt(x / small), v / small, abs(ax.a) * x / small)
    if not (low >= T_MIN and high <= T_MAX):
        _refuse(p0, p1, low, high)


def _refuse(p0, p1, low: float, high: float):
    found = f"T ~ {high:.3g} s, too large" if not high <= T_MAX else f"T ~ {low:.3g} s, too small"
    raise InvalidParameter(f"line from {p0!r} to {p1!r}: {found} to plan in double precision (durations from "
                           f"{T_MIN:.2g} s to {T_MAX:.2g} s are representable: they enter the solver squared)")


def switching_curves(plan: LinePlan, speeds) -> tuple[np.ndarray, np.ndarray]:
    """The two curves of the (s, v) phase plane: the path position [m] at which accelerating from the start on the
    upper envelope reaches each speed [m/s], and from which braking on the lower envelope stops at L; inf at and
    beyond an envelope's root (a terminal speed, a brake-speed limit) and beyond the cap."""
    bounds, cap = path_lines(plan.axes, plan.direction)
    up, v_term = _envelope([(a, hi, i) for a, lo, hi, i in bounds], True, cap)
    down, v_brake = _envelope([(a, lo, i) for a, lo, hi, i in bounds], False, cap)
    v_top = min(cap, v_term, v_brake)
    cum_up = _cumulative(up, plan.v0, v_top, True)
    cum_dn = _cumulative(down, 0.0, v_top, False)
    acc, brk = [], []
    for w in np.asarray(speeds, dtype=float).ravel():
        ok = plan.v0 <= w < v_top
        acc.append(_accel_from(up, cum_up, plan.v0, w) if ok else math.inf)
        brk.append(plan.length - _brake_from(down, cum_dn, w) if 0.0 <= w < v_top else -math.inf)
    return np.array(acc), np.array(brk)


def _cumulative(pieces, v0: float, v_top: float, up: bool):
    """Breakpoint speeds in ``(v0, v_top)`` with the distance [m] and time [s] from ``v0`` (up) or to rest (down)."""
    out, dist, time = [], 0.0, 0.0
    start = v0 if up else 0.0
    for w0, w1, a, c, _ in pieces:
        if w1 <= start:
            continue
        lo = max(w0, start)
        hi = min(w1, v_top)
        if hi <= lo or math.isinf(hi):
            break
        t = arc_time(a, c, lo, hi) if up else arc_time(a, c, hi, lo)
        if math.isinf(t):  # the envelope's root: the distance there is infinite
            out.append((hi, math.inf, math.inf))
            break
        dist += dist_up(a, c, lo, t) if up else dist_down(a, c, lo, t)
        time += t
        out.append((hi, dist, time))
        if hi >= v_top:
            break
    return out


def _solve(up, down, v0, v_top, cap, length):
    cum_up = _cumulative(up, v0, v_top, True)
    cum_dn = _cumulative(down, 0.0, v_top, False)
    d_v0 = _brake_from(down, cum_dn, v0)
    if d_v0 > length * (1.0 + 4.0 * _EPS):
        raise InfeasibleStateError(f"v0 = {v0!r} m/s needs {d_v0!r} m to stop, more than the line's {length!r} m")
    # merged breakpoints: the root of G lies in one interval, with one accelerating and one braking piece
    speeds = sorted({v0} | {w for w, _, _ in cum_up} | {w for w, _, _ in cum_dn if w > v0})
    speeds = [w for w in speeds if v0 <= w <= v_top]
    if speeds[-1] < v_top:
        speeds.append(v_top)

    def g_at(w):
        if w >= v_top and v_top < cap:
            return math.inf
        fu = _accel_from(up, cum_up, v0, w)
        return fu + _brake_from(down, cum_dn, w)

    if d_v0 >= length:  # brake at once
        return _assemble(up, down, cum_up, cum_dn, v0, v0, 0.0, None, length)
    if v_top == cap and g_at(cap) <= length:
        cruise = length - g_at(cap)
        return _assemble(up, down, cum_up, cum_dn, v0, cap, cruise, None, length)
    k = 0
    while k + 2 < len(speeds) and g_at(speeds[k + 1]) <= length:
        k += 1
    w0, w1 = speeds[k], speeds[k + 1]
    pu, pd = _piece_at(up, w0), _piece_at(down, w0)
    base_up = _accel_from(up, cum_up, v0, w0)
    base_dn = _brake_from(down, cum_dn, w0)
    if w1 == v_top and v_top == v_brake_of(down) and v_top < v_term_of(up):
        v_peak, last = switch_on_brake(pu, pd, w0, w1, base_up, base_dn, length)
    else:
        v_peak, last = switch_on_accel(pu, pd, w0, w1, base_up, base_dn, length)
    return _assemble(up, down, cum_up, cum_dn, v0, v_peak, 0.0, last, length)


def v_brake_of(down) -> float:
    a, c = down[-1][2], down[-1][3]
    return -c / a if a > 0.0 and down[-1][1] == -c / a else math.inf


def v_term_of(up) -> float:
    a, c = up[-1][2], up[-1][3]
    return -c / a if a < 0.0 and up[-1][1] == -c / a else math.inf


def _accel_from(up, cum_up, v0, w) -> float:
    """Distance [m] accelerating from v0 to w on the upper envelope."""
    best, lo = 0.0, v0
    for hi, dist, _ in cum_up:
        if hi <= w:
            best, lo = dist, hi
    if w > lo:
        _, _, a, c, _ = _piece_at(up, lo)
        best += dist_up(a, c, lo, arc_time(a, c, lo, w))
    return best


def _brake_from(down, cum_dn, w) -> float:
    """Distance [m] braking from w to rest on the lower envelope."""
    best, lo = 0.0, 0.0
    for hi, dist, _ in cum_dn:
        if hi <= w:
            best, lo = dist, hi
    if w > lo:
        _, _, a, c, _ = _piece_at(down, lo)
        best += dist_down(a, c, lo, arc_time(a, c, w, lo))
    return best


def _assemble(up, down, cum_up, cum_dn, v0, v_peak, cruise, last, length) -> tuple[LineArc, ...]:
    """The arcs: accelerate on ``up`` from v0 to v_peak, cruise ``cruise`` metres, brake on ``down`` to rest at L.

    ``last = (kind, w0, duration)``: the solved duration of the arc that reaches v_peak from the breakpoint speed
    w0 (used as it is: recomputing it from v_peak loses it where the arc lingers near an equilibrium speed).
    """
    arcs_, t, s = [], 0.0, 0.0
    for w0, w1, a, c, i in up:
        lo, hi = max(w0, v0), min(w1, v_peak)
        if hi <= lo:
            continue
        if last is not None and last[0] == ACCELERATE and w0 <= last[1] < w1:
            dt = arc_time(a, c, lo, last[1]) + last[2]
        else:
            dt = arc_time(a, c, lo, hi)
        ds = dist_up(a, c, lo, dt)
        arcs_.append(LineArc(ACCELERATE, i, a, c, t, dt, s, lo, s + ds, hi))
        t, s = t + dt, s + ds
    if cruise > 0.0:
        i = _piece_at(up, v_peak)[4]
        arcs_.append(LineArc(CRUISE, i, 0.0, 0.0, t, cruise / v_peak, s, v_peak, s + cruise, v_peak))
        t, s = t + cruise / v_peak, s + cruise
    brake, r = [], 0.0  # built from the goal backward: r is the distance left
    for w0, w1, a, c, i in down:
        lo, hi = w0, min(w1, v_peak)
        if hi <= lo:
            break
        if last is not None and last[0] == BRAKE and w0 <= last[1] < w1:
            dt = arc_time(a, c, last[1], lo) + last[2]
        else:
            dt = arc_time(a, c, hi, lo)
        dr = dist_down(a, c, lo, dt)
        brake.append((i, a, c, dt, r + dr, hi, r, lo))
        r += dr
    for i, a, c, dt, r_start, hi, r_end, lo in reversed(brake):
        arcs_.append(LineArc(BRAKE, i, a, c, t, dt, length - r_start, hi, length - r_end, lo))
        t += dt
    return tuple(arcs_)
