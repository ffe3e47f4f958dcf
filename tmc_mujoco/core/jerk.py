"""Exact minimum-time plans for an axis whose input has a limited rate (third order, jerk-limited at a = 0).

The axis of :class:`.axis.AxisModel`, ``x1' = x2, x2' = a*x2 + b*u``, with the input itself a state:
``du/dt = w``, ``|w| <= R`` [units of u per second], ``u in [u_min, u_max]``, optionally ``|x2| <= v_max``. A plan
starts from ``(x1, x2)`` with input ``u0`` and ends at rest at the target with the hold input ``u = 0`` (the force
above the hold force, as in the second-order model: asymmetric bounds carry gravity). At a = 0 the jerk limit is
``|b|*R`` and the plan is the jerk-limited (Ruckig) one. The structure and the solve are in :mod:`.jerk_solve`;
docs/third-order.md has the derivation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..errors import InfeasibleStateError, InvalidParameter
from . import jerk_solve
from .checks import T_MAX, finite
from .jerk_arcs import propagate
from .jerk_solve import Problem, Segment, Solution


class AxisModel(Protocol):
    """What a plan reads of its :class:`.axis.AxisModel` (named, not imported: the axis plans through this module,
    ``AxisModel.plan`` with ``u_rate`` set)."""

    a: float
    b: float
    u_max: float
    u_min: float
    v_max: float
    coulomb: float
    acc_pos: float
    acc_neg: float

    def bang(self, acc: float) -> float: ...


_SCALE_MIN, _SCALE_MAX = 1e-100, 1e100
_FAR_MAX = 2.0**45


@dataclass(frozen=True)
class Phase:
    """One phase of a rate-limited plan: the input is linear in time on it.

    Attributes:
        start: start time [s] from the plan's start.
        duration: [s].
        u: input at the phase's start [units of u] (exactly the bound on a hold at a bound).
        rate: ``du/dt`` on the phase [units of u per s]: ``+-R`` on a ramp, 0 on a hold or a cruise.
        kind: ``"ramp"``, ``"hold"`` (u at a bound) or ``"cruise"`` (``|x2| = v_max``, ``u = -a*x2/b``).
        x0: state ``(x1, x2)`` at the phase's start ([m], [m/s]).
    """

    start: float
    duration: float
    u: float
    rate: float
    kind: str
    x0: tuple[float, float]

    @property
    def end(self) -> float:
        return self.start + self.duration


@dataclass(frozen=True)
class RateLimitedPlan:
    """A time-optimal plan with a limited input rate (from :func:`plan_rate_limited`).

    Attributes:
        axis: the axis model (its friction is 0; the cap is :attr:`v_max`, the model's unless one was given).
        x0: initial state ([m], [m/s]).
        u0: initial input [units of u].
        target: target position [m].
        u_rate: the rate bound R [units of u per s].
        v_max: the velocity cap [m/s] (inf: none).
        phases: the ordered phases; empty if the start is the target at rest with u0 = 0.
    """

    axis: AxisModel
    x0: tuple[float, float]
    u0: float
    target: float
    u_rate: float
    v_max: float
    phases: tuple[Phase, ...]
    # per phase: the state (xi, x2, b*u) it is evaluated from, the time of that anchor and the rate b*du/dt; the anchor
    # is the phase's start, or for the tail (the phases after the head meets it) its end: the tail was solved backward
    # from the target at rest
    _anchors: tuple[tuple[float, tuple[float, float, float], float], ...] = ()

    @property
    def duration(self) -> float:
        """T* [s]."""
        return self.phases[-1].end if self.phases else 0.0

    def _index(self, t: np.ndarray) -> np.ndarray:
        starts = np.array([p.start for p in self.phases])
        return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.phases) - 1)

    def _evaluate(self, t):
        """``(x1, x2, b*u)`` at times ``t`` (arrays of ``t``'s shape); the target at rest from ``duration`` on."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape + (3,))
        if not self.phases:
            out[..., 0] = self.target
            return out
        idx = self._index(t)
        a = self.axis.a
        flat_t, flat_i = t.ravel(), idx.ravel()
        flat = out.reshape(-1, 3)
        for k, (tk, ik) in enumerate(zip(flat_t, flat_i, strict=True)):
            if tk >= self.duration:
                flat[k] = (0.0, 0.0, 0.0)
                continue
            anchor_t, anchor, j = self._anchors[ik]
            dt = max(float(tk), 0.0) - anchor_t
            if self.phases[ik].kind == jerk_solve.CRUISE:
                # the cruise holds x2 exactly; its input -a*x2 rounded would let an unstable axis drift off
                flat[k] = (anchor[0] + anchor[1] * dt, anchor[1], anchor[2])
            else:
                flat[k] = propagate(a, anchor, j, dt)
        out[..., 0] += self.target
        return out

    def state_at(self, t):
        """State ``(x1, x2)`` at time(s) ``t`` [s] from the plan's start, from the exact arcs; shape
        ``t.shape + (2,)``; the target at rest from ``duration`` on."""
        return self._evaluate(t)[..., :2]

    def control_at(self, t):
        """Input u at time(s) ``t`` [s]: linear on each phase, u0 before 0, the hold input 0 from ``duration`` on."""
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        if not self.phases:
            return np.zeros(t.shape)
        idx = self._index(t)
        start = np.array([p.start for p in self.phases])[idx]
        u = np.array([p.u for p in self.phases])[idx] + np.array([p.rate for p in self.phases])[idx] * (t - start)
        u = np.clip(u, self.axis.u_min, self.axis.u_max)
        return np.where(t < self.duration, u, 0.0)

    def rate_at(self, t):
        """Input rate du/dt [units of u per s] at time(s) ``t``; 0 from ``duration`` on."""
        t = np.asarray(t, dtype=float)
        if not self.phases:
            return np.zeros(t.shape)
        rate = np.array([p.rate for p in self.phases])[self._index(t)]
        return np.where((t >= 0.0) & (t < self.duration), rate, 0.0)

    def acceleration_at(self, t):
        """Acceleration ``a*x2 + b*u`` [m/s^2] at time(s) ``t`` [s]; 0 from ``duration`` on."""
        s = self._evaluate(t)
        return self.axis.a * s[..., 1] + s[..., 2]


def plan_rate_limited(model: AxisModel, state, target: float, u_rate: float, u0: float = 0.0,
                      v_max: float | None = None) -> RateLimitedPlan:
    """The exact minimum-time plan from ``state = (x1, x2)`` with input ``u0`` to rest at ``target`` with u = 0.

    Args:
        model: the axis (a, b, bounds); its friction must be 0, its own ``v_max`` is the default cap.
        state: ``(x1, x2)`` ([m], [m/s]).
        target: target position [m].
        u_rate: the rate bound R > 0 [units of u per s].
        u0: the input at the start, within ``[u_min, u_max]``.
        v_max: velocity cap [m/s] (> 0; None: the model's).

    Raises:
        InvalidParameter: a value out of range or not finite, friction on the axis, ``|x2| > v_max``, or T* too
            large to represent.
        InfeasibleStateError: no admissible input reaches the target from this state (an unstable axis moving too
            fast, or a start from which the cap cannot be kept).
    """
    if type(model).__name__ != "AxisModel":
        raise InvalidParameter(f"model must be an AxisModel, got {type(model).__name__}")
    if model.coulomb != 0.0:
        raise InvalidParameter(f"rate-limited plans need a frictionless axis (coulomb = 0), got coulomb = "
                               f"{model.coulomb!r}: with friction the arcs are not yet exact")
    try:
        x1, x2 = state
    except (TypeError, ValueError):
        raise InvalidParameter(f"state must be a pair (x1, x2), got {state!r}") from None
    x1, x2, target = finite("state[0]", x1), finite("state[1]", x2), finite("target", target)
    rate = finite("u_rate", u_rate)
    if not rate > 0.0:
        raise InvalidParameter(f"u_rate must be > 0 (units of u per s), got {rate!r}")
    u0 = finite("u0", u0)
    if not model.u_min <= u0 <= model.u_max:
        raise InvalidParameter(f"u0 = {u0!r} must lie in [u_min, u_max] = [{model.u_min!r}, {model.u_max!r}]")
    cap = model.v_max if v_max is None else float(v_max)
    if not cap > 0.0:
        raise InvalidParameter(f"v_max must be > 0 m/s (None: the model's), got {v_max!r}")
    if abs(x2) > cap:
        raise InvalidParameter(f"|state[1]| = {abs(x2)!r} m/s exceeds v_max = {cap!r} m/s")
    xi = x1 - target
    if xi == 0.0 and x2 == 0.0 and u0 == 0.0:
        return RateLimitedPlan(model, (x1, x2), u0, target, rate, cap, ())
    start = (xi, x2, model.b * u0)
    jerk = abs(model.b) * rate
    _check_range(Problem(model.a, jerk, model.acc_neg, model.acc_pos, start, cap))
    best = None
    for sign in (1.0, -1.0):
        lo, hi = (model.acc_neg, model.acc_pos) if sign > 0 else (-model.acc_pos, -model.acc_neg)
        pr = Problem(model.a, jerk, lo, hi, tuple(sign * s for s in start), cap)
        for sol in jerk_solve.solutions(pr):
            if best is None or sol.duration < best[1].duration:
                best = (sign, sol)
    if best is None:
        what = "keeps |x2| <= v_max and " if math.isfinite(cap) else ""
        raise InfeasibleStateError(
            f"no input with |du/dt| <= {rate!r} {what}reaches the target at rest from x = ({x1!r}, {x2!r}), "
            f"u0 = {u0!r} (a = {model.a!r} 1/s)")
    if not best[1].duration <= T_MAX:
        raise InvalidParameter(f"T* = {best[1].duration:.3g} s is too large to plan in double precision")
    return _build(model, (x1, x2), u0, target, rate, cap, *best)


def _check_range(pr: Problem) -> None:
    """Refuse a move that double precision does not resolve: its longest time scale (T* is a modest multiple of it)
    between 1e-100 s and 1e100 s, so that squares and cubes of durations stay normal floats, and a cruise at the
    terminal velocity of at most 2^45 time constants (beyond it the brake's seconds vanish in the rounding of the
    cruise's length, and the position residual is noise)."""
    longest = max(pr.time_scales)
    far = abs(pr.a) * abs(pr.start[0]) / min(pr.hi, -pr.lo)
    if not (_SCALE_MIN <= longest <= _SCALE_MAX and far <= _FAR_MAX):
        raise InvalidParameter(
            f"the move's longest time scale {longest:.3g} s and |a|*|x1 - target|/|b*u| = {far:.3g} leave what a "
            f"rate-limited plan resolves in double precision (time scales in [{_SCALE_MIN:g} s, {_SCALE_MAX:g} s], "
            f"|a|*|x1 - target|/|b*u| <= {_FAR_MAX:.3g})")


def _build(model, x0, u0, target, rate, cap, sign: float, sol: Solution) -> RateLimitedPlan:
    """The plan of ``sol`` (solved in the frame ``sign``) in the axis's own coordinates and units."""
    a = model.a
    heads, _ = jerk_solve.run_forward(a, tuple(sign * s for s in (x0[0] - target, x0[1], model.b * u0)), sol.head)
    tails = jerk_solve.run_backward(a, sol.tail)
    phases, anchors = [], []
    t = 0.0
    # a tail phase is evaluated backward from its end (the next one's start, or the target at rest): so the plan
    # ends on the target exactly
    ends = [None] * len(sol.head) + tails[1:] + [(0.0, 0.0, 0.0)]
    for seg, st, end in zip(sol.head + sol.tail, heads + tails, ends, strict=True):
        own = tuple(sign * s for s in st)
        if end is None:
            anchors.append((t, own, sign * seg.j))
        else:
            anchors.append((t + seg.t, tuple(sign * s for s in end), sign * seg.j))
        rate_u = math.copysign(rate, sign * seg.j * model.b) if seg.j else 0.0  # exactly +-R, not |b|*R/b
        if phases:
            phases.append(Phase(t, seg.t, _input(model, own[2], sign, seg, phases[-1]), rate_u, seg.kind,
                                (own[0] + target, own[1])))
        else:
            phases.append(Phase(0.0, seg.t, u0, rate_u, seg.kind, x0))
        t += seg.t
    return RateLimitedPlan(model, x0, u0, target, rate, cap, tuple(phases), tuple(anchors))


def _input(model: AxisModel, c: float, sign: float, seg: Segment, before: Phase) -> float:
    """The input at a phase's start: exactly the bound on a hold at a bound, the input of the hold or cruise before a
    ramp that follows one, ``c/b`` (within the bounds) otherwise."""
    if seg.kind == jerk_solve.HOLD:
        return model.bang(sign * seg.level)
    if before.rate == 0.0:
        return before.u
    return min(max(c / model.b, model.u_min), model.u_max)
