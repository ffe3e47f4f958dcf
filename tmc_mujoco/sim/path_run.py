"""A path run: every axis driven by one :class:`~tmc_mujoco.control.path.PathController` from the control callback.

The run is the ordinary one (:mod:`tmc_mujoco.sim.run`: the same model, identification, disturbances, health
checks and result) with two differences: one controller computes the inputs of all axes together, and the physics is
stepped one step at a time so the tool's distance from the path is measured after every physics step, not only at
ticks (the health checks of :mod:`.health` too). Both modes: ``callback`` (every tick from MuJoCo's control
callback) and ``batched``, which here is the same run with the controller called from the Python loop before each
tick and no callback (the path controller's output changes every tick, so the held stretches are one tick long; what
it saves is MuJoCo calling into Python at every RK4 stage). The two give bitwise the same result (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from ..control.path import PathController, held_deviation_bound
from ..control.path_models import map_models, sliding_models
from ..core.line import plan_line
from ..core.line_ticks import tick_aligned_line
from ..core.path import PathPlan, plan_path
from ..errors import ScenarioError
from ..scenario import MAX_TICKS
from .model import keyframe_id
from .plant import identify_tick_map
from .run import _Run, execute
from .run import run as run_axes


@dataclass(frozen=True)
class PathTrace:
    """What a path run adds to its :class:`~tmc_mujoco.result.RunResult`.

    Attributes:
        plan: the plan on the plant's own models, their dry friction taken off their bounds along each segment
            (``t_line = plan.duration``).
        controller_plan: the plan the controller tracked, on the continuous twins of its one-tick maps
            (:func:`~tmc_mujoco.control.path_models.map_models`; positions ``x - L*v``, velocities ``kappa*v``).
        t_start: start of the move [s].
        step_time: time of every physics step [s], shape (M,); step_pos: the tool (axis positions) there [m],
            shape (M, n_axes).
        deviation: the tool's distance from the polyline at every physics step [m], shape (M,).
        max_deviation: its maximum [m]; held_bound: the bound under a held input [m]
            (:func:`~tmc_mujoco.control.path.held_deviation_bound`).
        replans: how often the controller re-planned from the projected state (a bound was exceeded, or an axis
            showed less damping than its model).
    """

    plan: PathPlan
    controller_plan: PathPlan
    t_start: float
    step_time: np.ndarray
    step_pos: np.ndarray
    deviation: np.ndarray
    max_deviation: float
    held_bound: float
    replans: int


def polyline_distance(points: np.ndarray, waypoints) -> np.ndarray:
    """Distance [m] of each point (shape (M, n)) from the polyline through ``waypoints`` (shape (K, n))."""
    w = np.asarray(waypoints, dtype=float)
    best = np.full(len(points), np.inf)
    for p, q in zip(w, w[1:], strict=False):
        seg = q - p
        length = math.hypot(*seg)  # not seg @ seg: a segment shorter than ~1e-154 m has a squared length of 0
        lam = np.clip((points - p) @ (seg / length) / length, 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - p - lam[:, None] * seg, axis=1))
    return best


#: Relative narrowing of every bound in the controller's plan, kept for the simulator's own one-tick map (it
#: differs from the zero-order hold of the continuous axis by O(a*h)) and for the friction's band at each stop (see
#: :mod:`tmc_mujoco.control.friction_landing`); measured on the bundled gantry with its friction: 3e-4 arrives 0.6-1.4
#: ticks after the exact line; 1e-3 a tick later on (0,0,0)->(0.1,0.4,-0.05); 1e-4 leaves y too little to land
#: through the band at the end of the three-segment polyline of the tests, and it arrives two ticks late.
HEADROOM = 3e-4


def sliding_path(models, waypoints, plan=plan_line) -> PathPlan:
    """The path through ``waypoints``, each segment planned by ``plan(axes, start, goal)`` on the axes as they slide
    along it (:func:`~tmc_mujoco.control.path_models.sliding_models`: dry friction moved into the bounds)."""
    nominal = plan_path(models, waypoints)  # validates the waypoints
    segments, starts, t = [], [], 0.0
    for seg in nominal.segments:
        seg = plan(sliding_models(models, seg.direction), seg.start, seg.goal)
        segments.append(seg)
        starts.append(t)
        t += seg.duration
    return PathPlan(nominal.waypoints, tuple(segments), tuple(starts))


def controller_plan(models, waypoints, period: float) -> PathPlan:
    """The plan the controller tracks (``models``: :func:`~tmc_mujoco.control.path_models.map_models` of its maps): each
    segment's line with its switch, its cruise and its end on ticks
    (:func:`~tmc_mujoco.core.line_ticks.tick_aligned_line`), so every input changes only at a tick and each
    segment ends at rest on a tick, where the next one starts."""
    return sliding_path(models, waypoints, lambda axes, p, q: tick_aligned_line(axes, p, q, period, HEADROOM))


class PathRun(_Run):
    """A :class:`~tmc_mujoco.sim.run._Run` whose axes follow one path plan (see the module docstring)."""

    def __init__(self, scenario, m, ids, messages=None, true_plan: PathPlan | None = None):
        super().__init__(scenario, m, ids, messages)
        spec = scenario.path
        self.t_start = spec.start
        key = keyframe_id(m, scenario.keyframe)
        qpos0 = m.key_qpos[key] if key >= 0 else m.qpos0
        models = [ax.controller.base_model for ax in self.axes]
        maps = [identify_tick_map(m, ax.ident, self.period, qpos0, damping_scale=scenario.mismatch_a,
                                  gain_scale=scenario.mismatch_b) for ax in self.axes]
        self.true_plan = true_plan or sliding_path([ax.ident.model for ax in self.axes], spec.waypoints)
        self.ctl_plan = controller_plan(map_models(models, maps), spec.waypoints, self.period)
        self.path_ctl = PathController(models, self.period, self.ctl_plan, maps, t_start=spec.start,
                                       headroom=HEADROOM)
        n_steps = self.n_ticks * self.n_sub + 1
        self.step_pos = np.empty((n_steps, len(self.axes)))

    def _make_compute(self):
        """``compute(k)``: at an event tick the moves due and the loads (as the ordinary run), then the path
        controller's inputs for every axis from the tick's state, recorded as the ordinary run records them."""
        d = self.d
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        idx = [(ax.ident.qpos_index, ax.ident.dof_index, ax.ident.ctrl_index, ax.ident.hold) for ax in self.axes]
        events = set(self.events())
        period = self.period

        def compute(k: int) -> None:
            if k in events:
                self.at_event(k)
            q, v = qpos.tolist(), qvel.tolist()
            us = self.path_ctl(k * period, [q[i[0]] for i in idx], [v[i[1]] for i in idx])
            for (_, _, ic, hold), u in zip(idx, us, strict=True):
                ctrl[ic] = u + hold
                self._u_flat.append(u)
            self._ticks_done.append(k)
            self._q_flat.extend(q)
            self._v_flat.extend(v)

        return compute

    def _record_step(self, j: int) -> None:
        self.step_pos[j] = [self.d.qpos[ax.ident.qpos_index] for ax in self.axes]

    def step_callback(self) -> None:
        """Every tick from the MuJoCo control callback, the physics one step at a time (the tool recorded after
        each)."""
        m, d, n_sub, compute = self.m, self.d, self.n_sub, self.compute
        per_step, physics, h = self.watch.per_step, self.watch.physics, float(m.opt.timestep)
        tick = {"k": 0, "armed": False}

        def callback(_m, _d):
            if tick["armed"]:
                tick["armed"] = False
                compute(tick["k"])

        previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(callback)
        try:
            self._record_step(0)
            for k in range(self.n_ticks):
                tick["k"] = k
                tick["armed"] = True
                for j in range(n_sub):
                    mujoco.mj_step(m, d)
                    self._record_step(k * n_sub + j + 1)
                    if per_step:
                        physics(d, (k * n_sub + j + 1) * h)
                if tick["armed"]:  # pragma: no cover - MuJoCo always calls the callback in mj_step
                    raise RuntimeError("the control callback was not called")
                self.watch.tick(d, k + 1)
            self.watch.counters(d, self.n_ticks * self.period)
            self.compute(self.n_ticks)
        finally:
            mujoco.set_mjcb_control(previous)

    def step(self, mode: str) -> None:
        """Step the run to its end: every tick from the control callback, or (batched) from the Python loop."""
        if mode == "callback":
            self.step_callback()
        else:
            self.step_loop()

    def step_loop(self) -> None:
        """Every tick from the Python loop: the inputs set before the tick, then its physics steps in C (the tool
        recorded after each)."""
        m, d, n_sub, compute = self.m, self.d, self.n_sub, self.compute
        per_step, physics, h = self.watch.per_step, self.watch.physics, float(m.opt.timestep)
        self._record_step(0)
        for k in range(self.n_ticks):
            compute(k)
            for j in range(n_sub):
                mujoco.mj_step(m, d)
                self._record_step(k * n_sub + j + 1)
                if per_step:
                    physics(d, (k * n_sub + j + 1) * h)
            self.watch.tick(d, k + 1)
        self.watch.counters(d, self.n_ticks * self.period)
        self.compute(self.n_ticks)

    def _trace(self, j, ax):
        tr = super()._trace(j, ax)
        # per-axis moves as today, with the path's planned arrival
        arrival = self.t_start + self.true_plan.duration
        return replace(tr, moves=tuple(replace(mv, planned_time=arrival) for mv in tr.moves))

    def result(self):
        """The :class:`~tmc_mujoco.result.RunResult` with its :class:`PathTrace` as ``path``."""
        return replace(super().result(), path=self.path_trace())

    def path_trace(self) -> PathTrace:
        step_time = np.arange(len(self.step_pos)) * float(self.m.opt.timestep)
        dev = polyline_distance(self.step_pos, self.scenario.path.waypoints)
        return PathTrace(self.true_plan, self.ctl_plan, self.t_start, step_time, self.step_pos.copy(), dev,
                         float(dev.max()), held_deviation_bound(self.ctl_plan, self.path_ctl.models, self.period),
                         self.path_ctl.replans)


def run(scenario, *, controller: str | None = None, mode: str = "callback"):
    """:func:`tmc_mujoco.sim.run.run`, and for a scenario with a ``[path]`` the path run.

    Raises:
        ScenarioError: an unknown mode; what the ordinary run raises.
    """
    if scenario.path is None:
        return run_axes(scenario, controller=controller, mode=mode)
    return execute(scenario, PathRun, mode)


def run_planned(scenario, *, margin: float, mode: str = "callback"):
    """The path run of ``scenario`` lasting until ``margin`` [s] after its planned arrival, rounded up to a tick (the
    scenario's own ``duration`` is replaced): the model is loaded, the axes identified and the path planned once,
    for the run's length and the run alike.

    Raises:
        ScenarioError: the scenario has no ``[path]``, the run would exceed the tick limit; what :func:`run` raises.
    """
    if scenario.path is None:
        raise ScenarioError(f"{scenario.source}: path: missing: a planned path run needs a [path] table")

    def make(sc, m, ids, messages):
        plan = sliding_path([ids[n].model for n in sc.axes], sc.path.waypoints)
        period = sc.control_period
        ticks = math.ceil((sc.path.start + plan.duration + margin) / period - 1e-9)
        if ticks > MAX_TICKS:
            raise ScenarioError(f"{sc.source}: the path takes {plan.duration!r} s, {ticks} ticks at control_period "
                                f"= {period!r} s with the margin; at most {MAX_TICKS}")
        return PathRun(replace(sc, duration=ticks * period), m, ids, messages, true_plan=plan)

    return execute(scenario, make, mode)
