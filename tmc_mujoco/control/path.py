"""The path law: every axis tracks the exact polyline plan (a line is a path of one segment), tick by tick.

The plan (:class:`~tmc_mujoco.core.path.PathPlan`, which the law makes itself from the waypoints) gives every axis's
state on the line at every instant. Each tick, each axis gets the input of a two-tick deadbeat step on its exact
one-period map (:class:`~tmc_mujoco.core.discrete.TickMap`): the first of the two constant inputs that carry the
measured state onto the plan's state two ticks ahead, clipped to the bounds. Two ticks, not one: one input per axis
can place either the position or the velocity after one tick, not both; over two ticks it places both, so the state
(not only the position) is back on the line. While nothing saturates and the axes share one drift, the tool is
exactly on the plan at every tick after the first two; with different drifts a non-binding axis would need an input
that varies within a tick, so its state at a tick is off the plan by up to ``h^3/6*|a_i - a_j|*max|s''|`` (and lands
exactly all the same). Between ticks the motion under a held input leaves the line because the axes respond with
different time constants (:func:`held_deviation_bound`). After the plan's end the reference is the
goal at rest, so the same law lands on it exactly and holds it (the hold input is 0 at rest).

The plan to track is made for it (:func:`~tmc_mujoco.core.line_ticks.tick_aligned_line`): its switch and its end
fall on ticks, so no input has to change inside a tick, and its bounds are narrowed a little for the simulator's own
map. It is planned on the map itself, whatever the integrator: in the coordinates ``z = x - L*v``, ``V = kappa*v``
each axis's map is exactly the zero-order hold of a continuous axis (:mod:`.path_models`), so the line is planned
for those axes and the references are taken back to ``(x, v)``. On RK4 this is the continuous plan; on MuJoCo's
Euler family (positions ahead of the hold by about h/2 per unit of velocity) a plan on the continuous axes asked for
twice the bound at the start and more than the bound when braking, and the re-plans that followed arrived tens of
ticks late. A polyline's next segment starts at the first tick at which every axis is at the corner at rest (to
1e-9), so an axis that lags at a corner is waited for instead of being left behind.

Model error and loads. Each tick the controller compares the velocity each axis reached with its map's prediction
for the input applied: the difference, as an input, is what the axis lost (a load, a gain or damping error). A
low-passed copy is added to the next input (a disturbance observer, :attr:`PathController.OBSERVER_GAIN`); after an
input of at least half a bound, the input the map needed over the one applied is the axis's authority. When an input
would still be clipped, the rest of the segment is re-planned from the state projected on the line (tick-aligned,
from the projected path speed), every saturated axis's bounds narrowed to its authority less
:attr:`PathController.MARGIN`: the axes then move together on the slower line instead of one lagging on the old
clock. An axis less damped than its model brakes worse than planned, which a clipped input would show only once the
braking has started, too late to stop by the goal; so the lost input is also fitted as load + gain + damping parts
(:class:`_DampingFit`), and where the fit shows less damping before the braking starts, the segment is re-planned on
the fitted drift. Past the plan, an axis whose deadbeat input is far beyond its bound (it overshot) goes bang-bang on
its switching curve until the deadbeat fits again: a saturated two-tick deadbeat winds up and rings for seconds.

Dry friction (a model's ``coulomb``): along a segment it is an input offset of each axis's direction of motion, so
the plan is made on the bounds less that offset (:func:`~.path_models.sliding_models`). Near standstill the
simulator's friction is not Coulomb's: its constraint is unsaturated and the acceleration is its reference ``-r*v``
whatever the input, which weakens the last tick of every stop. Where the map carries that law (``TickMap.soft``),
each axis's two inputs are solved on it exactly (:mod:`.friction_landing`: clear of the band they are the sliding
deadbeat's), and an axis whose last two ticks cannot make up the band's loss within its bounds (the binding one)
brakes on its bound for the few ticks before them that it needs (:meth:`PathController._landing`), so that every
axis lands on the plan's tick. The observer learns only from ticks on which the input had its sliding effect
(elsewhere it holds its estimate), and an axis within :attr:`PathController.REST` of a goal at rest gets the hold,
which the friction keeps. Under a model error the exact pair can amplify the band's misprediction into a two-tick
ring; after :attr:`PathController.MAX_FLIPS` sign changes past the plan the axis is driven without the band's law,
and the observer breaks it free.

Measured on the bundled gantry, with its dry friction (1 ms ticks; the tool's largest distance from the line over
every physics step, the arrival after the true plant's exact line time, on (0,0,0)->(0.3,0.2,0.1) / ->(0.1,0.4,-0.05);
in brackets, frictionless with the input clipped and the plan kept, as before): nominal 0.56 / 3.2 um, 1.4 / 0.6
ticks (the binding axis braking on its bound before its landing leaves the line), final error < 1e-15 m; b x 1.2 (the
plant weaker than the model) 2.9 / 1.8 um, 12 / 10 ticks (134 mm and never arriving / 11 mm, 414 ticks); b x 0.8
0.44 um, 82 ticks on the second (0.1 um, 98: the plan believes a weaker axis); a x 0.8 3.4 nm, 15 ticks (7.8 mm, 396);
a x 1.2 95 nm, 2.4 ticks (1.3 mm, 192); a load of 10 % of the binding axis's bound against it for 0.2 s while it
accelerates 0.15 / 0.11 um, 38 / 34 ticks (69 mm and never / 10 mm, 430); final error < 2e-11 m in all. Not covered:
a load that pushes an axis on while it brakes on its bound overshoots the goal, since what is left of the bound
cannot stop it in time (8.2 mm for 10 % of x's bound from 0.4 s to 0.6 s on the first line; it lands 174 ticks late).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from ..core.axis import AxisModel
from ..core.discrete import TickMap
from ..core.line_ticks import tick_aligned_line
from ..core.path import PathPlan
from ..errors import TmcError
from .base import Law
from .friction_landing import exact_pair, landing_ticks, lost_input
from .path_models import map_frame, map_models, sliding_models, sliding_path


class PathController(Law):
    """Tracks the polyline through ``waypoints`` with every axis.

    Args:
        models: the controller's model of each axis (bounds, and the map where ``tick_maps`` is None).
        period: control period h [s].
        waypoints: the path's points [m], shape (n_points, n_axes), at least two.
        tick_maps: the exact one-period map of each axis (as the simulator steps it), or None (the hold of
            ``models``). The plan (:attr:`plan`) is made on :func:`~.path_models.map_models` of the two.
        t_start: time [s] of the plan's start.

    Raises:
        InvalidParameter: waypoints that are not a path (:func:`~tmc_mujoco.core.path.plan_path`).
    """

    name = "path"
    #: Relative narrowing of every bound in the plan and its re-plans, kept for the simulator's own one-tick map (it
    #: differs from the zero-order hold of the continuous axis by O(a*h)) and for the friction's band at each stop
    #: (see :mod:`.friction_landing`); measured on the bundled gantry with its friction: 3e-4 arrives 0.6-1.4 ticks
    #: after the exact line; 1e-3 a tick later on (0,0,0)->(0.1,0.4,-0.05); 1e-4 leaves y too little to land through
    #: the band at the end of the three-segment polyline of the tests, and it arrives two ticks late.
    HEADROOM = 3e-4
    #: An input beyond its bound by more than this (relative) is clipped: the axis falls behind the plan, so the
    #: rest of the segment is re-planned from the projected state on the axis's measured authority.
    SATURATION_TOL = 1e-9
    #: Relative narrowing of a re-planned axis's bounds below its measured authority: the deadbeat's room to pull
    #: the axes back onto the new plan (and to absorb an authority that keeps falling, as damping error does).
    MARGIN = 0.02

    #: Weight of the newest tick in the estimate of each axis's lost input (a low-pass; see :meth:`_inputs`).
    #: With the two-tick deadbeat on a map whose gain is off by a factor g, the loop's spectral radius is 0.80 at
    #: g = 1, 0.90 at g = 1.25 and 1.02 at g = 1.3 (a weight of 1, no filter, is unstable above g = 1).
    OBSERVER_GAIN = 0.2

    #: Ticks into a segment's plan before a fitted drift may re-plan it (the fit needs the speed to have grown).
    DRIFT_TICKS = 20

    #: Past the plan, an axis whose deadbeat input exceeds its bound this many times over goes bang-bang instead.
    FAR = 2.0

    #: A corner is reached when every axis is within (1e-9 m, 1e-9 m/s) of it: the deadbeat lands to rounding.
    CORNER_TOL = (1e-9, 1e-9)
    #: Ticks past a segment's planned end after which the next one starts anyway (a load holds an axis off).
    CORNER_WAIT = 50
    #: Sign changes of an axis's input past the plan's end after which its exact landing is given up (see _exact).
    MAX_FLIPS = 6
    #: An axis with the simulator's friction this close (m, m/s) to a reference at rest gets the hold input: the
    #: friction holds it, and landing the last picometres would take an input just past the friction, every tick.
    REST = (1e-10, 1e-10)

    def __init__(self, models: Sequence[AxisModel], period: float, waypoints,
                 tick_maps: Sequence[TickMap] | None = None, t_start: float = 0.0):
        self.models = tuple(models)
        self.period = float(period)
        self.maps = (tuple(tick_maps) if tick_maps is not None
                     else tuple(TickMap.zero_order_hold(m.a, m.b, period) for m in self.models))
        self.t_start = float(t_start)
        self.frames = [map_frame(tm) for tm in self.maps]  # per axis (lead, kappa): the plan's coordinates
        self.plan_models = map_models(self.models, self.maps)
        #: The plan tracked: each segment's line with its switch, its cruise and its end on ticks
        #: (:func:`~tmc_mujoco.core.line_ticks.tick_aligned_line`), so every input changes only at a tick and each
        #: segment ends at rest on a tick, where the next one starts.
        self.plan: PathPlan = sliding_path(self.plan_models, waypoints, self._tick_aligned)
        self.segments = list(self.plan.segments)
        self.k = 0  # the segment being tracked
        self.ticks = 0  # whole ticks into the current segment's plan (its clock is ticks*h: no summed rounding)
        self.replans = 0
        self.corner_ticks: list[int] = []  # ticks (from the start) at which each further segment started
        self.authority = [1.0] * len(self.models)  # response to a large input over the model's, per axis
        self.bound_scale = [1.0] * len(self.models)  # of each axis's bounds in the re-plans
        self.deficit = [0.0] * len(self.models)  # input the axis lost on the tick before (load, model error)
        self.fits = [_DampingFit(m) for m in self.plan_models]
        self.drift = [m.a for m in self.plan_models]  # of each axis in the re-plans
        self._last = None  # (velocities, inputs, friction offsets) of the tick before
        self._held_friction = [0.0] * len(self.models)  # the friction offsets in this tick's inputs
        self._next = [None] * len(self.models)  # per soft axis, the second input of the last exact pair
        self._flips = [0] * len(self.models)  # per axis, sign changes of its input past the current plan's end
        self._landings: tuple = (None, [])  # (segment, each axis's landing ticks) of the current segment

    def _tick_aligned(self, axes, start, goal, v0: float = 0.0):
        return tick_aligned_line(axes, start, goal, self.period, self.HEADROOM, v0=v0)

    def learned(self, i: int) -> dict:
        """What the law has measured of axis ``i``'s plant, as plain data: ``lost_input`` [units of u] (the low-passed
        input the axis lost per tick: minus a steady load, or what a model error takes), ``authority`` (the axis's
        response to a large input over the model's) and ``drift`` [1/s] (the drift the re-plans use: the model's,
        or the fitted one)."""
        return {"lost_input": self.deficit[i], "authority": self.authority[i], "drift": self.drift[i]}

    def held_bound(self) -> float:
        """The tool's distance from the line within one tick under a held input (:func:`held_deviation_bound`)."""
        return held_deviation_bound(self.plan, self.models, self.period)

    def _reference(self, tau: float) -> np.ndarray:
        # past its end a segment's plan is its corner at rest: the next one starts only from there (see __call__)
        return self._on_map(self.segments[self.k].state_at(tau))

    def _on_map(self, states) -> np.ndarray:
        """The axes' states (shape (..., n_axes, 2)) from the plan's coordinates (z, V) to the map's (x, v)."""
        states = np.asarray(states, dtype=float)
        lead, kappa = np.array(self.frames).T
        v = states[..., 1] / kappa
        return np.stack([states[..., 0] + lead * v, v], axis=-1)

    def __call__(self, t: float, xs: Sequence[float], vs: Sequence[float]) -> list[float]:
        """Inputs u (above the hold) for the tick that starts at time ``t`` [s] in state ``xs`` [m], ``vs`` [m/s]."""
        h = self.period
        if t < self.t_start - 0.5 * h:
            return [0.0] * len(self.models)
        self._measure(vs)
        seg = self.segments[self.k]
        if self.clock >= seg.duration * (1.0 - 1e-12) and self.k + 1 < len(self.segments) and self._at_corner(
                seg, xs, vs):
            # The next segment starts from rest at the corner, on this tick: starting it on the clock while an axis
            # still lags (a plan switches its bang between ticks) leaves that axis behind on a bound it cannot
            # recover from, and it winds up and overshoots the next corner.
            self.ticks = 0
            self.k += 1
            self._flips = [0] * len(self.models)
            for fit in self.fits:  # from rest at the corner: what held the axes there says nothing of the move
                fit.reset()
            self.corner_ticks.append(int(round((t - self.t_start) / h)))
        if self._drift_changed():
            self._replan(xs, vs, [])
        u = self._inputs(xs, vs)
        over = self._saturated(u)
        if over and self.clock + 2.0 * h < self.segments[self.k].duration and self._replan(xs, vs, over):
            # A load or a model error asks for more than a bound: the rest of the segment from the state projected
            # on the line, on the authority each saturated axis showed, so the axes stay together on the line
            # rather than one lagging on the old clock.
            u = self._inputs(xs, vs)
        elif over and self.clock + 2.0 * h >= self.segments[self.k].duration:
            # Past the plan, a saturated two-tick deadbeat onto the goal winds up and rings for seconds: the axis
            # goes bang-bang on its switching curve instead, until the deadbeat fits within the bounds again.
            goal = self.segments[self.k].goal
            for i in over:
                m = self.models[i]
                if not m.u_min * self.FAR <= u[i] <= m.u_max * self.FAR:
                    u[i] = float(m.control(xs[i], vs[i], goal[i]))
        self.ticks += 1
        out = [min(max(ui, m.u_min), m.u_max) for m, ui in zip(self.models, u, strict=True)]
        self._count_flips(out)
        self._last = (list(vs), out, self._held_friction)
        return out

    def _inputs(self, xs, vs) -> list[float]:
        """The deadbeat inputs onto the plan two ticks ahead, each plus the input its axis lost on the tick before
        (a disturbance observer: a load, a gain or a damping error changes little from one tick to the next) and
        its friction offset."""
        self._held_friction = self._friction()
        ref = self._reference(self.clock + 2.0 * self.period)
        u = self._deadbeat(xs, vs, ref)
        out = []
        for i, (ui, di, fi) in enumerate(zip(u, self.deficit, self._held_friction, strict=True)):
            if self._exact(i):
                ui, fi = self._soft_input(i, xs[i], vs[i], ref[i]), 0.0
            out.append(ui + di + fi)
        return out

    def _exact(self, i: int) -> bool:
        """Whether axis i is driven on its map's friction law near standstill: it has one, and its input has not
        changed sign :attr:`MAX_FLIPS` times past the plan's end (a model error the exact pair amplifies there, the
        band's response being off by more than the two-tick deadbeat tolerates: the axis is then driven as without
        it, and the observer breaks it free, a few tens of ticks later)."""
        return self.maps[i].soft is not None and self._flips[i] < self.MAX_FLIPS

    def _count_flips(self, out) -> None:
        """Past the plan's end, count each axis's input sign changes against the tick before (see :meth:`_exact`)."""
        if self._last is None or self.clock < self.segments[self.k].duration + self.period:
            return
        for i, (u, u_prev) in enumerate(zip(out, self._last[1], strict=True)):
            self._flips[i] += u * u_prev < 0.0

    def _soft_input(self, i: int, x: float, v: float, ref) -> float:
        """The first input (before the observer's) of the exact two-tick deadbeat onto ``ref`` on a map with the
        simulator's friction near standstill (:func:`~.friction_landing.exact_pair`), the axis's bounds less the
        observer's input, or of its landing (:meth:`_landing`). Where neither lands within the bounds, the sliding
        deadbeat's (unclipped: a saturated input re-plans, as elsewhere)."""
        tm, m, d = self.maps[i], self.models[i], self.deficit[i]
        if ref[1] == 0.0 and abs(x - ref[0]) <= self.REST[0] and abs(v) <= self.REST[1]:
            self._next[i] = None
            return 0.0
        sigma = math.copysign(1.0, self.segments[self.k].direction[i]) if self._held_friction[i] else 0.0
        landing = self._landing(i, x, v, sigma)
        if landing is not None:
            return landing
        # after a pair that ended at rest, its second input and a hold stay at rest: a first start that keeps the
        # landing rather than one two ticks later
        guesses = [(self._next[i], 0.0)] if self._next[i] is not None else []
        pair, affine = exact_pair(tm, x, v, ref, m.u_min - d, m.u_max - d, sigma=sigma, guesses=guesses)
        self._next[i] = None if pair is None else pair[1]
        if pair is not None:
            return pair[0]
        if v == 0.0 and ref[1] == 0.0:
            # stuck off a reference at rest, too close for the exact pair to resolve: the sliding input of the way
            # to go breaks the friction (the frictionless deadbeat's would not, and nothing would change)
            return affine[0] + (math.copysign(1.0, ref[0] - x) - sigma) * tm.friction_offset
        return affine[0]

    def _landing(self, i: int, x: float, v: float, sigma: float) -> float | None:
        """Within :meth:`_landing_ticks` of the segment's planned stop (and 3 or more ticks before it), the first
        input of the landing on the goal that brakes on the bound first and ends with two free ticks; None
        elsewhere, or where it does not land within the bounds."""
        seg, m, d = self.segments[self.k], self.models[i], self.deficit[i]
        left = round(seg.duration / self.period) - self.ticks  # ticks to the planned stop (on a tick if aligned)
        if not 3 <= left <= _braking_ticks(seg, self.period) or left > self._landing_ticks(seg)[i]:
            return None
        brake = _brake_bound(m, self.maps[i], sigma)
        pair, _ = exact_pair(self.maps[i], x, v, (seg.goal[i], 0.0), m.u_min - d, m.u_max - d,
                             middle=(brake - d, left - 2), sigma=sigma)
        if pair is None:
            return None
        self._next[i] = pair[1]
        return pair[0]

    def _landing_ticks(self, seg) -> list[int]:
        """Per axis, the ticks before the segment's planned stop from which its landing leaves the plan
        (:func:`~.friction_landing.landing_ticks`; 2, the plain deadbeat, for an axis without the simulator's
        friction, one that does not move, or a plan whose stop is not on a tick)."""
        if self._landings[0] is not seg:  # only the current segment's: a re-plan replaces it
            h, n_end = self.period, seg.duration / self.period
            aligned = abs(n_end - round(n_end)) <= 1e-6
            states = self._on_map([seg.state_at(seg.duration - n * h) for n in range(_braking_ticks(seg, h) + 1)])
            out = []
            for i, (tm, m, di) in enumerate(zip(self.maps, self.models, seg.direction, strict=True)):
                if tm.soft is None or di == 0.0 or not aligned:
                    out.append(2)
                    continue
                sigma = math.copysign(1.0, di)
                out.append(landing_ticks(tm, states[:, i], seg.goal[i], _brake_bound(m, tm, sigma), m.u_min,
                                         m.u_max, sigma))
            self._landings = (seg, out)
        return self._landings[1]

    def _friction(self) -> list[float]:
        """Per axis, the input that cancels its dry friction over this tick: the friction offset of the segment's
        direction while the plan moves (from a tick before to two after), 0 at rest (the friction then holds)."""
        seg, h = self.segments[self.k], self.period
        moving = any(p[1] != 0.0 for p in seg.path_at(np.array([self.clock - h, self.clock, self.clock + 2.0 * h])))
        return [math.copysign(1.0, di) * tm.friction_offset if moving and di != 0.0 else 0.0
                for tm, di in zip(self.maps, seg.direction, strict=True)]

    @property
    def clock(self) -> float:
        """Time [s] on the current segment's plan."""
        return self.ticks * self.period

    def _measure(self, vs) -> None:
        """From the tick before, per axis: the input its map (without friction) needed for the velocity reached, so
        the input lost (into the observer and the fit) and, after an input of at least half a bound, the authority
        (needed over applied: a small input says little about the gain). At rest a sticking friction is lost input
        too: the observer then builds the input up until the axis breaks free, so a stop short of the goal is not
        held there."""
        if self._last is None:
            return
        for i, (tm, v, v_prev, u, f) in enumerate(zip(self.maps, vs, *self._last, strict=True)):
            if self._exact(i):
                got = lost_input(tm, v_prev, u, v, self.deficit[i])
                if got is None:  # the tick touched the friction's band: nothing to learn from it
                    continue
                lost, u_slide = got
            else:
                u_slide = u - f  # the input the axis's frictionless part saw
                lost = (tm.beta * v_prev + tm.delta * u_slide + tm.c2 - v) / tm.delta
            self.deficit[i] += self.OBSERVER_GAIN * (lost - self.deficit[i])
            m = self.models[i]
            if abs(u_slide) >= 0.5 * (m.u_max if u_slide > 0.0 else -m.u_min):
                self.authority[i] = (u_slide - lost) / u_slide
            self.fits[i].add(u_slide, v_prev, lost)

    def _drift_changed(self) -> bool:
        """Whether, before the current segment brakes, an axis has shown less damping than the drift its plan used
        by enough to matter at the segment's top speed: it would brake worse than planned, and that shows as a
        saturated input only once the braking has started, too late to stop by the goal. (More damping than
        believed only makes braking easier; the saturated acceleration re-plans for that.)"""
        seg = self.segments[self.k]
        t_brake = next((a.t0 for a in seg.arcs if a.kind == "brake"), 0.0)
        if self.clock + 2.0 * self.period >= t_brake or self.ticks < self.DRIFT_TICKS:
            return False
        for i, (m, fit) in enumerate(zip(self.models, self.fits, strict=True)):
            a_fit = fit.drift()
            if a_fit > self.drift[i] and (a_fit - self.drift[i]) * seg.v_peak * abs(seg.direction[i]) > (
                    0.5 * self.MARGIN * abs(m.b) * min(m.u_max, -m.u_min)):
                return True
        return False

    def _at_corner(self, seg, xs, vs) -> bool:
        """Every axis at the segment's end at rest, within :data:`CORNER_TOL` (or the wait ran out)."""
        if self.clock >= seg.duration + self.CORNER_WAIT * self.period:
            return True
        tol_x, tol_v = self.CORNER_TOL
        return all(abs(x - g) <= tol_x and abs(v) <= tol_v for x, v, g in zip(xs, vs, seg.goal, strict=True))

    def _saturated(self, u) -> list[int]:
        """The axes whose input is beyond a bound by more than :attr:`SATURATION_TOL`."""
        tol = self.SATURATION_TOL
        return [i for i, (m, ui) in enumerate(zip(self.models, u, strict=True))
                if ui > m.u_max * (1.0 + tol) or ui < m.u_min * (1.0 + tol)]

    def _replan(self, xs, vs, over: list[int]) -> bool:
        """The rest of the current segment, tick-aligned from the projected state, each axis in ``over`` on bounds
        narrowed to its measured authority less :attr:`MARGIN`. False (the old plan kept) off the segment or when
        the projected speed cannot stop by the goal."""
        seg = self.segments[self.k]
        d = np.asarray(seg.direction)
        p0 = np.asarray(seg.start)
        lead, kappa = np.array(self.frames).T
        vs = np.asarray(vs, dtype=float)
        s = float((np.asarray(xs) - lead * vs - p0) @ d)  # projected in the plan's coordinates (see map_frame)
        v = max(float((kappa * vs) @ d), 0.0)
        if not 0.0 < s < seg.length:
            return False
        for i in over:
            # a load stronger than the bound shows no authority at all: a twentieth of the bound keeps a plan
            authority = min(max(self.authority[i], 0.05), 1.0)
            self.bound_scale[i] = min(self.bound_scale[i], authority * (1.0 - self.MARGIN))
        self.drift = [max(a, fit.drift()) for a, fit in zip(self.drift, self.fits, strict=True)]
        axes = [dataclasses.replace(m.scaled(bound_scale=f), a=a) for m, f, a in
                zip(sliding_models(self.plan_models, seg.direction), self.bound_scale, self.drift, strict=True)]
        try:
            new = self._tick_aligned(axes, tuple(p0 + s * d), seg.goal, v0=v)
        except TmcError:  # too fast to stop by the goal: keep the old plan, the inputs clipped
            return False
        self.segments[self.k] = new
        self.ticks = 0  # the new plan starts at this tick's (projected) state
        self._flips = [0] * len(self.models)
        self.replans += 1
        return True

    def _deadbeat(self, xs, vs, ref) -> list[float]:
        """Per axis, the first of two constant inputs that carry (x, v) to ``ref`` in two ticks of its map (without
        its friction)."""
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


