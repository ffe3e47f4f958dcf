"""The run: load, identify, install the control callback, step, restore -> :class:`RunResult`.

Control is sampled: each axis's input is computed once per control tick from the state at the tick and held
(zero-order hold) until the next one. With RK4, MuJoCo calls the control callback at all four stages of every step
(times t, t+h/2, t+h/2, t+h), and the last stage of one step has the same ``d.time`` as the first of the next, so the
step loop, not the clock, tells the callback when a tick starts: it arms a flag before the first step of each tick
and the callback computes only on the armed call, which is the first stage, evaluated at the tick's state.

Two modes step the same run: ``callback`` (every tick from MuJoCo's control callback, below) and ``batched``
(stretches of held input stepped in C, :mod:`tmc_mujoco.sim.batched`); their results are bitwise equal.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..control import CONTROLLERS, AxisController, make_controller
from ..core import planner
from ..core.discrete import TickMap, min_ticks
from ..errors import InfeasibleStateError, InvalidParameter, ScenarioError
from ..result import AxisTrace, Move, RunResult
from ..scenario import Scenario
from .batched import step_batched
from .health import Watch, capture_warnings
from .model import AxisIdentification, identify_axes, keyframe_id, load_model
from .plant import identify_tick_map
from .scene import scene

__all__ = ["MODES", "prepare", "run"]

MODES = ("callback", "batched")


def _ticks(t: float, period: float) -> int:
    """First tick index at or after time t (tolerant of the rounding in k*period)."""
    return math.ceil(t / period - 1e-9)


def _with_cap(ident: AxisIdentification, v_max: float) -> AxisIdentification:
    """The identification with the scenario's velocity cap on its model (unchanged without one)."""
    if v_max == math.inf:
        return ident
    return dataclasses.replace(ident, model=dataclasses.replace(ident.model, v_max=v_max))


def prepare(scenario: Scenario):
    """Load and validate everything a run needs, before anything is stepped or written.

    Args:
        scenario: what to run.

    Returns:
        ``(model, identifications)``: the compiled model and axis name -> :class:`AxisIdentification`.

    Raises:
        ScenarioError: the control period is not a multiple of the timestep, a synchronized scenario's axes step at
            different times, a position or a path waypoint is outside its joint's range (less the joint's margin),
            an initial velocity is outside the feasible band, or an axis cannot stop inside its range from its
            initial state; one line each.
        ModelError: the model does not load or an axis cannot be identified.
    """
    m = load_model(scenario.model)
    n_sub = scenario.control_period / m.opt.timestep
    if abs(n_sub - round(n_sub)) > 1e-9 * n_sub or round(n_sub) < 1:
        raise ScenarioError(
            f"{scenario.source}: control_period: {scenario.control_period!r} s is not a multiple of the model "
            f"timestep {m.opt.timestep!r} s"
        )
    ids = identify_axes(m, {name: spec.joint for name, spec in scenario.axes.items()}, keyframe=scenario.keyframe)
    ids = {name: _with_cap(ident, scenario.axes[name].v_max) for name, ident in ids.items()}
    if scenario.synchronized:
        times = {name: [t for t, _ in spec.reference] for name, spec in scenario.axes.items()}
        first_name, first = next(iter(times.items()))
        for name, ts in times.items():
            if ts != first:
                raise ScenarioError(
                    f"{scenario.source}: axes.{name}.reference: a synchronized scenario needs the same step times on "
                    f"every axis; {first_name!r} has {first}, {name!r} has {ts}"
                )
    if scenario.path is not None:  # before the axes, whose start and goal are its first and last points
        for i, point in enumerate(scenario.path.waypoints):
            for name, value in zip(scenario.axes, point, strict=True):
                why = ids[name].outside_range(value)
                if why:
                    raise ScenarioError(f"{scenario.source}: path.waypoints[{i}]: {name} = {value!r} m is {why}")
    for name, spec in scenario.axes.items():
        ident = ids[name]
        checks = [(f"axes.{name}.initial[0]", spec.initial[0])]
        checks += [(f"axes.{name}.reference[{i}]", sp) for i, (_, sp) in enumerate(spec.reference)]
        for key, value in checks:
            why = ident.outside_range(value)
            if why:
                raise ScenarioError(f"{scenario.source}: {key}: position {value!r} m is {why}")
        lo, hi = ident.model.velocity_bounds
        if not lo < spec.initial[1] < hi:
            raise ScenarioError(
                f"{scenario.source}: axes.{name}.initial[1]: velocity {spec.initial[1]!r} m/s is outside the feasible "
                f"band ({lo!r}, {hi!r}) m/s of axis {name!r} (a = {ident.model.a!r} > 0)"
            )
        _check_horizons(scenario, name, ident.model)
        _check_stop(scenario, name, ident)
    return m, ids


