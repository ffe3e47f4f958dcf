"""Minimum time with a velocity cap and Coulomb friction: ``x2' = a*x2 + b*u - F*sgn(x2)``, ``|x2| <= v_max``.

``F = |b|*coulomb`` [m/s^2] is the friction deceleration (``coulomb`` in units of u, the friction force over the
actuator gear). At rest the axis sticks while ``|b*u| <= F``; the bounds move it (``|b*u_max|, |b*u_min| > F``).

Structure, and why it is exact. Coordinates are relative to the target (``xi = x1 - target``, ``v = x2``);
``A_pos > 0 > A_neg`` are the extreme accelerations ``b*u``.

* While the velocity keeps its sign ``sigma``, friction is the constant ``-sigma*F`` added to the input's
  acceleration, so every arc is the closed-form constant-input arc of :mod:`.arcs` with ``A = b*u - sigma*F``. The
  states that reach the target braking with an extreme input form the switching curve; its branch for ``v > 0``
  brakes with ``A_neg - F``, the one for ``v < 0`` with ``A_pos + F`` (friction helps braking), so it is the
  frictionless curve of :func:`.planner.curve_position` with these two accelerations.
* Time is ``T = integral dx/|v|`` along a monotone path, and the extreme input maximises ``d|v|/dx = a*sigma +
  (sigma*b*u - F)/|v|`` pointwise, so (comparison of solutions) no admissible path is faster at any position than
  the one that accelerates with the extreme input from the start, none is faster than the braking branch into the
  target, and none is faster than ``v_max``. The pointwise minimum of the three is admissible (the cap is held with
  ``b*u_hold = sigma*(F - a*v_max)`` where that lies within the bounds), so it is the optimum: accelerate, cruise at
  ``sigma*v_max`` if the acceleration arc reaches it before the curve, brake along the curve.
* A state moving away from the target, or too fast to stop before it (``s*v > 0`` with ``s = xi - Gamma(v)``),
  first brakes with the extreme input of its branch; that is the branch's own acceleration, so it comes to rest at
  exactly ``xi = s`` after the branch's time from v to rest. From rest the move is the monotone one above; the input
  is the same across v = 0 (one arc, split into two closed-form pieces because friction changes sign there).
* A state faster than the cap (``|v| > v_max``, after a disturbance) moving toward the target with room to spare
  (``s*v <= 0``) brakes with the extreme input back to ``|v| = v_max`` (the fastest way back into the constraint),
  then follows the optimum from there: a cruise of length ``|s|`` when the cap can be held, the monotone plan
  otherwise. If ``s*v > 0`` it brakes to rest as above (braking only lowers |v|).

So every plan is at most five pieces: [brake to rest or to the cap], [accelerate], [cruise], final arc, of which
the monotone part is solved by :func:`.planner.solve_one` with the friction-shifted accelerations. Each piece is a
closed form; the switching function is refined in double-double next to the curve as in :mod:`.planner`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import limits_array, planner
from .arcs import SCALAR_OPS, log1p_ratio_f, phi2_f, psi_f
from .planner import NEAR_REL, ON_CURVE_REL, on_curve_time, refined_s

# A velocity this close to the cap (relative) is on it: a cruise measured tick by tick sits there to rounding.
_CAP_SLACK = 1e-12


class Piece(NamedTuple):
    """One constant-input piece of a plan.

    Attributes:
        start: start time [s] from the plan's start.
        duration: its length [s].
        u: the input (an extreme bound, or the hold input of a cruise).
        x0: start state ([m], [m/s]), absolute position.
        acc: acceleration along the piece [m/s^2]: ``b*u - |b|*coulomb*sgn(v)`` (0 on a cruise).
        kind: ``"bang"``, ``"cruise"`` or ``"final"`` (the braking arc along the switching curve).
    """

    start: float
    duration: float
    u: float
    x0: tuple[float, float]
    acc: float
    kind: str = "bang"

    @property
    def end(self) -> float:
        """End time [s] from the plan's start."""
        return self.start + self.duration


def braking_accelerations(acc_pos: float, acc_neg: float, fric: float) -> tuple[float, float]:
    """``(A_pos + F, A_neg - F)`` [m/s^2]: the switching curve's branches for ``v < 0`` and ``v > 0``."""
    return acc_pos + fric, acc_neg - fric


