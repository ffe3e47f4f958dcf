"""The run: load, identify, install the control callback, step, restore -> :class:`RunResult`.

Control is sampled: each axis's input is computed once per control tick from the state at the tick and held
(zero-order hold) until the next one. With RK4, MuJoCo calls the control callback at all four stages of every step
(times t, t+h/2, t+h/2, t+h), and the last stage of one step has the same ``d.time`` as the first of the next, so the
step loop, not the clock, tells the callback when a tick starts: it arms a flag before the first step of each tick
and the callback computes only on the armed call, which is the first stage, evaluated at the tick's state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..control import AxisController, make_controller
from ..core import planner
from ..errors import InfeasibleStateError, ScenarioError
from ..result import AxisTrace, GeomInfo, Move, RunResult
from ..scenario import Scenario
from .model import identify_axes, load_model


@dataclass
class _Axis:
    name: str
    ident: object
    controller: AxisController
    move_ticks: list  # tick index at which each reference step starts
    setpoints: list
    disturbances: list  # (k_start, k_stop, amplitude)
    dist: np.ndarray | None = None  # the disturbance at every tick


def _ticks(t: float, period: float) -> int:
    """First tick index at or after time t (tolerant of the rounding in k*period)."""
    return math.ceil(t / period - 1e-9)


def _controller_options(name: str, options: dict) -> dict:
    if name == "paper-tanh" and "tanh_k" in options:
        return {"k": options["tanh_k"]}
    if name == "lqr":
        out = {}
        if "lqr_gains" in options:
            out["gains"] = options["lqr_gains"]
        if "lqr_saturate" in options:
            out["saturate"] = options["lqr_saturate"]
        if "lqr_pos_scale" in options:
            out["pos_scale"] = options["lqr_pos_scale"]
        if "lqr_vel_scale" in options:
            out["vel_scale"] = options["lqr_vel_scale"]
        return out
    if name in ("paper-band", "paper-sat"):
        out = {"delta": options["bl_delta"]} if "bl_delta" in options else {}
        if name == "paper-band" and "tanh_k" in options:
            out["k"] = options["tanh_k"]
        return out
    if name == "ptos":
        keys = {"ptos_alpha": "alpha", "ptos_k2": "k2"}
        return {keys[k]: v for k, v in options.items() if k in keys}
    if name == "lut":
        out = {"table_size": int(options["lut_size"])} if "lut_size" in options else {}
        if "lut_cubic" in options:
            out["cubic"] = options["lut_cubic"]
        return out
    return {}


def prepare(scenario: Scenario):
    """Load and validate everything a run needs, before anything is stepped or written.

    Returns ``(model, identifications)``. Raises :class:`ScenarioError` / :class:`ModelError` with one-line messages.
    """
    m = load_model(scenario.model)
    n_sub = scenario.control_period / m.opt.timestep
    if abs(n_sub - round(n_sub)) > 1e-9 * n_sub or round(n_sub) < 1:
        raise ScenarioError(
            f"{scenario.source}: control_period: {scenario.control_period!r} s is not a multiple of the model "
            f"timestep {m.opt.timestep!r} s"
        )
    ids = identify_axes(m, {name: spec.joint for name, spec in scenario.axes.items()})
    if scenario.synchronized:
        times = {name: [t for t, _ in spec.reference] for name, spec in scenario.axes.items()}
        first_name, first = next(iter(times.items()))
        for name, ts in times.items():
            if ts != first:
                raise ScenarioError(
                    f"{scenario.source}: axes.{name}.reference: a synchronized scenario needs the same step times on "
                    f"every axis; {first_name!r} has {first}, {name!r} has {ts}"
                )
    for name, spec in scenario.axes.items():
        ident = ids[name]
        rng = ident.joint_range
        checks = [(f"axes.{name}.initial[0]", spec.initial[0])]
        checks += [(f"axes.{name}.reference[{i}]", sp) for i, (_, sp) in enumerate(spec.reference)]
        if rng is not None:
            for key, value in checks:
                if not rng[0] <= value <= rng[1]:
                    raise ScenarioError(
                        f"{scenario.source}: {key}: position {value!r} m is outside joint {ident.joint!r} range "
                        f"[{rng[0]!r}, {rng[1]!r}] m"
                    )
        lo, hi = ident.model.velocity_bounds
        if not lo < spec.initial[1] < hi:
            raise ScenarioError(
                f"{scenario.source}: axes.{name}.initial[1]: velocity {spec.initial[1]!r} m/s is outside the feasible "
                f"band ({lo!r}, {hi!r}) m/s of axis {name!r} (a = {ident.model.a!r} > 0)"
            )
    return m, ids


def _geoms(m: mujoco.MjModel) -> tuple[GeomInfo, ...]:
    out = []
    for i in range(m.ngeom):
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[i])) or "world"
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or f"geom_{i}"
        kind = mujoco.mjtGeom(int(m.geom_type[i])).name.removeprefix("mjGEOM_").lower()
        rgba = m.geom_rgba[i]
        if m.geom_matid[i] >= 0:
            rgba = m.mat_rgba[m.geom_matid[i]]
        out.append(GeomInfo(body, name, kind, tuple(map(float, m.geom_size[i])), tuple(map(float, m.geom_pos[i])),
                            tuple(map(float, m.geom_quat[i])), tuple(map(float, rgba))))
    return tuple(out)


MODES = ("callback", "batched")
# Batched mode: rollouts start at the maximum; after a refused promise they restart at the first length and double
# with each whole acceptance.
_FIRST_ROLLOUT = 16
_MAX_ROLLOUT = 1 << 16
_MAX_BACKOFF = 1024  # ticks without rollouts after repeated refusals at the first tick


def _run_callback(m, d, n_ticks, n_sub, compute):
    """Every tick through the MuJoCo control callback, installed for the run and restored after it."""
    tick = {"k": 0, "armed": False}

    def callback(_m, _d):
        if tick["armed"]:
            tick["armed"] = False
            compute(tick["k"])

    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(callback)
    try:
        for k in range(n_ticks):
            tick["k"] = k
            tick["armed"] = True
            mujoco.mj_step(m, d, n_sub)
            if tick["armed"]:  # pragma: no cover - MuJoCo always calls the callback in mj_step
                raise RuntimeError("the control callback was not called")
        # The final state, with the input the controller would apply next (not applied).
        compute(n_ticks)
    finally:
        mujoco.set_mjcb_control(previous)


def _run_batched(m, d, n_ticks, n_sub, compute, axes, events, qpos, qvel, ctrl, sig):
    """The same run with constant-input stretches stepped in C.

    At a tick every controller is called as usual; if all of them promise to hold their output for K > 1 ticks
    (and no reference step or disturbance edge falls inside), the K ticks are rolled out by ``mujoco.rollout``
    with the input held, and each controller then checks, on the states actually reached, that it would have
    given the same output at every one of them; the run resumes at the first tick where one would not. The result
    is the callback run's, without a Python call per RK4 stage or per tick.

    Where the plant does not follow the controllers' models (model error, a load) promises fail at once; the
    rollout length then starts small and doubles only while rollouts are accepted whole, and after a refusal at the
    first tick rollouts pause for a backoff that doubles with each such refusal, so such runs cost about what the
    callback run costs.
    """
    from mujoco import rollout

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(m, spec))
    input_spec = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED  # held input and load
    inputs = np.empty(mujoco.mj_stateSize(m, input_spec))
    scratch = mujoco.MjData(m)
    nq, nv = m.nq, m.nv
    next_event = iter(events + [n_ticks])
    event = next(next_event)
    cap, backoff, resume_at = _MAX_ROLLOUT, 1, 0  # optimistic until a promise is refused
    k = 0
    while k < n_ticks:
        compute(k)
        while event <= k:
            event = next(next_event)
        horizon = min([ax.controller.hold_ticks() for ax in axes] + [event - k, n_ticks - k, cap])
        if horizon <= 1 or k < resume_at:
            mujoco.mj_step(m, d, n_sub)
            k += 1
            continue
        mujoco.mj_getState(m, d, state, spec)
        mujoco.mj_getState(m, d, inputs, input_spec)
        # The constraint solver's warm start is not part of the physics state; carried so that a joint at its
        # limit steps exactly as in the callback run.
        states, _ = rollout.rollout(m, scratch, state, np.broadcast_to(inputs, (horizon * n_sub, inputs.size)),
                                    control_spec=input_spec, initial_warmstart=d.qacc_warmstart.copy())
        ticks = states[0, n_sub - 1 :: n_sub]  # states at ticks k+1 .. k+horizon
        tq, tv = ticks[:, 1 : 1 + nq], ticks[:, 1 + nq : 1 + nq + nv]
        accepted = horizon  # ticks k+1 .. k+accepted-1 keep the input; the run resumes at k+accepted
        for ax in axes:
            ok = ax.controller.holds(tq[: horizon - 1, ax.ident.qpos_index],
                                     tv[: horizon - 1, ax.ident.dof_index])
            bad = np.flatnonzero(~ok)
            if bad.size:
                accepted = min(accepted, int(bad[0]) + 1)
        span = slice(k + 1, k + accepted)
        qpos[span] = tq[: accepted - 1]
        qvel[span] = tv[: accepted - 1]
        ctrl[span] = d.ctrl
        for ax in axes:
            x = tq[: accepted - 1, ax.ident.qpos_index]
            v = tv[: accepted - 1, ax.ident.dof_index]
            ax.controller.observe(x, v)
            sg = sig[ax.name]
            sg["x"][span], sg["v"][span] = x, v
            sg["u"][span], sg["ref"][span] = sg["u"][k], sg["ref"][k]
        if accepted == horizon:
            mujoco.mj_setState(m, d, ticks[accepted - 1], spec)
            d.qacc_warmstart[:] = scratch.qacc_warmstart
            cap, backoff = min(2 * cap, _MAX_ROLLOUT), 1
        else:  # rollout returns no warm start for an inner tick: step there (in C, no callback)
            mujoco.mj_step(m, d, accepted * n_sub)
            cap = _FIRST_ROLLOUT
            if accepted == 1:
                backoff = min(2 * backoff, _MAX_BACKOFF)
                resume_at = k + backoff
        k += accepted
    compute(n_ticks)


def run(scenario: Scenario, *, controller: str | None = None, mode: str = "callback") -> RunResult:
    """Simulate ``scenario`` headless and return every signal at every control tick.

    With ``scenario.synchronized`` every reference step is a synchronized move: at its start the controllers'
    bounds are scaled (:func:`tmc_mujoco.sync.plan_synchronized`, on the controllers' own models) so that all axes
    arrive together at the slowest axis's minimum time.

    Args:
        scenario: what to run.
        controller: overrides ``scenario.controller``.
        mode: ``"callback"`` (every tick from the MuJoCo control callback) or ``"batched"`` (the same run, with
            stretches of held input stepped in C; see :func:`_run_batched`).
    """
    if mode not in MODES:
        raise ScenarioError(f"unknown simulation mode {mode!r}; modes: {', '.join(MODES)}")
    if controller is not None:
        scenario = scenario.with_controller(controller)
    # MuJoCo's control callback is global to the process: whatever was installed is set aside for the whole run
    # (set-up included, which calls mj_forward) and restored afterwards, also when the run fails.
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(None)
    try:
        return _run(scenario, mode)
    finally:
        mujoco.set_mjcb_control(previous)


def _run(scenario: Scenario, mode: str) -> RunResult:
    m, ids = prepare(scenario)
    period = scenario.control_period
    n_sub = round(period / m.opt.timestep)
    n_ticks = max(1, round(scenario.duration / period))

    axes: list[_Axis] = []
    for name, spec in scenario.axes.items():
        ident = ids[name]
        ctrl_model = ident.model.scaled(scenario.mismatch_a, scenario.mismatch_b)
        ctl = make_controller(scenario.controller, ctrl_model, period,
                              **_controller_options(scenario.controller, scenario.options))
        dists = [(_ticks(d.start, period), _ticks(d.stop, period), d.amplitude)
                 for d in scenario.disturbances if d.axis == name]
        axes.append(_Axis(name, ident, ctl, [_ticks(t, period) for t, _ in spec.reference],
                          [sp for _, sp in spec.reference], dists))

    d = mujoco.MjData(m)
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key >= 0:
        mujoco.mj_resetDataKeyframe(m, d, key)
    for ax, spec in zip(axes, scenario.axes.values(), strict=True):
        d.qpos[ax.ident.qpos_index] = spec.initial[0]
        d.qvel[ax.ident.dof_index] = spec.initial[1]
    mujoco.mj_forward(m, d)

    n = n_ticks + 1
    time = np.arange(n) * period
    qpos = np.empty((n, m.nq))
    qvel = np.empty((n, m.nv))
    ctrl = np.empty((n, m.nu))
    sig = {ax.name: {k: np.empty(n) for k in ("x", "v", "u", "ref")} for ax in axes}
    for ax in axes:
        ax.dist = np.zeros(n)
        for k0, k1, amp in ax.disturbances:
            ax.dist[k0:k1] += amp
    move_idx = {ax.name: -1 for ax in axes}
    moves = {ax.name: [] for ax in axes}

    def start_moves(k):
        """Axes whose next reference step begins at tick k get their new target (all together if synchronized)."""
        starting = []
        for ax in axes:
            j = move_idx[ax.name]
            while j + 1 < len(ax.move_ticks) and ax.move_ticks[j + 1] <= k:
                j += 1
            if j != move_idx[ax.name]:
                move_idx[ax.name] = j
                x0 = (float(d.qpos[ax.ident.qpos_index]), float(d.qvel[ax.ident.dof_index]))
                starting.append((ax, x0, ax.setpoints[j]))
        scales, planned = [1.0] * len(starting), [None] * len(starting)
        if scenario.synchronized and starting:
            from ..core.sync import plan_synchronized

            sp = plan_synchronized([ax.controller.base_model for ax, _, _ in starting],
                                   [x0 for _, x0, _ in starting], [t for _, _, t in starting])
            scales, planned = sp.scales, sp.arrival_times
        for (ax, x0, target), scale, when in zip(starting, scales, planned, strict=True):
            ax.controller.set_target(target, bound_scale=scale)
            moves[ax.name].append((k, x0, target, when))

    def compute(k):
        start_moves(k)
        for ax in axes:
            ident = ax.ident
            x1 = float(d.qpos[ident.qpos_index])
            x2 = float(d.qvel[ident.dof_index])
            u = ax.controller(x1, x2)
            d.ctrl[ident.actuator_index] = u + ident.hold
            # The disturbance is an external force on the joint, not part of the actuator's input: the motor's
            # limits bound the controller, not the load.
            d.qfrc_applied[ident.dof_index] = ident.gear * ax.dist[k]
            s = sig[ax.name]
            s["x"][k], s["v"][k], s["u"][k], s["ref"][k] = x1, x2, u, ax.controller.target
        qpos[k] = d.qpos
        qvel[k] = d.qvel
        ctrl[k] = d.ctrl

    if mode == "callback":
        _run_callback(m, d, n_ticks, n_sub, compute)
    else:
        events = sorted({k for ax in axes for k in ax.move_ticks}
                        | {k for ax in axes for k0, k1, _ in ax.disturbances for k in (k0, k1)})
        _run_batched(m, d, n_ticks, n_sub, compute, axes, events, qpos, qvel, ctrl, sig)

    for ax in axes:
        s = sig[ax.name]
        s["dist"] = ax.dist
        true = ax.ident.model
        with np.errstate(invalid="ignore"):
            s["s"] = planner.switching_function(true.a, true.acc_pos, true.acc_neg, s["x"] - s["ref"], s["v"])

    body_ids = list(range(m.nbody))  # few bodies; the static ones (world, frame) too, so the 3D view is complete
    body_names = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or ("world" if b == 0 else f"body_{b}")
                       for b in body_ids)
    body_pos, body_quat = _body_poses(m, qpos, body_ids)
    body_parents = tuple(-1 if b == 0 else body_ids.index(int(m.body_parentid[b])) for b in body_ids)

    traces = {}
    for ax in axes:
        s = sig[ax.name]
        mv = []
        starts = moves[ax.name]
        for i, (k0, x0, target, planned) in enumerate(starts):
            k1 = starts[i + 1][0] if i + 1 < len(starts) else n_ticks
            try:
                plan = ax.ident.model.plan(x0, target)
            except InfeasibleStateError:
                plan = None
            mv.append(Move(i, float(time[k0]), float(time[k1]), x0, target, plan, planned))
        traces[ax.name] = AxisTrace(ax.name, ax.ident.joint, ax.ident.model, ax.ident.hold, s["x"], s["v"], s["u"],
                                    s["dist"], s["ref"], s["s"], tuple(mv))
    return RunResult(scenario.name, str(scenario.model), scenario.controller, float(m.opt.timestep), period,
                     float(n_ticks * period), time, qpos, qvel, ctrl, traces, body_names, body_parents, body_pos,
                     body_quat, _geoms(m))


def _body_poses(m, qpos, body_ids):
    """World poses of the bodies at every sample: kinematics only, no physics.

    With slide joints only (a gantry), body positions are affine in qpos and orientations constant, so one
    kinematics pass per joint gives the exact map and the poses of every sample are one matrix product.
    """
    d = mujoco.MjData(m)
    n = len(qpos)
    if m.njnt and np.all(m.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE):
        d.qpos[:] = m.qpos0
        mujoco.mj_kinematics(m, d)
        base = d.xpos[body_ids].copy()
        quat = np.broadcast_to(d.xquat[body_ids], (n, len(body_ids), 4)).copy()
        jac = np.empty((m.nq, len(body_ids), 3))
        for j in range(m.nq):
            d.qpos[:] = m.qpos0
            d.qpos[j] += 1.0
            mujoco.mj_kinematics(m, d)
            jac[j] = d.xpos[body_ids] - base
        pos = base + np.einsum("nj,jbk->nbk", qpos - m.qpos0, jac)
        return pos, quat
    pos = np.empty((n, len(body_ids), 3))
    quat = np.empty((n, len(body_ids), 4))
    for i, q in enumerate(qpos):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        pos[i] = d.xpos[body_ids]
        quat[i] = d.xquat[body_ids]
    return pos, quat


__all__ = ["MODES", "prepare", "run"]
