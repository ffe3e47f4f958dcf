"""The run: a scenario's law driven tick by tick on the compiled model -> :class:`RunResult`.

One run for every scenario. :class:`Run` holds the model and its data, the law (:class:`~tmc_mujoco.control.Law`:
one controller per axis through :class:`~tmc_mujoco.control.AxisLaws`, or for a scenario with ``[path]`` the path
law, :class:`~tmc_mujoco.control.path.PathController`) and every signal at every tick; :meth:`Run.compute` is the
work of one control tick, :mod:`.stepping` advances the physics around it in either mode (``callback``,
``batched``: bitwise the same result), :meth:`Run.result` assembles the :class:`RunResult`. A path run also records
the tool after every physics step and adds its :class:`~tmc_mujoco.result.PathTrace`.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from dataclasses import dataclass

import mujoco
import numpy as np

from ..control import CONTROLLERS, AxisLaws, ExactRateLimited, Law, make_controller
from ..control.path import PathController
from ..control.path_models import sliding_path
from ..core import planner
from ..core.axis import AxisModel
from ..core.discrete import TickMap, min_ticks
from ..core.path import PathPlan, project_polyline
from ..errors import InfeasibleStateError, ScenarioError
from ..result import AxisTrace, Move, PathTrace, RunResult
from ..scenario import MAX_TICKS, Scenario
from .health import Watch, capture_warnings
from .model import AxisIdentification, start_data
from .plant import identify_tick_map
from .prepare import prepare
from .scene import scene
from .stepping import MODES, StepRecord, step

__all__ = ["MODES", "Run", "prepare", "run"]


def _ticks(t: float, period: float) -> int:
    """First tick index at or after time t (tolerant of the rounding in k*period)."""
    return math.ceil(t / period - 1e-9)


def _picker(index: list[int]):
    """``seq -> tuple(seq[i] for i in index)``, at C speed (itemgetter of one index returns the item alone)."""
    if len(index) == 1:
        i = index[0]
        return lambda seq: (seq[i],)
    return operator.itemgetter(*index)


@dataclass
class RunAxis:
    """One axis of a run in progress."""

    name: str
    ident: AxisIdentification
    model: AxisModel  # the law's model of it (with the scenario's model error)
    move_ticks: list[int]  # tick index at which each reference step starts
    setpoints: list[float]  # [m]
    disturbances: list[tuple[int, int, float]]  # (k_start, k_stop, amplitude [units of u])
    dist: np.ndarray  # the disturbance at every tick [units of u]
    plant: TickMap  # the axis's one-period map as the model steps it (no model error)
    believed: TickMap  # the same with the scenario's model error: the map the law is given


class Run:
    """One run in progress: the model and its data, the law, and every signal at every tick.

    Args:
        scenario: what to run (checked by :func:`prepare`, which also gives ``m`` and ``ids``).
        m: the compiled model.
        ids: axis name -> identification.
        messages: the list :func:`~tmc_mujoco.sim.health.capture_warnings` fills.
        margin: for a path scenario, run until ``margin`` [s] after the planned arrival, rounded up to a tick,
            instead of the scenario's ``duration``; None: its duration.

    Raises:
        ScenarioError: a margin without ``[path]``, or one that makes the run longer than the tick limit.
    """

    def __init__(self, scenario: Scenario, m: mujoco.MjModel, ids: dict[str, AxisIdentification],
                 messages: list[str] | None = None, *, margin: float | None = None):
        self.m = m
        self.period = scenario.control_period
        self.n_sub = round(self.period / m.opt.timestep)  # physics steps per tick
        #: The path on the plant's own models (its duration is t_line), or None without ``[path]``.
        self.path_plan: PathPlan | None = None
        if scenario.path is not None:
            self.path_plan = sliding_path([ids[n].model for n in scenario.axes], scenario.path.waypoints)
        self.scenario = scenario if margin is None else self._until_arrival(scenario, margin)
        self.n_ticks = max(1, round(self.scenario.duration / self.period))
        n = self.n_ticks + 1
        self.d = start_data(m, scenario.keyframe)
        qpos0 = self.d.qpos.copy()  # the configuration the tick maps are identified at
        self.axes = [self._axis(name, ids[name], qpos0, n) for name in scenario.axes]
        self.qpos_index = [ax.ident.qpos_index for ax in self.axes]
        self.dof_index = [ax.ident.dof_index for ax in self.axes]
        for ax in self.axes:
            x0, v0 = scenario.axes[ax.name].initial
            self.d.qpos[ax.ident.qpos_index] = x0
            self.d.qvel[ax.ident.dof_index] = v0
        mujoco.mj_forward(m, self.d)
        self.law: Law = self._law()
        # MuJoCo's warnings and contacts on the axes fail the run (messages: what capture_warnings collects).
        self.watch = Watch(m, ids, self.period, [] if messages is None else messages)
        #: The tool after every physics step, for a path run.
        self.steps = None if self.path_plan is None else StepRecord(
            self.d.qpos, self.qpos_index, self.n_ticks * self.n_sub)
        self.time = np.arange(n) * self.period
        self.qpos = np.empty((n, m.nq))
        self.qvel = np.empty((n, m.nv))
        self.u = np.empty((n, len(self.axes)))  # each axis's input above its hold [units of u]
        self._ctrl0 = self.d.ctrl.copy()  # inputs the run does not set (other actuators) keep these values
        self._move_idx = {ax.name: -1 for ax in self.axes}
        self._moves = {ax.name: [] for ax in self.axes}  # (tick, x0, target, planned arrival) per started move
        # Per move, whether the law handed it to its final approach (read when the move ends).
        self._approach = {ax.name: [] for ax in self.axes}
        self._learned = {ax.name: [] for ax in self.axes}  # and what it had learned of the plant by then
        self._targets = {ax.name: [] for ax in self.axes}  # (tick, the set-point from then on [m])
        self._rate_plans = {ax.name: [] for ax in self.axes}  # per started move of a rate-limited axis
        # The ticks computed one by one, and their states and inputs, row after row in flat Python lists, put into
        # the arrays above once, after the run: a numpy row or scalar write per tick costs more than the rest of the
        # bookkeeping together.
        self._ticks_done, self._q_flat, self._v_flat, self._u_flat = [], [], [], []
        self.compute = self._make_compute()

    def _until_arrival(self, scenario: Scenario, margin: float) -> Scenario:
        if self.path_plan is None:
            raise ScenarioError(f"{scenario.source}: path: missing: a run until the planned arrival needs a [path]")
        t_end = scenario.path.start + self.path_plan.duration + margin
        ticks = _ticks(t_end, self.period)
        if ticks > MAX_TICKS:
            raise ScenarioError(f"{scenario.source}: the path takes {self.path_plan.duration!r} s, {ticks} ticks at "
                                f"control_period = {self.period!r} s with the margin; at most {MAX_TICKS}")
        return dataclasses.replace(scenario, duration=ticks * self.period)

    def _axis(self, name: str, ident: AxisIdentification, qpos0: np.ndarray, n: int) -> RunAxis:
        sc, period = self.scenario, self.period
        spec = sc.axes[name]
        plant = identify_tick_map(self.m, ident, period, qpos0)
        # The law plans on the map this model's integrator steps, with the scenario's model error.
        believed = plant if (sc.mismatch_a, sc.mismatch_b) == (1.0, 1.0) else identify_tick_map(
            self.m, ident, period, qpos0, damping_scale=sc.mismatch_a, gain_scale=sc.mismatch_b)
        dists = [(_ticks(d.start, period), _ticks(d.stop, period), d.amplitude)
                 for d in sc.disturbances if d.axis == name]
        dist = np.zeros(n)
        for k0, k1, amp in dists:
            dist[k0:k1] += amp
        model = ident.model.scaled(sc.mismatch_a, sc.mismatch_b)
        if spec.u_rate is not None:
            if model.coulomb != 0.0:
                raise ScenarioError(f"{sc.source}: axes.{name}.u_rate: joint {ident.joint!r} has dry friction "
                                    f"(coulomb = {model.coulomb!r}): rate-limited moves are planned without friction")
            if not spec.u_rate * period < model.u_max - model.u_min:
                raise ScenarioError(f"{sc.source}: axes.{name}.u_rate: {spec.u_rate!r} per s over control_period = "
                                    f"{period!r} s reaches the input range {model.u_max - model.u_min!r}: the rate "
                                    "limit never binds between ticks; remove u_rate")
            model = dataclasses.replace(model, u_rate=spec.u_rate)
        return RunAxis(name, ident, model,
                       [_ticks(t, period) for t, _ in spec.reference], [sp for _, sp in spec.reference], dists, dist,
                       plant, believed)

    def _law(self) -> Law:
        """The path law for a scenario with ``[path]``, else the scenario's controller on every axis."""
        sc = self.scenario
        models = [ax.model for ax in self.axes]
        if sc.path is not None:
            return PathController(models, self.period, sc.path.waypoints, [ax.believed for ax in self.axes],
                                  t_start=sc.path.start)
        cls = CONTROLLERS.get(sc.controller)  # an unknown name is make_controller's error to raise
        kwargs = cls.option_kwargs(sc.options) if cls is not None else {}
        maps = [{"tick_map": ax.believed} if cls is not None and cls.uses_tick_map else {} for ax in self.axes]
        return AxisLaws([ExactRateLimited(model, self.period, ax.believed) if model.u_rate is not None else
                         make_controller(sc.controller, model, self.period, **kwargs, **extra)
                         for model, extra, ax in zip(models, maps, self.axes, strict=True)])

    # --- one control tick ------------------------------------------------------------------------------------------
    def _start_moves(self, k: int) -> None:
        """Axes whose next reference step begins at tick k get their new target (all together if synchronized)."""
        d, starting = self.d, []
        for j, ax in enumerate(self.axes):
            i = self._move_idx[ax.name]
            while i + 1 < len(ax.move_ticks) and ax.move_ticks[i + 1] <= k:
                i += 1
            if i != self._move_idx[ax.name]:
                self._move_idx[ax.name] = i
                x0 = (float(d.qpos[ax.ident.qpos_index]), float(d.qvel[ax.ident.dof_index]))
                starting.append((j, x0, ax.setpoints[i]))
        n = len(starting)
        scales, planned, delays = [1.0] * n, [None] * n, [0.0] * n
        if self.path_plan is not None:  # every axis arrives with the path
            planned = [self.scenario.path.start + self.path_plan.duration] * n
        if self.scenario.synchronized and starting:
            from ..core.sync import plan_synchronized

            sp = plan_synchronized([self.law.models[j] for j, _, _ in starting], [x0 for _, x0, _ in starting],
                                   [t for _, _, t in starting])
            scales, planned, delays = sp.scales, sp.arrival_times, sp.delays
        for (j, x0, target), scale, when, delay in zip(starting, scales, planned, delays, strict=True):
            name = self.axes[j].name
            rate = self.law.models[j].u_rate
            if rate is not None:  # the third-order T* from the input held into this tick
                held = self._u_flat[j - len(self.axes)] if self._u_flat else 0.0
                try:
                    plan = dataclasses.replace(self.axes[j].ident.model, u_rate=rate).plan(x0, target, held)
                except InfeasibleStateError:
                    plan = None
                self._rate_plans[name].append(plan)
                when = None if plan is None else plan.duration
            self._approach[name].append(self.law.approach_engaged(j))  # of the move that ends
            self._learned[name].append(self.law.learned(j))
            wait = round(delay / self.period)  # an axis friction keeps from being slowed waits at rest instead
            self.law.start_move(j, target, scale, wait)
            self._moves[name].append((k, x0, target, when, scale, wait * self.period))
            self._targets[name].append((k, float(target)))

    def at_event(self, k: int) -> None:
        """Tick k starts a move or changes a load: the moves due start, every axis gets the tick's load."""
        self._start_moves(k)
        qfrc = self.d.qfrc_applied
        for ax in self.axes:
            # The disturbance is an external force on the joint, not part of the actuator's input: the motor's
            # limits bound the law, not the load.
            qfrc[ax.ident.dof_index] = ax.ident.gear * ax.dist[k]

    def _make_compute(self):
        """``compute(k)``, the work of tick k: at an event tick (a reference step or a disturbance edge) start the
        moves due and set the loads; then call the law on the tick's state, set the inputs and record.

        A closure over the arrays and the axes' indices, so that a tick costs the law's call and little else: the
        state is read as two lists, the loads and targets change only at events, and what can be derived from the
        recorded state and inputs (ctrl, the references, the switching function) is computed after the run.
        """
        d, law, period = self.d, self.law, self.period
        # Memoryviews of d's arrays (valid while d lives): their tolist() and item writes cost half numpy's.
        qpos, qvel, ctrl = memoryview(d.qpos), memoryview(d.qvel), memoryview(d.ctrl)
        xs_of, vs_of = _picker(self.qpos_index), _picker(self.dof_index)
        outs = [(ax.ident.ctrl_index, ax.ident.hold) for ax in self.axes]
        events = set(self.events())
        add_tick, add_q, add_v, add_u = (self._ticks_done.append, self._q_flat.extend, self._v_flat.extend,
                                         self._u_flat.extend)

        def compute(k: int) -> None:
            if k in events:
                self.at_event(k)
            q, v = qpos.tolist(), qvel.tolist()
            us = law(k * period, xs_of(q), vs_of(v))
            for (ic, hold), u in zip(outs, us):  # noqa: B905 - one input per axis, the law's contract
                ctrl[ic] = u + hold
            add_u(us)
            add_tick(k)
            add_q(q)
            add_v(v)

        return compute

    def events(self) -> list[int]:
        """Tick 0 and the ticks at which a reference step starts or a disturbance begins or ends, sorted, each
        once."""
        return sorted({0} | {k for ax in self.axes for k in ax.move_ticks}
                      | {k for ax in self.axes for k0, k1, _ in ax.disturbances for k in (k0, k1)})

    def record_held(self, k: int, accepted: int, tq: np.ndarray, tv: np.ndarray) -> None:
        """Ticks k+1 .. k+accepted-1, reached with tick k's input held: positions ``tq`` and velocities ``tv`` (rows
        from tick k+1 on, all of ``qpos``/``qvel``) recorded, and the law told (:meth:`Law.observe`)."""
        span, rows = slice(k + 1, k + accepted), accepted - 1
        self.qpos[span] = tq[:rows]
        self.qvel[span] = tv[:rows]
        assert self._ticks_done[-1] == k, "record_held follows compute(k)"
        self.u[span] = self._u_flat[-len(self.axes) :]
        self.law.observe([tq[:rows, i] for i in self.qpos_index], [tv[:rows, i] for i in self.dof_index])

    def step(self, mode: str) -> None:
        """Step the run to its end in ``mode`` (one of :data:`MODES`; :func:`~tmc_mujoco.sim.stepping.step`)."""
        step(self, mode)

    # --- the result ------------------------------------------------------------------------------------------------
    def _fill(self) -> None:
        """The ticks computed one by one put into ``qpos``, ``qvel`` and ``u``; ``ctrl`` derived from ``u``."""
        done = np.array(self._ticks_done, dtype=int)
        for arr, flat in ((self.qpos, self._q_flat), (self.qvel, self._v_flat), (self.u, self._u_flat)):
            arr[done] = np.fromiter(flat, float, len(flat)).reshape(len(done), arr.shape[1])
        self._ticks_done, self._q_flat, self._v_flat, self._u_flat = [], [], [], []
        # Each axis's actuator input is u + hold (what the tick set, the same IEEE sum); the others keep theirs.
        self.ctrl = np.tile(self._ctrl0, (len(self.time), 1))
        for j, ax in enumerate(self.axes):
            self.ctrl[:, ax.ident.ctrl_index] = self.u[:, j] + ax.ident.hold

    def _trace(self, j: int, ax: RunAxis) -> AxisTrace:
        true = ax.ident.model
        x = self.qpos[:, ax.ident.qpos_index].copy()
        v = self.qvel[:, ax.ident.dof_index].copy()
        ref = np.zeros(len(self.time))  # a law's target before its first move
        for k, target in self._targets[ax.name]:
            ref[k:] = target
        with np.errstate(invalid="ignore"):
            if true.limited:  # the friction-shifted curve
                s = true.switching_function(x, v, ref)
            else:
                s = planner.switching_function(true.a, true.acc_pos, true.acc_neg, x - ref, v)
        mv = []
        starts = self._moves[ax.name]
        approach = [*self._approach[ax.name][1:], self.law.approach_engaged(j)]
        learned = [*self._learned[ax.name][1:], self.law.learned(j)]
        for i, (k0, x0, target, planned, scale, delay) in enumerate(starts):
            k1 = starts[i + 1][0] if i + 1 < len(starts) else self.n_ticks
            try:
                plan = true.plan(x0, target)
                ran = None if scale == 1.0 else true.scaled(bound_scale=scale).plan(x0, target)
            except InfeasibleStateError:
                plan = ran = None
            rated = ax.model.u_rate is not None
            mv.append(Move(i, float(self.time[k0]), float(self.time[k1]), x0, target, plan, planned, approach[i],
                           None if rated else self._min_ticks(ax, plan), ran, delay, learned[i],
                           self._rate_plans[ax.name][i] if rated else None))
        return AxisTrace(ax.name, ax.ident.joint, true, ax.ident.hold, x, v, self.u[:, j].copy(), ax.dist, ref, s,
                         tuple(mv), self.law.load_trace(j, len(self.time)), ax.model.u_rate)

    def _min_ticks(self, ax: RunAxis, plan) -> int | None:
        """The discrete plant's optimum for a move: the fewest ticks that land it exactly (None where it is not
        computed: no plan, a capped or frictional axis, or a move too long to search)."""
        if plan is None or plan.axis.limited:
            return None
        h = self.period
        return min_ticks(ax.plant, plan.axis.u_min, plan.axis.u_max, plan.x0, plan.target,
                         max(1, math.ceil(plan.duration / h - 1e-9)), int(plan.switch_time / h))

    def _path_trace(self) -> PathTrace | None:
        law = self.law
        if not isinstance(law, PathController):
            return None
        pos = self.steps.pos
        dev, _, _ = project_polyline(pos, self.scenario.path.waypoints)
        return PathTrace(self.path_plan, law.plan, self.scenario.path.start,
                         np.arange(len(pos)) * float(self.m.opt.timestep), pos, dev, float(dev.max()),
                         law.held_bound(), law.replans)

    def result(self) -> RunResult:
        """The finished run as a :class:`RunResult` (the switching function on the plant's own model)."""
        sc, m = self.scenario, self.m
        self._fill()
        traces = {ax.name: self._trace(j, ax) for j, ax in enumerate(self.axes)}
        sn = scene(m, self.qpos)
        return RunResult(sc.name, str(sc.model), sc.controller, float(m.opt.timestep), self.period,
                         float(self.n_ticks * self.period), self.time, self.qpos, self.qvel, self.ctrl, traces,
                         sn.body_names, sn.body_parents, sn.body_pos, sn.body_quat, sn.geoms, self._path_trace())