def hold_acceleration(a: float, fric: float, v_max: float, sigma: float) -> float:
    """``b*u_hold`` [m/s^2] that keeps the velocity at ``sigma*v_max``: ``sigma*(F - a*v_max)``."""
    return sigma * (fric - a * v_max)


def _branch(v: float, acc: float, a: float) -> float:
    """``Gamma_A(v) = v^2/A * psi(a*v/A)`` [m]: the position, relative to where it stops, of a state moving at v
    under A (``integral_0^v w/(a*w + A) dw``); valid for either sign of A while ``1 + a*v/A > 0``."""
    return v * v / acc * psi_f(a * v / acc)


def _velocity_time(a: float, acc: float, v0: float, v1: float) -> float:
    """Time [s] for ``v' = a*v + acc`` to go from v0 to v1: ``log1p(a*d/(acc + a*v0))/a``, d = v1 - v0."""
    den = acc + a * v0
    d = v1 - v0
    return d / den * log1p_ratio_f(a * d / den)


class LimitAxis(NamedTuple):
    """What the piece planner needs of an axis (plain floats)."""

    a: float
    acc_pos: float
    acc_neg: float
    u_pos: float
    u_neg: float
    fric: float
    v_max: float


def feasible(ax: LimitAxis, v: float) -> bool:
    """Whether the target is reachable from velocity v: inside the friction-shifted band of an unstable axis."""
    bp, bn = braking_accelerations(ax.acc_pos, ax.acc_neg, ax.fric)
    return bool(planner.in_band(ax.a, bp, bn, v))


def _switching(ax: LimitAxis, xi: float, v: float, xi_lo: float) -> tuple[float, float, bool]:
    """``(s, acc_b, on_curve)``: the switching function (double-double next to the curve), the braking
    acceleration of v's branch, and whether the state is on the curve to the evaluation's accuracy."""
    acc_b = ax.acc_pos + ax.fric if v < 0.0 else ax.acc_neg - ax.fric  # braking_accelerations, inline
    w_b = ax.a * v / acc_b
    gamma = v * v / acc_b * psi_f(w_b)
    s = xi - gamma
    scale = max(abs(xi), abs(gamma))
    if abs(s) <= NEAR_REL * scale * (1.0 + 1.0 / (1.0 + w_b)):
        s = refined_s(ax.a, acc_b, xi, xi_lo, v)
        if abs(s) <= ON_CURVE_REL * scale:
            return 0.0, acc_b, v != 0.0
    return s, acc_b, False