def _extreme(plan, side: float) -> float:
    """The plan's farthest position [m] in the direction ``side`` (+1 or -1): sampled, then sampled again
    around the farthest sample, to well below a micrometre."""
    t = np.linspace(0.0, plan.duration, 4097)
    x = side * plan.state_at(t)[:, 0]
    i = int(np.argmax(x))
    t = np.linspace(t[max(i - 1, 0)], t[min(i + 1, len(t) - 1)], 4097)
    return float(side * np.max(side * plan.state_at(t)[:, 0]))


def _check_stop(scenario: Scenario, name: str, ident: AxisIdentification) -> None:
    """The first move's time-optimal plan brakes at the bound from the start whenever the axis moves away from
    its target or too fast to stop at it, so its farthest point is the nearest stop there is: outside the positions
    where the joint's limit does not act, no controller can keep the axis off its limit."""
    spec = scenario.axes[name]
    if ident.joint_range is None or not spec.reference:
        return
    try:
        plan = ident.model.plan(spec.initial, spec.reference[0][1])
    except (InvalidParameter, InfeasibleStateError):
        return  # the velocity band and the horizon checks above speak for such a start
    lo, hi = ident.free_range
    for side, bound in ((1.0, hi), (-1.0, lo)):
        x = _extreme(plan, side)
        if side * x > side * bound or not math.isfinite(x):
            x0, v0 = spec.initial
            raise ScenarioError(
                f"{scenario.source}: axes.{name}.initial: from {x0!r} m at {v0!r} m/s axis {name!r} cannot stop "
                f"inside joint {ident.joint!r} range: braking at its bound it reaches {x:.9g} m, "
                f"{ident.outside_range(x)}"
            )


def _check_horizons(scenario: Scenario, name: str, model) -> None:
    """Each move of an unstable axis, planned from where the previous one ends (at rest at its set-point), must be
    short enough to run forward in double precision (see :meth:`AxisModel.check_horizon`)."""
    if model.a <= 0.0:
        return
    spec = scenario.axes[name]
    start = spec.initial
    for i, (_, target) in enumerate(spec.reference):
        key = f"{scenario.source}: axes.{name}.reference[{i}]"
        try:
            model.check_horizon(model.plan(start, target).duration, what="T*")
        except (InvalidParameter, InfeasibleStateError) as exc:
            raise ScenarioError(f"{key}: the move to {target!r} m: {exc}") from None
        start = (target, 0.0)



def _learned(controller) -> dict | None:
    """What a controller reports it learned of its plant (the exact law's load and refit), or None."""
    learned = getattr(controller, "learned", None)
    return None if learned is None else learned()


@dataclass
class _Axis:
    """One axis of a run in progress."""

    name: str
    ident: AxisIdentification
    controller: AxisController
    move_ticks: list[int]  # tick index at which each reference step starts
    setpoints: list[float]  # [m]
    disturbances: list[tuple[int, int, float]]  # (k_start, k_stop, amplitude [units of u])
    dist: np.ndarray  # the disturbance at every tick [units of u]
    plant: TickMap  # the axis's one-period map as the model steps it (no model error)


