"""A sampled path controller: every axis tracks the exact line (or polyline) plan, tick by tick.

The plan (:class:`~tmc_mujoco.core.line.LinePlan` or :class:`~tmc_mujoco.core.path.PathPlan`) gives every axis's
state on the line at every instant. Each tick, each axis gets the input of a two-tick deadbeat step on its exact
one-period map (:class:`~tmc_mujoco.core.discrete.TickMap`): the first of the two constant inputs that carry the
measured state onto the plan's state two ticks ahead, clipped to the bounds. Two ticks, not one: one input per axis
can place either the position or the velocity after one tick, not both; over two ticks it places both, so the state
(not only the position) is back on the line. While nothing saturates the tool is exactly on the plan at every tick
after the first two; what is left is the motion within a tick under a held input, which leaves the line because the
axes respond with different time constants (:func:`held_deviation_bound`). After the plan's end the reference is the
goal at rest, so the same law lands on it exactly and holds it (the hold input is 0 at rest).

The plan to track is made for it (:func:`~tmc_mujoco.core.line_ticks.tick_aligned_line`): its switch and its end
fall on ticks, so no input has to change inside a tick, and its bounds are narrowed a little for the simulator's own
map. A polyline's next segment starts at the first tick at which every axis is at the corner at rest (to 1e-9), so
an axis that lags at a corner is waited for instead of being left behind. A saturated axis (a load, or a controller
model that over-estimates the gain) is clipped and falls behind while the others keep to the plan: the tool then
leaves the line (measured 11 mm with b over-estimated by 20 %); the re-plan from the projected state exists but is
off (:attr:`PathController.SATURATION_TOL`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..core.axis import AxisModel
from ..core.discrete import TickMap


class PathController:
    """Tracks a line or path plan with every axis.

    Args:
        models: the controller's model of each axis (bounds, and the map where ``tick_maps`` is None).
        period: control period h [s].
        plan: a :class:`~tmc_mujoco.core.line.LinePlan` or :class:`~tmc_mujoco.core.path.PathPlan`.
        tick_maps: the exact one-period map of each axis (as the simulator steps it), or None.
        t_start: time [s] of the plan's start.
    """

    name = "path"
    #: An input beyond its bound by more than this (relative) triggers a re-plan from the projected state. Off
    #: (inf) by default: measured on the gantry, re-planning at every saturated tick left the line by ~0.9 mm, while
    #: clipping with the bound headroom of the run's plan stays within 0.2-4 um.
    SATURATION_TOL = math.inf

    #: A corner is reached when every axis is within (1e-9 m, 1e-9 m/s) of it: the deadbeat lands to rounding.
    CORNER_TOL = (1e-9, 1e-9)
    #: Ticks past a segment's planned end after which the next one starts anyway (a load holds an axis off).
    CORNER_WAIT = 50

    def __init__(self, models: Sequence[AxisModel], period: float, plan, tick_maps: Sequence[TickMap] | None = None,
                 t_start: float = 0.0):
        self.models = tuple(models)
        self.period = float(period)
        self.segments = list(getattr(plan, "segments", (plan,)))
        self.maps = (tuple(tick_maps) if tick_maps is not None
                     else tuple(TickMap.zero_order_hold(m.a, m.b, period) for m in self.models))
        self.t_start = float(t_start)
        self.k = 0  # the segment being tracked
        self.ticks = 0  # whole ticks into the current segment's plan (its clock is ticks*h: no summed rounding)
        self.replans = 0
        self.corner_ticks: list[int] = []  # ticks (from the start) at which each further segment started

    def _reference(self, tau: float) -> np.ndarray:
        # past its end a segment's plan is its corner at rest: the next one starts only from there (see __call__)
        return np.asarray(self.segments[self.k].state_at(tau))

    def __call__(self, t: float, xs: Sequence[float], vs: Sequence[float]) -> list[float]:
        """Inputs u (above the hold) for the tick that starts at time ``t`` [s] in state ``xs`` [m], ``vs`` [m/s]."""
        h = self.period
        if t < self.t_start - 0.5 * h:
            return [0.0] * len(self.models)
        seg = self.segments[self.k]
        if self.clock >= seg.duration * (1.0 - 1e-12) and self.k + 1 < len(self.segments) and self._at_corner(
                seg, xs, vs):
            # The next segment starts from rest at the corner, on this tick: starting it on the clock while an axis
            # still lags (a plan switches its bang between ticks) leaves that axis behind on a bound it cannot
            # recover from, and it winds up and overshoots the next corner.
            self.ticks = 0
            self.k += 1
            self.corner_ticks.append(int(round((t - self.t_start) / h)))
        u = self._deadbeat(xs, vs, self._reference(self.clock + 2.0 * h))
        if self._saturated(u) and self.clock + 2.0 * h < self.segments[self.k].duration:
            # A load or a model error asks for more than a bound: re-plan the rest of the segment from the state
            # projected on the line (its time-optimal tail from the measured path speed), so the axes stay together
            # on the line rather than on the old clock.
            if self._replan(xs, vs):
                u = self._deadbeat(xs, vs, self._reference(self.clock + 2.0 * h))
        self.ticks += 1
        return [min(max(ui, m.u_min), m.u_max) for m, ui in zip(self.models, u, strict=True)]

    @property
    def clock(self) -> float:
        """Time [s] on the current segment's plan."""
        return self.ticks * self.period

    def _at_corner(self, seg, xs, vs) -> bool:
        """Every axis at the segment's end at rest, within :data:`CORNER_TOL` (or the wait ran out)."""
        if self.clock >= seg.duration + self.CORNER_WAIT * self.period:
            return True
        tol_x, tol_v = self.CORNER_TOL
        return all(abs(x - g) <= tol_x and abs(v) <= tol_v for x, v, g in zip(xs, vs, seg.goal, strict=True))

    def _saturated(self, u) -> bool:
        tol = self.SATURATION_TOL
        return any(ui > m.u_max * (1.0 + tol) or ui < m.u_min * (1.0 + tol) for m, ui in zip(self.models, u,
                                                                                               strict=True))

    def _replan(self, xs, vs) -> bool:
        from ..core.line import plan_line
        from ..errors import TmcError

        seg = self.segments[self.k]
        d = np.asarray(seg.direction)
        p0, goal = np.asarray(seg.start), np.asarray(seg.goal)
        s = float((np.asarray(xs) - p0) @ d)
        v = max(float(np.asarray(vs) @ d), 0.0)
        if not 0.0 < s < seg.length:
            return False
        try:
            new = plan_line(self.models, tuple(p0 + s * d), tuple(goal), v0=v)
        except TmcError:  # too fast to stop by the goal: keep the old plan, the inputs clipped
            return False
        self.segments[self.k] = new
        self.ticks = -1  # so that the reference two ticks ahead is the new plan one tick in
        self.replans += 1
        return True

    def _deadbeat(self, xs, vs, ref) -> list[float]:
        """Per axis, the first of two constant inputs that carry (x, v) to ``ref`` in two ticks of its map."""
        out = []
        for tm, x, v, (xr, vr) in zip(self.maps, xs, vs, ref, strict=True):
            # after one tick with u0: x1 = x + al v + ga u0 + c1, v1 = be v + de u0 + c2; then u1 the same way
            al, be, ga, de, c1, c2 = tm.alpha, tm.beta, tm.gamma, tm.delta, tm.c1, tm.c2
            x_free = x + al * v + c1
            v_free = be * v + c2
            # x2 = x_free + ga u0 + al (v_free + de u0) + ga u1 + c1,  v2 = be (v_free + de u0) + de u1 + c2
            rx = xr - (x_free + al * v_free + c1)
            rv = vr - (be * v_free + c2)
            # [[ga + al de, ga], [be de, de]] @ [u0, u1] = [rx, rv]
            m00, m01, m10, m11 = ga + al * de, ga, be * de, de
            det = m00 * m11 - m01 * m10
            out.append((rx * m11 - m01 * rv) / det)
        return out


def held_deviation_bound(plan, models: Sequence[AxisModel], period: float, samples: int = 4000) -> float:
    """Bound [m] on the tool's distance from the line within one tick when every axis starts the tick on the plan's
    state and holds one input: each axis then moves as a constant-input arc of its own drift a_i, and the arcs agree
    to second order in the time into the tick but not at the third (``x_i''' = a_i x_i''``), so the distance is at
    most ``h^3/6 * max_t |P_perp (a_i d_i v'(t))_i|`` plus the next order, ``h^4/24 * |P_perp (a_i^2 d_i v')|``.
    For a polyline, the largest over its segments."""
    segs = getattr(plan, "segments", (plan,))
    worst = 0.0
    for seg in segs:
        if seg.duration == 0.0:
            continue
        d = np.asarray(seg.direction)
        a = np.array([m.a for m in models])
        acc = np.abs(seg.path_at(np.linspace(0.0, seg.duration, samples))[:, 2]).max()
        h = period
        terms = []
        for k, fact in ((1, 6.0), (2, 24.0)):
            w = a**k * d
            perp = w - (w @ d) * d
            terms.append(h ** (k + 2) / fact * float(np.linalg.norm(perp)) * acc)
        worst = max(worst, sum(terms))
    return worst
