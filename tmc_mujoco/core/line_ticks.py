"""A line plan whose bang changes fall on control ticks, for a sampled controller to follow exactly.

The exact line plan switches from the upper to the lower envelope at an instant between two ticks, and ends between
two ticks. A zero-order hold cannot reproduce a switch inside a tick: the binding axis, on its bound on both sides,
loses up to a tick of acceleration there and has no headroom to make it up, so it arrives late. Here the plan of
slightly narrowed bounds is made to switch and to end exactly on ticks instead: the accelerating bounds (the input
bound each axis uses on the upper envelope) are scaled by ``lambda_u`` and the braking ones by ``lambda_d``, and the
two are solved, by Newton on their logarithms, for the accelerating time ``n_s*h`` and the braking time ``n_b*h``.
The tick counts tried are the fewest in all at or above the exact plan's on bounds narrowed by ``headroom``, with the
switch on the tick before or after its own (neither scale may rise above 1, so this fits only where the plan's
times are close below whole ticks), and then each phase's own count rounded up. Each input then changes only at
ticks, and the sampled controller can follow every arc with the headroom left for the simulator's own one-tick map;
the plan is at most about a tick longer than the exact one in each phase.

A plan that cruises at a velocity cap has a third phase, and a third unknown: every cap is scaled by ``mu`` <= 1, so
that the cruise too starts and ends on ticks, on or under the caps (:func:`_aligned_cruise`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import InfeasibleStateError
from .line import ACCELERATE, BRAKE, CRUISE, LinePlan, plan_line


def _cruise_time(plan: LinePlan) -> float:
    return sum(a.duration for a in plan.arcs if a.kind == CRUISE)


def _phase_times(plan: LinePlan) -> tuple[float, float]:
    t_acc = sum(a.duration for a in plan.arcs if a.kind == ACCELERATE)
    t_brk = sum(a.duration for a in plan.arcs if a.kind == BRAKE)
    return t_acc, t_brk


def _split_scaled(axes, direction, lam_up: float, lam_down: float):
    """The axes with the bound used on the upper envelope scaled by ``lam_up`` and the other by ``lam_down``."""
    out = []
    for ax, di in zip(axes, direction, strict=True):
        # along +d the upper envelope is the axis's acceleration in the direction of d_i
        up_is_max = (ax.b * di) > 0.0
        s_max, s_min = (lam_up, lam_down) if up_is_max else (lam_down, lam_up)
        out.append(dataclasses.replace(ax, u_max=ax.u_max * s_max, u_min=ax.u_min * s_min))
    return out


def tick_aligned_line(axes, start, goal, period: float, headroom: float = 1e-3, max_iter: int = 30,
                      v0: float = 0.0) -> LinePlan:
    """The line plan from ``start`` (at path speed ``v0``) to ``goal`` at rest whose switch and end fall on ticks of
    ``period`` [s].

    Args:
        axes: the axis models (as :func:`~tmc_mujoco.core.line.plan_line`).
        start, goal: points [m].
        period: control period h [s].
        headroom: relative narrowing of every bound before the tick alignment (kept for the simulator's map).
        max_iter: Newton iterations at most.
        v0: path speed at the start [m/s] (a re-plan from a moving state; as :func:`~tmc_mujoco.core.line.plan_line`).

    Returns:
        The aligned plan, or the plan on bounds narrowed by ``headroom`` where no alignment is found (a phase
        shorter than two ticks, no convergence).

    Raises:
        InfeasibleStateError: ``v0`` too fast to stop by the goal on the narrowed bounds (from ``plan_line``).
    """
    base = [ax.scaled(bound_scale=1.0 - headroom) for ax in axes]
    plan = plan_line(base, start, goal, v0)
    if plan.length == 0.0:
        return plan
    if any(a.kind == CRUISE for a in plan.arcs):
        return _aligned_cruise(base, start, goal, v0, plan, period, max_iter)
    t_acc, t_brk = _phase_times(plan)
    if t_acc < 2.0 * period or t_brk < 2.0 * period:
        return plan
    for goals in _tick_goals(t_acc, t_brk, period):
        aligned = _aligned(base, start, goal, v0, plan, goals, max_iter)
        if aligned is not None:
            return aligned
    return plan


def _tick_goals(t_acc: float, t_brk: float, period: float) -> list[tuple[float, float]]:
    """The (accelerating, braking) times on ticks to try, shortest first: the fewest ticks in all, with the switch
    on the tick before or after the narrowed plan's, then each phase rounded up on its own (a tick longer where the
    first do not fit the bounds)."""
    n_acc, n_brk = t_acc / period - 1e-9, t_brk / period - 1e-9
    total = math.ceil(n_acc + n_brk)
    pairs = [(math.floor(n_acc), total - math.floor(n_acc)), (math.ceil(n_acc), total - math.ceil(n_acc)),
             (math.ceil(n_acc), math.ceil(n_brk))]
    out = []
    for na, nb in pairs:
        if na >= 2 and nb >= 2 and (na * period, nb * period) not in out:
            out.append((na * period, nb * period))
    return out


def _aligned(base, start, goal, v0: float, plan: LinePlan, goals: tuple[float, float], max_iter: int):
    """The plan of ``base`` with its two phase scales solved (Newton on their logarithms) for the phase times
    ``goals``, never above the narrowed bounds; None if that does not converge."""
    s = [0.0, 0.0]  # log of (lambda_u, lambda_d) relative to the narrowed bounds

    def times(su: float, sd: float) -> tuple[LinePlan, float, float]:
        try:
            p = plan_line(_split_scaled(base, plan.direction, math.exp(su), math.exp(sd)), start, goal, v0)
        except InfeasibleStateError:  # from a moving start, narrower brakes may no longer stop by the goal
            return plan, math.nan, math.nan
        return (p, *_phase_times(p)) if not any(a.kind == CRUISE for a in p.arcs) else (p, math.nan, math.nan)

    h = 1e-7
    for _ in range(max_iter):
        p, ta, tb = times(*s)
        ra, rb = ta - goals[0], tb - goals[1]
        if abs(ra) <= 1e-12 * goals[0] and abs(rb) <= 1e-12 * goals[1]:
            return p
        _, ta_u, tb_u = times(s[0] + h, s[1])
        _, ta_d, tb_d = times(s[0], s[1] + h)
        j = ((ta_u - ta) / h, (ta_d - ta) / h, (tb_u - tb) / h, (tb_d - tb) / h)
        det = j[0] * j[3] - j[1] * j[2]
        if not (math.isfinite(det) and det != 0.0):
            return None
        du = (ra * j[3] - j[1] * rb) / det
        dd = (j[0] * rb - ra * j[2]) / det
        s = [s[0] - du, s[1] - dd]
        if not (s[0] <= 0.0 + 1e-6 and s[1] <= 0.0 + 1e-6):  # never above the narrowed bounds (to the FD step)
            return None
    return None


def _aligned_cruise(base, start, goal, v0: float, plan: LinePlan, period: float, max_iter: int) -> LinePlan:
    """The plan with a cruise whose three phases (accelerating, cruising, braking) last whole ticks: the two phase
    scales and a scale ``mu`` <= 1 of every velocity cap solved (Newton on their logarithms) for the three times. A
    cruise that starts or ends inside a tick makes the two-tick deadbeat overshoot the cap there and clip (measured:
    x at 0.250348 m/s against its 0.25 m/s cap, and a re-plan). The tick counts tried: the fewest in all, with each
    bang phase rounded down or up, then one more tick; the unaligned plan where none converges."""
    times0 = (*_phase_times(plan), _cruise_time(plan))
    if min(times0) < 2.0 * period:
        return plan
    n = [t / period - 1e-9 for t in times0]
    total = math.ceil(sum(n))
    for extra in (0, 1):
        for na in (math.floor(n[0]), math.ceil(n[0])):
            for nb in (math.floor(n[1]), math.ceil(n[1])):
                nc = total + extra - na - nb
                if min(na, nb, nc) < 2:
                    continue
                aligned = _solve_cruise(base, start, goal, v0, plan, (na * period, nb * period, nc * period),
                                        max_iter)
                if aligned is not None:
                    return aligned
    return plan


def _solve_cruise(base, start, goal, v0: float, plan: LinePlan, goals: tuple[float, float, float], max_iter: int):
    """As :func:`_aligned`, with the velocity caps' scale as a third unknown for the cruise's time."""
    def times(x):
        su, sd, sc = (math.exp(c) for c in x)
        axes = [dataclasses.replace(ax, v_max=ax.v_max * sc) for ax in _split_scaled(base, plan.direction, su, sd)]
        try:
            p = plan_line(axes, start, goal, v0)
        except InfeasibleStateError:
            return plan, np.full(3, math.nan)
        if not any(a.kind == CRUISE for a in p.arcs):
            return p, np.full(3, math.nan)
        return p, np.array([*_phase_times(p), _cruise_time(p)])

    x, goal_t, h = np.zeros(3), np.asarray(goals), 1e-7
    for _ in range(max_iter):
        p, t = times(x)
        r = t - goal_t
        if not np.all(np.isfinite(r)):
            return None
        if np.all(np.abs(r) <= 1e-12 * goal_t):
            return p
        jac = np.column_stack([(times(x + h * e)[1] - t) / h for e in np.eye(3)])
        try:
            x = x - np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            return None
        if not (np.all(np.isfinite(x)) and np.all(x <= 1e-6)):  # never above the narrowed bounds or the caps
            return None
    return None