def pieces(ax: LimitAxis, xi: float, v: float,
           xi_lo: float = 0.0) -> list[tuple[float, float, float, float, float, str]]:
    """The optimal plan from ``(xi, v)`` (relative to the target) as pieces ``(duration, u, acc, xi0, v0, kind)``.

    The caller checks feasibility (:func:`feasible`). See the module docstring for the structure.
    """
    out = []
    if xi == 0.0 and v == 0.0 and xi_lo == 0.0:
        return out
    a, vm = ax.a, ax.v_max
    s, acc_b, on_curve = _switching(ax, xi, v, xi_lo)
    if on_curve:  # the braking arc of v's branch ends at the target (also beyond the cap: it only slows down)
        u = ax.u_neg if v > 0.0 else ax.u_pos
        return [(on_curve_time(SCALAR_OPS, a, v, acc_b), u, acc_b, xi, v, "final")]
    if v != 0.0 and (s > 0.0) == (v > 0.0):
        # Away from the target, or too fast to stop before it: brake with the branch's input; at rest at xi = s.
        u = ax.u_neg if v > 0.0 else ax.u_pos
        out.append((on_curve_time(SCALAR_OPS, a, v, acc_b), u, acc_b, xi, v, "bang"))
        xi, v, xi_lo = s, 0.0, 0.0
    sigma = 1.0 if s < 0.0 else -1.0
    fs = sigma * ax.fric
    acc1 = (ax.acc_pos if sigma > 0 else ax.acc_neg) - fs
    acc2 = (ax.acc_neg if sigma > 0 else ax.acc_pos) - fs
    u1, u2 = (ax.u_pos, ax.u_neg) if sigma > 0 else (ax.u_neg, ax.u_pos)
    hold = hold_acceleration(a, ax.fric, vm, sigma)
    can_hold = math.isfinite(vm) and ax.acc_neg <= hold <= ax.acc_pos
    cap = sigma * vm
    if sigma * v > vm * (1.0 + _CAP_SLACK):  # faster than the cap toward the target, with room: brake back to it
        x_cap = xi + (_branch(cap, acc2, a) - _branch(v, acc2, a))
        out.append((_velocity_time(a, acc2, v, cap), u2, acc2, xi, v, "bang"))
        if can_hold:
            return out + _cruise_and_final(ax, -sigma * s, cap, acc2, u2, x_cap, hold)
        xi, v, xi_lo = x_cap, cap, 0.0
    elif can_hold and 1.0 + a * cap / acc1 > 0.0:
        # L: how far the cruise runs; > 0 exactly when the unconstrained switch velocity is beyond the cap
        x_cap = xi + (_branch(cap, acc1, a) - _branch(v, acc1, a))
        length = sigma * (_branch(cap, acc2, a) - x_cap)
        if length > 0.0:
            if sigma * v < vm * (1.0 - _CAP_SLACK):
                out.append((_velocity_time(a, acc1, v, cap), u1, acc1, xi, v, "bang"))
            return out + _cruise_and_final(ax, length, cap, acc2, u2, x_cap, hold)
    t1, t2, a1, a2 = planner.solve_one(a, ax.acc_pos - fs, ax.acc_neg - fs, xi, v, xi_lo)
    x_sw, v_sw = planner.arcs.arc_to_origin_f(a, a2, t2)
    if t1 > 0.0 and abs(a2) > 16.0 * abs(a1):
        t1 = _first_arc_time(a, a1, xi, v, t1, x_sw, v_sw)
    if t1 > 0.0:
        out.append((t1, u1 if a1 == acc1 else u2, a1, xi, v, "bang"))
    out.append((t2, u2 if a2 == acc2 else u1, a2, x_sw, v_sw, "final"))
    return out


def _first_arc_time(a: float, acc: float, xi: float, v: float, t1: float, x_sw: float, v_sw: float) -> float:
    """t1 [s] recomputed where the first arc's acceleration is small against the final arc's.

    The planner takes t1 from the invariant ``(a*xi - v - A2*t2)/A1``, whose error is ~eps*|A2*t2|/|A1|: fine
    unless |A1| << |A2|, as when friction nearly cancels the input (a scaled plan near its lowest bound scale).
    There: a coast (the velocity barely changes) has its time from the position, ``x(t1) = x_sw`` (error
    ~eps*|xi|/|v|, a few Newton steps from the planner's value); on an unstable axis the velocity runs away from
    ``-A1/a`` and its time from ``v`` to ``v_sw`` is well conditioned.
    """
    if a > 0.0 and not abs(acc) * t1 < 0.5 * abs(v):
        return _velocity_time(a, acc, v, v_sw)
    if not abs(acc) * t1 < 0.5 * abs(v):
        return t1
    t = t1
    for _ in range(8):
        x_t, v_t = planner.arcs.arc_f(a, acc, xi, v, t)
        step = (x_t - x_sw) / v_t
        t -= step
        if abs(step) <= 2e-16 * t:
            break
    return t


def _cruise_and_final(ax: LimitAxis, length: float, cap: float, acc2: float, u2: float, x_cap: float, hold: float):
    """The cruise of ``length`` [m] at velocity ``cap`` and the final arc from the curve's point at ``cap``."""
    a = ax.a
    b_ratio = ax.u_pos / ax.acc_pos  # 1/b: the hold input from its acceleration
    t_final = on_curve_time(SCALAR_OPS, a, cap, acc2)
    return [
        (length / abs(cap), hold * b_ratio, 0.0, x_cap, cap, "cruise"),
        (t_final, u2, acc2, _branch(cap, acc2, a), cap, "final"),
    ]


def _branch_slope(v: float, acc: float, a: float) -> float:
    """``dGamma_A(v)/dA`` [m/(m/s^2)]: ``-integral_0^v w/(a*w + A)^2 dw = -(v/A)^2*(1/(1 + w) - psi(w))``, w = a*v/A."""
    w = a * v / acc
    return -(v / acc) ** 2 * (1.0 / (1.0 + w) - psi_f(w))


