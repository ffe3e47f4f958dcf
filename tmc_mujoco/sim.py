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

from . import planner
from .axis import AxisModel
from .control import AxisController, make_controller
from .errors import InfeasibleStateError, ScenarioError
from .model import identify_axes, load_model
from .result import AxisTrace, GeomInfo, Move, RunResult
from .scenario import Scenario


@dataclass
class _Axis:
    name: str
    ident: object
    controller: AxisController
    move_ticks: list  # tick index at which each reference step starts
    setpoints: list
    disturbances: list  # (k_start, k_stop, amplitude)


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


def run(scenario: Scenario, *, controller: str | None = None) -> RunResult:
    """Simulate ``scenario`` headless and return every signal at every control tick.

    With ``scenario.synchronized`` every reference step is a synchronized move: at its start the controllers'
    bounds are scaled (:func:`tmc_mujoco.sync.plan_synchronized`, on the controllers' own models) so that all axes
    arrive together at the slowest axis's minimum time.

    Args:
        scenario: what to run.
        controller: overrides ``scenario.controller``.
    """
    if controller is not None:
        scenario = scenario.with_controller(controller)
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
    sig = {ax.name: {k: np.empty(n) for k in ("x", "v", "u", "dist", "ref", "s")} for ax in axes}
    move_idx = {ax.name: -1 for ax in axes}
    moves = {ax.name: [] for ax in axes}
    tick = {"k": 0, "armed": False}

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
                moves[ax.name].append((k, x0, ax.setpoints[j]))
        scales = [1.0] * len(starting)
        if scenario.synchronized and starting:
            from .sync import plan_synchronized

            scales = plan_synchronized([ax.controller.base_model for ax, _, _ in starting],
                                       [x0 for _, x0, _ in starting], [t for _, _, t in starting]).scales
        for (ax, _, target), scale in zip(starting, scales, strict=True):
            ax.controller.set_target(target, bound_scale=scale)

    def compute(k):
        start_moves(k)
        for ax in axes:
            ident = ax.ident
            x1 = float(d.qpos[ident.qpos_index])
            x2 = float(d.qvel[ident.dof_index])
            target = ax.controller.target
            u = ax.controller(x1, x2)
            dist = sum(amp for k0, k1, amp in ax.disturbances if k0 <= k < k1)
            d.ctrl[ident.actuator_index] = u + ident.hold + dist
            s = sig[ax.name]
            true = ident.model
            s["x"][k], s["v"][k], s["u"][k], s["dist"][k], s["ref"][k] = x1, x2, u, dist, target
            s["s"][k] = planner.switching_function_f(true.a, true.acc_pos, true.acc_neg, x1 - target, x2)
        qpos[k] = d.qpos
        qvel[k] = d.qvel
        ctrl[k] = d.ctrl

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
            for _ in range(n_sub):
                mujoco.mj_step(m, d)
            if tick["armed"]:  # pragma: no cover - MuJoCo always calls the callback in mj_step
                raise RuntimeError("the control callback was not called")
        # The final state, with the input the controller would apply next (not applied).
        tick["k"] = n_ticks
        compute(n_ticks)
    finally:
        mujoco.set_mjcb_control(previous)

    body_ids = list(range(m.nbody))  # few bodies; the static ones (world, frame) too, so the 3D view is complete
    body_names = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or ("world" if b == 0 else f"body_{b}")
                       for b in body_ids)
    body_pos, body_quat = _body_poses(m, qpos, body_ids)

    traces = {}
    for ax in axes:
        s = sig[ax.name]
        mv = []
        starts = moves[ax.name]
        for i, (k0, x0, target) in enumerate(starts):
            k1 = starts[i + 1][0] if i + 1 < len(starts) else n_ticks
            try:
                plan = ax.ident.model.plan(x0, target)
            except InfeasibleStateError:
                plan = None
            mv.append(Move(i, float(time[k0]), float(time[k1]), x0, target, plan))
        traces[ax.name] = AxisTrace(ax.name, ax.ident.joint, ax.ident.model, ax.ident.hold, s["x"], s["v"], s["u"],
                                    s["dist"], s["ref"], s["s"], tuple(mv))
    return RunResult(scenario.name, str(scenario.model), scenario.controller, float(m.opt.timestep), period,
                     float(n_ticks * period), time, qpos, qvel, ctrl, traces, body_names, body_pos, body_quat,
                     _geoms(m))


def _body_poses(m, qpos, body_ids):
    """World poses of the bodies at every sample: kinematics only, no physics."""
    d = mujoco.MjData(m)
    pos = np.empty((len(qpos), len(body_ids), 3))
    quat = np.empty((len(qpos), len(body_ids), 4))
    for i, q in enumerate(qpos):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        pos[i] = d.xpos[body_ids]
        quat[i] = d.xquat[body_ids]
    return pos, quat


__all__ = ["AxisModel", "prepare", "run"]