def run(scenario: Scenario, *, controller: str | None = None, mode: str = "callback",
        margin: float | None = None) -> RunResult:
    """Simulate ``scenario`` headless and return every signal at every control tick.

    With ``scenario.synchronized`` every reference step is a synchronized move: at its start the controllers'
    bounds are scaled (:func:`tmc_mujoco.core.sync.plan_synchronized`, on the controllers' own models) so that all
    axes arrive together at the slowest axis's minimum time. With ``scenario.path`` the path law drives every axis
    along the polyline, and the result's ``path`` is set.

    Args:
        scenario: what to run.
        controller: overrides ``scenario.controller``.
        mode: ``"callback"`` (every tick from the MuJoCo control callback) or ``"batched"`` (the same run, with
            stretches of held input stepped in C; see :mod:`tmc_mujoco.sim.stepping`).
        margin: for a scenario with ``[path]``, run until ``margin`` [s] after the planned arrival, rounded up to
            a tick, instead of the scenario's ``duration`` (the path is planned once, for both).

    Returns:
        The :class:`RunResult`, ``n_ticks + 1`` samples (the last one the final state).

    Raises:
        ScenarioError: unknown mode, a margin without ``[path]`` or beyond the tick limit, or what :func:`prepare`
            refuses.
        ModelError: the model does not load or an axis cannot be identified.
        RunFailed: MuJoCo reported a warning during the run (the state diverged and was reset, bad accelerations, a
            full constraint buffer, a non-finite input) or a contact acted on a selected axis
            (:mod:`tmc_mujoco.sim.health`); MuJoCo's messages are collected, not printed or logged to a file.
    """
    if controller is not None:
        scenario = scenario.with_controller(controller)
    if mode not in MODES:
        raise ScenarioError(f"unknown simulation mode {mode!r}; modes: {', '.join(MODES)}")
    # MuJoCo's control callback is global to the process: whatever was installed is set aside for the whole run
    # (set-up included, which calls mj_forward) and restored afterwards, also when the run fails.
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(None)
    try:
        with capture_warnings() as messages:
            m, ids = prepare(scenario)
            r = Run(scenario, m, ids, messages, margin=margin)
            r.step(mode)
        return r.result()
    finally:
        mujoco.set_mjcb_control(previous)