class _Run:
    """One run in progress: the model and its data, a controller per axis, and every signal at every tick.

    :meth:`compute` is the work of one control tick; the stepping (:meth:`step_callback`, or
    :func:`~tmc_mujoco.sim.batched.step_batched`) calls it and advances the physics; :meth:`result` assembles the
    :class:`RunResult`.
    """

    def __init__(self, scenario: Scenario, m: mujoco.MjModel, ids: dict[str, AxisIdentification],
                 messages: list[str] | None = None):
        self.scenario = scenario
        self.m = m
        self.period = scenario.control_period
        self.n_sub = round(self.period / m.opt.timestep)  # physics steps per tick
        self.n_ticks = max(1, round(scenario.duration / self.period))
        n = self.n_ticks + 1
        cls = CONTROLLERS.get(scenario.controller)  # an unknown name is make_controller's error to raise
        kwargs = cls.option_kwargs(scenario.options) if cls is not None else {}
        self.axes = [self._axis(name, ids[name], kwargs, n) for name in scenario.axes]
        self.d = self._initial_data()
        # MuJoCo's warnings and contacts on the axes fail the run (messages: what capture_warnings collects).
        self.watch = Watch(m, ids, self.period, [] if messages is None else messages)
        self.time = np.arange(n) * self.period
        self.qpos = np.empty((n, m.nq))
        self.qvel = np.empty((n, m.nv))
        self.u = np.empty((n, len(self.axes)))  # each axis's input above its hold [units of u]
        self._ctrl0 = self.d.ctrl.copy()  # inputs the run does not set (other actuators) keep these values
        self._move_idx = {ax.name: -1 for ax in self.axes}
        self._moves = {ax.name: [] for ax in self.axes}  # (tick, x0, target, planned arrival) per started move
        # Per move, whether the controller handed it to its final approach (read when the move ends).
        self._approach = {ax.name: [] for ax in self.axes}
        self._learned = {ax.name: [] for ax in self.axes}  # and what it had learned of the plant by then
        self._targets = {ax.name: [] for ax in self.axes}  # (tick, the controller's target from then on [m])
        # The ticks computed one by one, and their states and inputs, row after row in flat Python lists, put into
        # the arrays above once, after the run: a numpy row or scalar write per tick costs more than the rest of the
        # bookkeeping together.
        self._ticks_done, self._q_flat, self._v_flat, self._u_flat = [], [], [], []
        self.compute = self._make_compute()

    def _axis(self, name: str, ident: AxisIdentification, kwargs: dict, n: int) -> _Axis:
        sc, period = self.scenario, self.period
        spec = sc.axes[name]
        model = ident.model.scaled(sc.mismatch_a, sc.mismatch_b)
        cls = CONTROLLERS.get(sc.controller)
        key = keyframe_id(self.m, sc.keyframe)
        qpos0 = self.m.key_qpos[key] if key >= 0 else self.m.qpos0
        plant = identify_tick_map(self.m, ident, period, qpos0)
        if cls is not None and cls.uses_tick_map:
            # The controller plans on the map this model's integrator steps (with the scenario's model error).
            believed = plant if (sc.mismatch_a, sc.mismatch_b) == (1.0, 1.0) else identify_tick_map(
                self.m, ident, period, qpos0, damping_scale=sc.mismatch_a, gain_scale=sc.mismatch_b)
            kwargs = kwargs | {"tick_map": believed}
        ctl = make_controller(sc.controller, model, period, **kwargs)
        dists = [(_ticks(d.start, period), _ticks(d.stop, period), d.amplitude)
                 for d in sc.disturbances if d.axis == name]
        dist = np.zeros(n)
        for k0, k1, amp in dists:
            dist[k0:k1] += amp
        return _Axis(name, ident, ctl, [_ticks(t, period) for t, _ in spec.reference],
                     [sp for _, sp in spec.reference], dists, dist, plant)

    def _initial_data(self) -> mujoco.MjData:
        m = self.m
        d = mujoco.MjData(m)
        key = keyframe_id(m, self.scenario.keyframe)
        if key >= 0:
            mujoco.mj_resetDataKeyframe(m, d, key)
        for ax in self.axes:
            x0, v0 = self.scenario.axes[ax.name].initial
            d.qpos[ax.ident.qpos_index] = x0
            d.qvel[ax.ident.dof_index] = v0
        mujoco.mj_forward(m, d)
        return d

    # --- one control tick ------------------------------------------------------------------------------------------
    def _start_moves(self, k: int) -> None:
        """Axes whose next reference step begins at tick k get their new target (all together if synchronized)."""
        d, starting = self.d, []
        for ax in self.axes:
            j = self._move_idx[ax.name]
            while j + 1 < len(ax.move_ticks) and ax.move_ticks[j + 1] <= k:
                j += 1
            if j != self._move_idx[ax.name]:
                self._move_idx[ax.name] = j
                x0 = (float(d.qpos[ax.ident.qpos_index]), float(d.qvel[ax.ident.dof_index]))
                starting.append((ax, x0, ax.setpoints[j]))
        scales, planned, delays = [1.0] * len(starting), [None] * len(starting), [0.0] * len(starting)
        if self.scenario.synchronized and starting:
            from ..core.sync import plan_synchronized

            sp = plan_synchronized([ax.controller.base_model for ax, _, _ in starting],
                                   [x0 for _, x0, _ in starting], [t for _, _, t in starting])
            scales, planned, delays = sp.scales, sp.arrival_times, sp.delays
        for (ax, x0, target), scale, when, delay in zip(starting, scales, planned, delays, strict=True):
            self._approach[ax.name].append(getattr(ax.controller, "approach_engaged", False))  # the move that ends
            self._learned[ax.name].append(_learned(ax.controller))
            wait = round(delay / self.period)  # an axis friction keeps from being slowed waits at rest instead
            ax.controller.set_target(target, bound_scale=scale, **({"delay_ticks": wait} if wait else {}))
            self._moves[ax.name].append((k, x0, target, when, scale, wait * self.period))
            self._targets[ax.name].append((k, ax.controller.target))

    def at_event(self, k: int) -> None:
        """Tick k starts a move or changes a load: the moves due start, every axis gets the tick's load."""
        self._start_moves(k)
        qfrc = self.d.qfrc_applied
        for ax in self.axes:
            # The disturbance is an external force on the joint, not part of the actuator's input: the motor's
            # limits bound the controller, not the load.
            qfrc[ax.ident.dof_index] = ax.ident.gear * ax.dist[k]

    def _make_compute(self):
        """``compute(k)``, the work of tick k: at an event tick (a reference step or a disturbance edge) start the
        moves due and set the loads; then call every controller on the tick's state, set the inputs and record.

        A closure over the arrays and the axes' indices, so that a tick costs the controllers' calls and little else:
        the state is read as two lists, the loads and targets change only at events, and what can be derived from
        the recorded state and inputs (ctrl, the references, the switching function) is computed after the run.
        """
        d = self.d
        # Memoryviews of d's arrays (valid while d lives): their tolist() and item writes cost half numpy's.
        qpos, qvel, ctrl = memoryview(d.qpos), memoryview(d.qvel), memoryview(d.ctrl)
        axes = [(ax.controller, ax.ident.qpos_index, ax.ident.dof_index, ax.ident.ctrl_index, ax.ident.hold)
                for ax in self.axes]
        events = set(self.events())
        add_tick, add_q, add_v, add_u = (self._ticks_done.append, self._q_flat.extend, self._v_flat.extend,
                                         self._u_flat.append)

        def compute(k: int) -> None:
            if k in events:
                self.at_event(k)
            q, v = qpos.tolist(), qvel.tolist()
            for ctl, iq, iv, ic, hold in axes:
                u = ctl(q[iq], v[iv])
                ctrl[ic] = u + hold
                add_u(u)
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
        from tick k+1 on, all of ``qpos``/``qvel``) recorded, and the controllers told (:meth:`observe`)."""
        span = slice(k + 1, k + accepted)
        self.qpos[span] = tq[: accepted - 1]
        self.qvel[span] = tv[: accepted - 1]
        assert self._ticks_done[-1] == k, "record_held follows compute(k)"
        self.u[span] = self._u_flat[-len(self.axes) :]
        for ax in self.axes:
            ax.controller.observe(tq[: accepted - 1, ax.ident.qpos_index], tv[: accepted - 1, ax.ident.dof_index])

    # --- stepping --------------------------------------------------------------------------------------------------
    def step(self, mode: str) -> None:
        """Step the run to its end: every tick from the control callback, or held stretches batched in C."""
        if mode == "callback":
            self.step_callback()
        else:
            step_batched(self)

    def step_callback(self) -> None:
        """Every tick through the MuJoCo control callback, installed for the stepping and restored after it."""
        d, n_sub, compute, watch = self.d, self.n_sub, self.compute, self.watch
        period, advance = self.period, watch.advance
        # MuJoCo calls this at every RK4 stage: the three calls after the armed one must cost as little as a no-op.
        now, armed = 0, False

        def callback(_m, _d):
            nonlocal armed
            if armed:
                armed = False
                compute(now)

        previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(callback)
        try:
            for k in range(self.n_ticks):
                now, armed = k, True
                advance(d, n_sub, k * period)
                if armed:  # pragma: no cover - MuJoCo always calls the callback in mj_step
                    raise RuntimeError("the control callback was not called")
                watch.tick(d, k + 1)
            self.watch.counters(d, self.n_ticks * self.period)
            # The final state, with the input the controller would apply next (not applied).
            self.compute(self.n_ticks)
        finally:
            mujoco.set_mjcb_control(previous)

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

    def _trace(self, j: int, ax: _Axis) -> AxisTrace:
        true = ax.ident.model
        x = self.qpos[:, ax.ident.qpos_index].copy()
        v = self.qvel[:, ax.ident.dof_index].copy()
        ref = np.zeros(len(self.time))  # a controller's target before its first move
        for k, target in self._targets[ax.name]:
            ref[k:] = target
        with np.errstate(invalid="ignore"):
            if true.limited:  # the friction-shifted curve
                s = true.switching_function(x, v, ref)
            else:
                s = planner.switching_function(true.a, true.acc_pos, true.acc_neg, x - ref, v)
        mv = []
        starts = self._moves[ax.name]
        approach = [*self._approach[ax.name][1:], getattr(ax.controller, "approach_engaged", False)]
        learned = [*self._learned[ax.name][1:], _learned(ax.controller)]
        for i, (k0, x0, target, planned, scale, delay) in enumerate(starts):
            k1 = starts[i + 1][0] if i + 1 < len(starts) else self.n_ticks
            try:
                plan = true.plan(x0, target)
                ran = None if scale == 1.0 else true.scaled(bound_scale=scale).plan(x0, target)
            except InfeasibleStateError:
                plan = ran = None
            mv.append(Move(i, float(self.time[k0]), float(self.time[k1]), x0, target, plan, planned, approach[i],
                           self._min_ticks(ax, plan), ran, delay, learned[i]))
        load_trace = getattr(ax.controller, "load_trace", None)
        return AxisTrace(ax.name, ax.ident.joint, true, ax.ident.hold, x, v, self.u[:, j].copy(), ax.dist, ref, s,
                         tuple(mv), None if load_trace is None else load_trace(len(self.time)))

    def _min_ticks(self, ax: _Axis, plan) -> int | None:
        """The discrete plant's optimum for a move: the fewest ticks that land it exactly (None where it is not
        computed: no plan, a capped or frictional axis, or a move too long to search)."""
        if plan is None or plan.axis.limited:
            return None
        h = self.period
        return min_ticks(ax.plant, plan.axis.u_min, plan.axis.u_max, plan.x0, plan.target,
                         max(1, math.ceil(plan.duration / h - 1e-9)), int(plan.switch_time / h))

    def result(self) -> RunResult:
        """The finished run as a :class:`RunResult` (the switching function on the plant's own model)."""
        sc, m = self.scenario, self.m
        self._fill()
        traces = {ax.name: self._trace(j, ax) for j, ax in enumerate(self.axes)}
        sn = scene(m, self.qpos)
        return RunResult(sc.name, str(sc.model), sc.controller, float(m.opt.timestep), self.period,
                         float(self.n_ticks * self.period), self.time, self.qpos, self.qvel, self.ctrl, traces,
                         sn.body_names, sn.body_parents, sn.body_pos, sn.body_quat, sn.geoms)


def run(scenario: Scenario, *, controller: str | None = None, mode: str = "callback") -> RunResult:
    """Simulate ``scenario`` headless and return every signal at every control tick.

    With ``scenario.synchronized`` every reference step is a synchronized move: at its start the controllers'
    bounds are scaled (:func:`tmc_mujoco.core.sync.plan_synchronized`, on the controllers' own models) so that all
    axes arrive together at the slowest axis's minimum time.

    Args:
        scenario: what to run.
        controller: overrides ``scenario.controller``.
        mode: ``"callback"`` (every tick from the MuJoCo control callback) or ``"batched"`` (the same run, with
            stretches of held input stepped in C; see :mod:`tmc_mujoco.sim.batched`).

    Returns:
        The :class:`RunResult`, ``n_ticks + 1`` samples (the last one the final state).

    Raises:
        ScenarioError: unknown mode, or what :func:`prepare` refuses.
        ModelError: the model does not load or an axis cannot be identified.
        RunFailed: MuJoCo reported a warning during the run (the state diverged and was reset, bad accelerations, a
            full constraint buffer, a non-finite input) or a contact acted on a selected axis
            (:mod:`tmc_mujoco.sim.health`); MuJoCo's messages are collected, not printed or logged to a file.
    """
    if controller is not None:
        scenario = scenario.with_controller(controller)
    return execute(scenario, _Run, mode)


def execute(scenario, make_run, mode: str):
    """Prepare ``scenario``, build its run with ``make_run(scenario, m, ids, messages)``, step it in ``mode``
    (:meth:`_Run.step`) and return its result; MuJoCo's warnings are captured and fail the run.

    Raises:
        ScenarioError: an unknown mode; what :func:`prepare` refuses.
    """
    if mode not in MODES:
        raise ScenarioError(f"unknown simulation mode {mode!r}; modes: {', '.join(MODES)}")
    # MuJoCo's control callback is global to the process: whatever was installed is set aside for the whole run
    # (set-up included, which calls mj_forward) and restored afterwards, also when the run fails.
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(None)
    try:
        with capture_warnings() as messages:
            m, ids = prepare(scenario)
            r = make_run(scenario, m, ids, messages)
            r.step(mode)
        return r.result()
    finally:
        mujoco.set_mjcb_control(previous)