def _velocity_time_slope(a: float, acc: float, v0: float, v1: float) -> float:
    """``d/dA`` of :func:`_velocity_time`: ``-(v1 - v0)/((a*v0 + A)*(a*v1 + A))`` [s/(m/s^2)]."""
    return -(v1 - v0) / ((a * v0 + acc) * (a * v1 + acc))


def scale_slope(ax: LimitAxis, raw) -> float:
    """``dT*/dlog(lambda)`` [s] of the plan :func:`pieces` gave (``raw``, not empty) when both input bounds are
    scaled by lambda: each extreme input's acceleration ``P`` (``ax.acc_pos`` or ``ax.acc_neg``, friction apart)
    moves by ``P*dlog(lambda)``; friction, the cap and the hold input do not move.

    Differentiated piece by piece from the end. The final arc with the first arc before it (``t1``, ``t2``,
    switch velocity ``v_s``) is the implicit function of the two end conditions, ``dT/dlog(lambda) =
    -(P1*t1^2*phi2(a*t1) - P2*t2^2*phi2(-a*t2))/v_s`` and ``dT/dxi = -1/v_s``; a cruise of length ``L`` at
    velocity ``c`` before the final arc adds ``L/|c|`` (``dT/dxi = -1/c``); the final arc alone is its velocity
    time; every piece before (braking to rest or to the cap, accelerating to the cap) ends at a fixed velocity, so
    it adds its velocity time's slope and moves the tail's start by ``Gamma_A(v_end) - Gamma_A(v_start)``.
    Where two plans meet (a cruise appears, the first arc vanishes) T* has the slope of the side ``raw`` is on.
    """
    a = ax.a

    def drive(piece):  # the input's own acceleration P of a bang or final piece: its u picks the bound
        return ax.acc_pos if piece[1] == ax.u_pos else ax.acc_neg

    t2, _, acc2, _, v_s, _ = raw[-1]
    p2 = drive(raw[-1])
    k = len(raw) - 1
    prev = raw[k - 1] if k else None
    if prev is not None and prev[5] == "cruise":
        cap = prev[4]
        slope = (_branch_slope(cap, acc2, a) / cap + _velocity_time_slope(a, acc2, cap, 0.0)) * p2
        dx, k = -1.0 / cap, k - 1
    elif prev is not None and v_s != 0.0 and abs(v_s) != ax.v_max:  # the first arc of the two-arc solve
        t1 = prev[0]
        slope = -(drive(prev) * t1 * t1 * phi2_f(a * t1) - p2 * t2 * t2 * phi2_f(-a * t2)) / v_s
        dx, k = -1.0 / v_s, k - 1
    else:  # the final arc alone: its time from v_s to rest; its start is where the curve is at v_s
        slope, dx = _velocity_time_slope(a, acc2, v_s, 0.0) * p2, 0.0
    for j in range(k - 1, -1, -1):  # pieces that end at a fixed velocity: rest or the cap
        _, _, acc, _, v0, _ = raw[j]
        v1 = raw[j + 1][4]
        shift = _branch_slope(v1, acc, a) - _branch_slope(v0, acc, a)
        slope += (_velocity_time_slope(a, acc, v0, v1) + dx * shift) * drive(raw[j])
    return slope


def build(ax: LimitAxis, x0: tuple[float, float], target: float, xi: float, xi_lo: float) -> tuple[Piece, ...]:
    """The plan's pieces with start times and absolute start states (the first from ``x0`` exactly)."""
    return place(pieces(ax, xi, x0[1], xi_lo), x0, target)


def place(raw, x0: tuple[float, float], target: float) -> tuple[Piece, ...]:
    """:func:`pieces`' output as :class:`Piece` objects: start times in order, absolute start states (the first
    ``x0`` exactly)."""
    out, t = [], 0.0
    for k, (dur, u, acc, x, v, kind) in enumerate(raw):
        out.append(Piece(t, dur, u, x0 if k == 0 else (x + target, v), acc, kind))
        t += dur
    return tuple(out)


