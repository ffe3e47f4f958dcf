"""Synchronized point-to-point moves: every axis arrives at its target at the same, minimum common time.

Each axis alone has its minimum time ``T*_i`` (:meth:`AxisModel.plan`). No axis can arrive before its own T*, so
the minimum common arrival time is ``T_sync = max_i T*_i``; the slowest axis runs its own time-optimal plan, and
every other axis is slowed down to arrive exactly at ``T_sync``.

How an axis is slowed down. Both input bounds are scaled by one factor ``lambda in (0, 1]``
(:meth:`AxisModel.scaled` with ``bound_scale``) and the axis runs the *time-optimal* plan of the scaled model: still
bang-bang with at most one switch, with ``|u|`` strictly inside the true bounds, and asymmetric (gravity) bounds
stay in the same proportion. Enlarging the bounds enlarges the set of admissible inputs, so ``T*(lambda)`` is
non-increasing; it is continuous, tends to infinity as ``lambda -> 0`` (no input, no stop at the target) and, for
an unstable axis (a > 0), as lambda approaches the value ``lambda_min`` at which the shrinking feasible velocity band
``(-lambda*A_pos/a, -lambda*A_neg/a)`` reaches the initial velocity. So for every ``T >= T*(1)`` there is exactly
one ``lambda`` with ``T*(lambda) = T``: a well-posed 1-D root. Without a cap and friction it is taken in closed form
where one exists (from rest while ``a*T <= 1``; on an undamped axis from any state, where both end conditions are
linear in lambda and t1 is the root of a quadratic), each checked. Otherwise (:mod:`.sync_scale`) by one
safeguarded Newton iteration on ``log(lambda)`` with T*'s analytic sensitivity as the slope (the costate's without
a cap and friction, the pieces' with them), T*(lambda) evaluated on the planner's scalar solvers (no plan object
per step); where that does not meet T_sync, by a bracketed Illinois iteration on ``log T*`` against ``log(lambda)``.
Every evaluated pair is checked to be monotone.

A velocity cap and Coulomb friction (:class:`AxisModel` ``v_max``, ``coulomb``) are kept as they are under the
scaling: the cap is the drive's, the friction a force. Enlarging the bounds still enlarges the admissible inputs
under the same cap, so ``T*(lambda)`` stays non-increasing (checked on every evaluated pair, as always); friction
adds a lower end, ``lambda > coulomb/min(u_max, -u_min)``, below which the scaled bounds no longer move the axis
(T* = inf there), and widens the band of an unstable axis by the friction deceleration.

Choices, stated:

* An axis already at its target at rest keeps scale 1 and its own plan (duration 0): it holds for the whole move.
  So does an axis within rounding of it (own T* below ``HOLD_FRACTION`` of T_sync, e.g. a velocity of 1e-18 m/s
  left by the integrator): stretching that move to T_sync would scale its bounds to ~1e-15 and leave it no force
  against a load. These are the only exceptions to ``plan.duration == t_sync``. An axis at its target but moving
  measurably is an ordinary move.
* Axes whose own T* equals ``T_sync`` (the slowest, and exact ties) keep scale 1 and their own plan.
* "Not reachable with one switch" does not occur with bound scaling: by the argument above every ``T_sync >= T*_i``
  is met by a one-switch plan. What can fail is representability: on an unstable axis far slower than the slowest
  axis allows (``a*T_sync`` beyond about 30) the scale must lie within rounding of ``lambda_min``, where
  ``T*(lambda)`` is ill-conditioned; if the scaled plan then misses ``T_sync`` by more than :data:`REL_TOL`,
  :class:`SyncError` is raised rather than a plan that arrives at another time. An axis whose own state is
  infeasible (a > 0, velocity outside its band) raises :class:`InfeasibleStateError` naming the axis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import InfeasibleStateError, InvalidParameter, SyncError
from . import arcs, planner
from .axis import AxisModel, MinTimePlan
from .sync_scale import REL_TOL, scale_for

# From rest, the closed-form scale and plan are used as they are for a*T_sync up to this (their error grows like
# e^(aT)*eps: measured 3e-11 relative at a*T = 12), and checked to this relative tolerance.
_CLOSED_FORM_AT = 1.0
_REST_CHECK = 1e-12


@dataclass(frozen=True)
class SyncPlan:
    """Synchronized plans of several axes.

    Attributes:
        t_sync: the common arrival time [s], ``max(own_times)``.
        own_times: each axis's own minimum time T* [s] (full bounds).
        scales: each axis's bound scale lambda in (0, 1]; 1 for the slowest axis and for axes at their target.
        plans: each axis's time-optimal plan on ``axis.scaled(bound_scale=scale)``; ``delay + duration == t_sync``
            to :data:`REL_TOL` relative, except 0 for an axis already at its target at rest.
        slowest: index of the slowest axis (the first one, on ties).
        delays: each axis's wait at rest before its plan starts [s] (empty: all 0). Nonzero only for an axis that
            starts at rest and whose dry friction bounds how far scaling its bounds can slow it: it waits, held by
            its friction, and then makes its own time-optimal move, arriving at ``t_sync``.
    """

    t_sync: float
    own_times: tuple[float, ...]
    scales: tuple[float, ...]
    plans: tuple[MinTimePlan, ...]
    slowest: int
    delays: tuple[float, ...] = ()

    def __post_init__(self):
        n = len(self.own_times)
        if not self.delays:
            object.__setattr__(self, "delays", (0.0,) * n)
        if not (len(self.scales) == len(self.plans) == len(self.delays) == n and 0 <= self.slowest < n):
            raise InvalidParameter(
                f"SyncPlan: own_times, scales and plans must have one entry per axis and slowest an index, got "
                f"{n}, {len(self.scales)}, {len(self.plans)} entries and slowest = {self.slowest}"
            )

    @property
    def arrival_times(self) -> tuple[float, ...]:
        """Planned arrival of each axis [s]: ``t_sync``, or its own (zero or negligible) T* for an axis that holds."""
        return tuple(own if own <= HOLD_FRACTION * self.t_sync else self.t_sync for own in self.own_times)


def _pair(x0, i: int) -> tuple[float, float]:
    try:
        x1, x2 = x0
        x1, x2 = float(x1), float(x2)
    except (TypeError, ValueError):
        raise InvalidParameter(f"x0s[{i}] must be a pair (position [m], velocity [m/s]), got {x0!r}") from None
    if not (math.isfinite(x1) and math.isfinite(x2)):
        raise InvalidParameter(f"x0s[{i}] must be finite, got ({x1!r}, {x2!r})")
    return x1, x2


def _rest_plan(axis: AxisModel, x0, target: float, t_sync: float) -> tuple[float, MinTimePlan] | None:
    """``(lambda, plan)`` in closed form for a move from rest on an axis without cap or friction, or None (moving,
    limited, ``a*T`` beyond :data:`_CLOSED_FORM_AT`, or the check failed).

    The plan is built from the closed-form arc times and checked independently: the first arc run forward from x0
    must meet the final arc's start (evaluated backward from the target) to rounding.
    """
    if x0[1] != 0.0 or axis.limited or axis.a * t_sync > _CLOSED_FORM_AT:
        return None
    lam, t2 = _rest_scale(axis, x0, target, t_sync)
    if lam is None:
        return None
    m = axis.scaled(bound_scale=lam)
    up = target > x0[0]
    acc1, acc2 = (m.acc_pos, m.acc_neg) if up else (m.acc_neg, m.acc_pos)
    plan = MinTimePlan(m, (x0[0], 0.0), target, t_sync - t2, t2, acc1, acc2)
    xs, vs = plan.switch_state
    xf, vf = arcs.arc_f(m.a, acc1, x0[0], 0.0, plan.switch_time)
    scale = abs(target - x0[0])
    if not (abs(xf - xs) <= _REST_CHECK * scale and abs(vf - vs) <= _REST_CHECK * max(abs(vs), scale / t_sync)):
        return None
    return lam, plan


def _undamped_plan(axis: AxisModel, x0, target: float, t_sync: float) -> tuple[float, MinTimePlan] | None:
    """``(lambda, plan)`` in closed form for an undamped axis (a = 0) without cap or friction, from any state; None
    where no candidate passes the checks (the iteration then takes over).

    With accelerations ``lambda*A1`` for t1 and ``lambda*A2`` for ``t2 = T - t1``, the velocity
    ``v + lambda*(A1*t1 + A2*t2) = 0`` and the position ``xi + v*T + lambda*(A1*t1^2/2 + A1*t1*t2 + A2*t2^2/2) = 0``
    are linear in lambda; eliminating it leaves ``(v/2)*t1^2 + xi*t1 + k*T*(xi + v*T/2) = 0``, ``k = A2/(A1 - A2)``.
    For each order of the inputs, a root in [0, T] with lambda in (0, 1) is the plan if the scaled model's
    switching function at x0 picks that order (or t1 is 0) and the first arc meets the final arc's start.
    """
    if axis.a != 0.0 or axis.limited:
        return None
    xi, v, big_t = x0[0] - target, x0[1], t_sync
    for a1, a2 in ((axis.acc_pos, axis.acc_neg), (axis.acc_neg, axis.acc_pos)):
        k = a2 / (a1 - a2)
        qa, qb, qc = 0.5 * v, xi, k * big_t * (xi + 0.5 * v * big_t)
        disc = qb * qb - 4.0 * qa * qc
        if not disc >= 0.0:
            continue
        q = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))  # the root pair without cancellation
        for t1 in (q / qa if qa else math.nan, qc / q if q else math.nan):
            if not 0.0 <= t1 <= big_t:
                continue
            found = _undamped_candidate(axis, x0, target, big_t, t1, a1, a2)
            if found is not None:
                return found
    return None


def _undamped_candidate(axis: AxisModel, x0, target: float, big_t: float, t1: float, a1: float, a2: float):
    """The plan of :func:`_undamped_plan` for one root t1 and input order, checked; None if it fails a check."""
    xi, v = x0[0] - target, x0[1]
    t2 = big_t - t1
    den_v = a1 * t1 + a2 * t2  # lambda from the velocity or the position, whichever is better conditioned
    den_x = a1 * t1 * (0.5 * t1 + t2) + 0.5 * a2 * t2 * t2
    lam = -v / den_v if abs(den_v) * big_t >= abs(den_x) else -(xi + v * big_t) / den_x
    if not 0.0 < lam < 1.0:
        return None
    hi, lo = axis.b * (axis.u_max * lam), axis.b * (axis.u_min * lam)  # the scaled model's, as scaled() rounds them
    p_acc, n_acc = max(hi, lo), min(hi, lo)
    acc1, acc2 = (p_acc, n_acc) if a1 > 0.0 else (n_acc, p_acc)
    s = planner.switching_function_f(0.0, p_acc, n_acc, xi, v)
    if t1 > 0.0 and (s > 0.0) != (acc1 < 0.0):  # the other order is the scaled model's optimum
        return None
    xs, vs = arcs.arc_to_origin_f(0.0, acc2, t2)  # the final arc's start, relative to the target
    xf, vf = arcs.arc_f(0.0, acc1, xi, v, t1)
    scale = max(abs(xi), abs(v) * big_t)
    if not (abs(xf - xs) <= _REST_CHECK * scale and abs(vf - vs) <= _REST_CHECK * max(abs(vs), scale / big_t)):
        return None
    return lam, MinTimePlan(axis.scaled(bound_scale=lam), (x0[0], v), target, t1, t2, acc1, acc2)


def _rest_scale(axis: AxisModel, x0, target: float, t_sync: float) -> tuple[float | None, float]:
    """The bound scale and the final arc's duration t2 [s] in closed form for a move from rest (no cap, no
    friction); ``(None, nan)`` where the scale is not in (0, 1).

    From rest both end conditions are linear in lambda (accelerations ``lambda*A1`` for t1, ``lambda*A2`` for
    t2 = T - t1): the velocity ``lambda*(A1*(e^(aT) - e^(a t2)) + A2*(e^(a t2) - 1))/a = 0`` fixes t2 alone,
    ``expm1(a t2) = A1*expm1(aT)/(A1 - A2)``, and the position then gives lambda,
    ``delta = lambda*(A1*T^2*phi2(aT) + (A2 - A1)*t2^2*phi2(a t2))``. A1 has the sign of the move.
    """
    delta = target - x0[0]
    a, big_t = axis.a, t_sync
    a1, a2 = (axis.acc_pos, axis.acc_neg) if delta > 0.0 else (axis.acc_neg, axis.acc_pos)
    q = a1 * big_t * arcs.phi1_f(a * big_t) / (a1 - a2)  # t2 at a = 0; expm1(a t2) = a*q
    w = a * q
    if not w > -1.0:
        return None, math.nan
    t2 = q * arcs.log1p_ratio_f(w)
    den = a1 * big_t * big_t * arcs.phi2_f(a * big_t) + (a2 - a1) * t2 * t2 * arcs.phi2_f(a * t2)
    lam = delta / den
    return (lam, t2) if 0.0 < lam < 1.0 and 0.0 <= t2 <= big_t else (None, math.nan)



def plan_synchronized(axes: Sequence[AxisModel], x0s, targets, names: Sequence[str] | None = None) -> SyncPlan:
    """Plans that bring every axis to its target at rest at the same, minimum common time.

    Args:
        axes: the axis models, shape (n,).
        x0s: initial states ``(position [m], velocity [m/s])``, one per axis.
        targets: target positions [m], one per axis.
        names: axis names for messages (default: ``axis 0``, ``axis 1``, ...).

    Returns:
        A :class:`SyncPlan`; see the module docstring for the choices at the target and at the feasibility edge.

    Raises:
        InvalidParameter: mismatched lengths, no axis, non-finite states or targets.
        InfeasibleStateError: an unstable axis (a > 0) starts outside its feasible velocity band.
        SyncError: a scaled plan cannot end at ``t_sync`` to :data:`REL_TOL` (see the module docstring).
    """
    axes = tuple(axes)
    x0s = list(x0s)
    targets = list(targets)
    n = len(axes)
    if n == 0 or len(x0s) != n or len(targets) != n:
        raise InvalidParameter(
            f"plan_synchronized needs one x0 and one target per axis and at least one axis, got {n} axes, "
            f"{len(x0s)} x0s and {len(targets)} targets"
        )
    labels = [repr(str(s)) for s in names] if names is not None else [str(i) for i in range(n)]
    if len(labels) != n:
        raise InvalidParameter(f"names must have one entry per axis ({n}), got {len(labels)}")
    states = [_pair(x0, i) for i, x0 in enumerate(x0s)]
    tgts = []
    for i, t in enumerate(targets):
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise InvalidParameter(f"targets[{i}] must be a number, got {t!r}") from None
        if not math.isfinite(t):
            raise InvalidParameter(f"targets[{i}] must be finite, got {t!r}")
        tgts.append(t)
    own_plans = []
    for i, (axis, x0, t) in enumerate(zip(axes, states, tgts, strict=True)):
        if not isinstance(axis, AxisModel):
            raise InvalidParameter(f"axes[{i}] must be an AxisModel, got {type(axis).__name__}")
        try:
            own_plans.append(axis.plan(x0, t))
        except InfeasibleStateError as exc:
            raise InfeasibleStateError(f"axis {labels[i]}: {exc}") from None
    own = tuple(p.duration for p in own_plans)
    slowest = max(range(n), key=lambda i: own[i])
    t_sync = own[slowest]

    scales, plans, delays = [], [], [0.0] * n
    for i, (axis, x0, t) in enumerate(zip(axes, states, tgts, strict=True)):
        if own[i] >= t_sync or own[i] <= HOLD_FRACTION * t_sync:
            # The slowest axis (and ties) run their own plan. An axis at its target at rest, or within rounding of
            # it, holds with its full bounds: stretching a move of ~1e-16 m to T_sync would scale its bounds to
            # ~1e-15 and leave it no force to resist a load with.
            scales.append(1.0)
            plans.append(own_plans[i])
            continue
        closed = _rest_plan(axis, x0, t, t_sync) or _undamped_plan(axis, x0, t, t_sync)
        if closed is not None:
            lam, plan = closed
        else:
            # from rest the closed form starts the iteration (where it was not taken as it is)
            lam0 = _rest_scale(axis, x0, t, t_sync)[0] if x0[1] == 0.0 and not axis.limited else None
            lam = scale_for(axis, x0, t, t_sync, own[i], labels[i], lam0)
            plan = axis.scaled(bound_scale=lam).plan(x0, t)
        short = not abs(plan.duration - t_sync) <= REL_TOL * t_sync and axis.coulomb and plan.duration < t_sync
        if short and x0[1] == 0.0:  # at rest the friction holds it for free: wait, then the own time-optimal move
            lam, plan, delays[i] = 1.0, own_plans[i], t_sync - own[i]
        elif short:
            raise SyncError(
                f"axis {labels[i]}: friction bounds the slow-down: at the lowest bound scale that still moves it "
                f"({lam!r}, where the inputs barely exceed the friction and a moving axis coasts) T* = "
                f"{plan.duration!r} s, short of T_sync = {t_sync!r} s, and moving ({x0[1]!r} m/s) it cannot "
                "wait; bound scaling cannot synchronize this move"
            )
        if not abs(delays[i] + plan.duration - t_sync) <= REL_TOL * t_sync:
            raise SyncError(
                f"axis {labels[i]}: the closest bound scale {lam!r} gives T* = {plan.duration!r} s, not T_sync = "
                f"{t_sync!r} s to {REL_TOL:g} relative (T*(lambda) is ill-conditioned there: an unstable axis "
                f"hovering at its feasibility edge for a*T_sync = {axis.a * t_sync:.3g})"
            )
        scales.append(lam)
        plans.append(plan)
    return SyncPlan(t_sync, own, tuple(scales), tuple(plans), slowest, tuple(delays))


HOLD_FRACTION = 1e-6  # an axis whose own T* is below this fraction of T_sync holds instead of being stretched


__all__ = ["REL_TOL", "SyncError", "SyncPlan", "plan_synchronized"]