def _braking_ticks(seg, period: float) -> int:
    """Whole ticks of the segment plan's braking arc."""
    t_brake = next((a.t0 for a in seg.arcs if a.kind == "brake"), seg.duration)
    return int((seg.duration - t_brake) / period + 1e-9)


def _brake_bound(model: AxisModel, tm: TickMap, sigma: float) -> float:
    """The input bound that brakes an axis moving with velocity sign ``sigma``."""
    return model.u_min if sigma * tm.delta > 0.0 else model.u_max


def held_deviation_bound(plan: PathPlan, models: Sequence[AxisModel], period: float, samples: int = 4000) -> float:
    """Bound [m] on the tool's distance from the line within one tick when every axis starts the tick on the plan's
    state and holds one input: each axis then moves as a constant-input arc of its own drift a_i, and the arcs agree
    to second order in the time into the tick but not at the third (``x_i''' = a_i x_i''``), so the distance is at
    most ``h^3/6 * max_t |P_perp (a_i d_i v'(t))_i|`` plus the next order, ``h^4/24 * |P_perp (a_i^2 d_i v')|``.
    For a polyline, the largest over its segments."""
    worst = 0.0
    for seg in plan.segments:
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


class _DampingFit:
    """Least squares, with forgetting, of an axis's lost input per tick as ``c + theta_u*u + theta_v*v``: a load is
    ``c``, a gain error ``theta_u`` (input lost in proportion to the input), a damping error ``theta_v`` (in
    proportion to the velocity); the axis's true drift is then ``a - b*theta_v``. A load and a gain error cannot be
    told apart while the input sits on a bound, but the velocity's part can. The regressors are scaled to the bound
    and to 1 m/s; a small ridge keeps an unexcited direction at 0 (at rest, or before the speed has grown). A fit
    that does not explain its ticks (a load switched on or off among them) is not believed."""

    FORGET = 0.995
    RIDGE = 1e-4
    #: Root-mean-square residual (relative to the bound) above which the fit is not believed.
    TRUST = 1e-3

    def __init__(self, model: AxisModel):
        self.model = model
        self.scale = max(model.u_max, -model.u_min)
        self.reset()

    def reset(self) -> None:
        self.gram, self.rhs, self.sq, self.weight = np.zeros((3, 3)), np.zeros(3), 0.0, 0.0

    def add(self, u: float, v: float, lost: float) -> None:
        phi, y = np.array([1.0, u / self.scale, v]), lost / self.scale
        f = self.FORGET
        self.gram = f * self.gram + np.outer(phi, phi)
        self.rhs = f * self.rhs + phi * y
        self.sq = f * self.sq + y * y
        self.weight = f * self.weight + 1.0

    def drift(self) -> float:
        """The fitted drift a [1/s] (the model's where the fit is not believed)."""
        if self.weight == 0.0:
            return self.model.a
        theta = np.linalg.solve(self.gram + self.RIDGE * np.eye(3), self.rhs)
        residual = max(self.sq - float(theta @ self.rhs), 0.0) / self.weight
        if residual > self.TRUST**2:
            return self.model.a
        return self.model.a - self.model.b * float(theta[2]) * self.scale