def spans(arcs: tuple[Piece, ...], t):
    """``(mask, piece)`` for each piece: the times of ``t`` it covers, ``[start, end)``; the first piece also
    covers the times before the plan's start (its arc run backward)."""
    for k, p in enumerate(arcs):
        yield ((t < p.end) if k == 0 else (t >= p.start) & (t < p.end)), p


def state_at(a: float, arcs: tuple[Piece, ...], target: float, t):
    """State at time(s) ``t`` [s] along ``arcs``, shape ``t.shape + (2,)``; the target from their end on.

    Each piece is its closed-form arc from its start state (relative to the target), the final one backward from
    the target (so the end is the target exactly); a cruise is ``x0 + v*t``.
    """
    t = np.asarray(t, dtype=float)
    x = np.full(t.shape, float(target))
    v = np.zeros(t.shape)
    for sel, p in spans(arcs, t):
        if not sel.any():
            continue
        if p.kind == "final":
            xs, vs = planner.arcs.arc_to_origin(a, p.acc, np.clip(p.end - t[sel], 0.0, p.duration))
            x[sel], v[sel] = xs + target, vs
        elif p.kind == "cruise":
            x[sel], v[sel] = p.x0[0] + p.x0[1] * (t[sel] - p.start), p.x0[1]
        else:
            xs, vs = planner.arcs.arc(a, p.acc, p.x0[0] - target, p.x0[1], t[sel] - p.start)
            x[sel], v[sel] = xs + target, vs
    return np.stack([x, v], axis=-1)


def control_at(arcs: tuple[Piece, ...], t):
    """Input at time(s) ``t`` [s] along ``arcs``; the hold input 0 from their end on."""
    t = np.asarray(t, dtype=float)
    u = np.zeros(t.shape)
    for sel, p in spans(arcs, t):
        u = np.where(sel, p.u, u)
    return u


def duration(ax: LimitAxis, xi: float, v: float, xi_lo: float = 0.0) -> float:
    """T* [s] from ``(xi, v)``: the sum of the pieces' durations, in order (as :func:`build` adds them up)."""
    t = 0.0
    for p in pieces(ax, xi, v, xi_lo):
        t += p[0]
    return t


def min_time(ax: LimitAxis, xi, v, xi_lo=None) -> np.ndarray:
    """:func:`duration` elementwise over arrays (vectorized in :mod:`.limits_array`); inf where infeasible, nan
    where an input is nan."""
    return limits_array.min_time(ax, xi, v, xi_lo)


def switching_function(ax: LimitAxis, xi, v):
    """``s = xi - Gamma(v)`` with the friction-shifted branches (arrays; the cap does not move the curve: braking
    from ``|v| <= v_max`` never speeds up)."""
    bp, bn = braking_accelerations(ax.acc_pos, ax.acc_neg, ax.fric)
    return planner.switching_function(ax.a, bp, bn, xi, v)


def control(ax: LimitAxis, xi, v):
    """The law with cap and friction (arrays): beyond the cap brake against v; at the cap, moving toward the curve
    where the cap can be held, the hold input; otherwise the bang of eq. (24) with the shifted curve; 0 at rest
    on the target. The hold input at ``sigma*v_max`` is ``sigma*(F - a*v_max)/b``."""
    xi = np.asarray(xi, dtype=float)
    v = np.asarray(v, dtype=float)
    s = switching_function(ax, xi, v)
    on = np.where(v > 0.0, ax.u_neg, np.where(v < 0.0, ax.u_pos, 0.0))
    u = np.where(s > 0.0, ax.u_neg, np.where(s < 0.0, ax.u_pos, on))
    if math.isfinite(ax.v_max):
        inv_b = ax.u_pos / ax.acc_pos
        for sigma, u_acc in ((1.0, ax.u_pos), (-1.0, ax.u_neg)):
            hold = hold_acceleration(ax.a, ax.fric, ax.v_max, sigma)
            if ax.acc_neg <= hold <= ax.acc_pos:
                u = np.where((sigma * v == ax.v_max) & (u == u_acc), hold * inv_b, u)
        u = np.where(v > ax.v_max, ax.u_neg, np.where(v < -ax.v_max, ax.u_pos, u))
    return u


__all__ = ["Piece", "braking_accelerations", "hold_acceleration", "pieces", "scale_slope", "build", "place", "spans",
           "state_at", "control_at", "duration", "min_time", "switching_function", "control", "feasible"]
