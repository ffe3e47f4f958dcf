"""The entity layout of a recording, and the logging of the per-axis signals: plots, phase plane, events.

The ``world/...`` entities are logged by :mod:`tmc_mujoco.viz.world`, the others here, where every value is read from
the RunResult and the run's metrics; the one thing drawn that the run does not hold is each move's switching
curve, evaluated from the axis model and the move's target.

Entity layout (``{axis}`` is a key of ``RunResult.axes``, ``{k}`` the move index; all on timeline ``sim_time``,
a duration in seconds):

``plots/{axis}/position | reference | velocity | control | switching_function``
    ``rr.Scalars``, one sample per (decimated) control tick, sent as columns; ``rr.SeriesLines`` style static.
    Units: [m], [m], [m/s], [ctrl units above the hold value], [m].
``plots/{axis}/load/applied | estimated``
    Only for an axis that carried a disturbance or whose controller estimated a load (:func:`shows_load`):
    ``rr.Scalars`` per (decimated) tick [units of u], the disturbance the run applied (``AxisTrace.disturbance``) and
    the load the controller planned that tick with (``AxisTrace.load_estimate``; the exact law's estimate follows
    the applied load one tick late, the tick whose miss tells it). ``estimated`` is absent for a controller that
    estimates no load.
``plots/{axis}/v_max/upper | lower``
    Only for an axis with a velocity cap: ``+-v_max`` [m/s] at the run's first and last tick, in the velocity panel.
``plots/{axis}/rate``, ``plots/{axis}/u_rate/upper | lower``
    Only for an axis with a rate limit (``AxisTrace.u_rate``): ``rr.Scalars`` per (decimated) tick, the input's rate
    into that tick ``(u_k - u_{k-1})/h`` [units of u per s] (from the hold input 0 into the first), and the bound
    ``+-u_rate`` at the run's first and last tick.
``phase/{axis}/v_max``
    Only for an axis with a velocity cap: static ``rr.LineStrips2D``, the lines ``x2 = +-v_max`` over the positions
    the run visits.
``phase/{axis}/state``
    ``rr.Points2D`` with one point, the current state ``(x1 [m], x2 [m/s])``, per decimated tick (columns); shown
    latest-at.
``phase/{axis}/trajectory``
    ``rr.Points2D``, the same one point per decimated tick (columns): the ``(x1, x2)`` path on ``sim_time``. The
    default blueprint gives this entity the visible time range ``(-inf, cursor]``
    (:func:`~tmc_mujoco.viz.blueprint.trajectory_time_range`), so the phase view draws the path travelled so far,
    growing with the time cursor; storage is linear in the run.
``phase/{axis}/switching_curve/move_{k}``
    ``rr.LineStrips2D`` at ``t_start``: two strips, the branches ``v <= 0`` and ``v >= 0`` of the switching curve
    through ``(target, 0)`` of the true axis model (with friction: its shifted branches; in a synchronized move
    with its bounds scaled as the move ran, ``Move.executed``), over the velocities the move visits (+20 % margin,
    always a little around 0), strictly inside the feasible velocity band and the cap.
``phase/{axis}/switch_point/move_{k}``, ``phase/{axis}/target/move_{k}``
    ``rr.Points2D`` at ``t_start``: the executed plan's switch state and ``(target, 0)``.
    Moves without a plan (infeasible start) have no curve, switch point or target entity. The move entities are
    cleared at ``t_end`` (except for the last move) so the phase view shows the current move only.
``world/gantry/{body}/{child body}/...``
    The kinematic tree of ``RunResult.body_parents`` (:func:`~tmc_mujoco.viz.world.body_entities`): the world body
    (a root named ``world`` at the identity pose) is ``world/gantry`` itself, its children are
    ``world/gantry/{body}``, and each further body is an entity under its parent's, e.g.
    ``world/gantry/frame/x_carriage/y_carriage/z_carriage``.
    Each body carries an ``rr.Transform3D`` LOCAL to its parent, ``inverse(parent_world) * body_world``
    (translation [m] and quaternion, MuJoCo w-x-y-z converted to Rerun's x-y-z-w), per tick decimated to about
    100 Hz, or once as static if it never changes (a fixed frame). Composing the transforms down the entity path
    gives the body's world pose. Without ``body_parents`` every body is a root with its world pose.
``world/gantry/{...body}/{geom}``
    static ``rr.Boxes3D`` (``box``; other MuJoCo geom types as ``Ellipsoids3D``/``Cylinders3D``/``Capsules3D``)
    in the body frame, under its body's entity (:func:`~tmc_mujoco.viz.world.geom_entities`); ``{geom}`` is the
    geom name, or ``geom_{i}`` if it has none or the name is taken by a child body or an earlier geom.
``world/gantry/target``
    ``rr.Points3D`` in world coordinates (``world/gantry`` has no transform), the Cartesian set-point, logged
    whenever a reference changes. Convention: the axes named ``x``, ``y``, ``z`` move the tool along the world axes
    of the same name with positive sign, so the target is ``tool_home + (reference - position(t=0))`` per named axis
    and ``tool_home`` along the others; the tool is the body whose name contains ``tool`` (else the last body).
    Skipped without a named axis or without body poses. A root body named ``target`` or ``tool_path`` is
    ``world/gantry/{name}_body``.
``world/gantry/tool_path``
    static ``rr.LineStrips3D`` in world coordinates, only with ``write_rrd(..., tool_path=True)``: one strip, the
    world positions of the tool body (the same body and point as ``world/gantry/target``) at the ~100 Hz ticks of
    the body poses.
``world/camera``
    ``rr.Image`` per camera frame, if frames are given.
``events/{axis}``
    ``rr.TextLog``: move start (with the analytic T*), the planned switch, and the measured arrival: the
    ``arrival_time`` of the run's metrics, the first time after which ``|x1 - target| <= tol_pos`` and
    ``|x2| <= tol_vel`` hold to the end of the move (1e-6 m and 1e-6 m/s by default).

Phase-plane entities carry a static ``Transform3D(scale=(1, -1, 1))``: Rerun's 2D views point y down, the flip makes
velocity point up on screen. The stored positions are the physical ``(x1, x2)``.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from ..metrics import MoveMetrics
from ..result import AxisTrace
from .curves import curve_velocities, move_indices, switching_curve

TIMELINE = "sim_time"

SIGNALS = {
    # entity name: (AxisTrace attribute, series name suffix, color); a color per signal so that position and
    # reference differ in their shared panel.
    "position": ("position", "x1 [m]", (31, 119, 180)),
    "reference": ("reference", "reference [m]", (255, 127, 14)),
    "velocity": ("velocity", "x2 [m/s]", (44, 160, 44)),
    "control": ("control", "u", (214, 39, 40)),
    "switching_function": ("switching", "s [m]", (148, 103, 189)),
}
LOAD_SIGNALS = {
    # entity name under plots/{axis}/load: (AxisTrace attribute, series name suffix, color)
    "applied": ("disturbance", "load applied [u]", (127, 127, 127)),
    "estimated": ("load_estimate", "load estimated [u]", (214, 39, 40)),
}
# Children of phase/{axis}; the last three get one entity per move.
PHASE_CHILDREN = ("state", "trajectory", "switching_curve", "switch_point", "target")
_PER_MOVE = PHASE_CHILDREN[2:]
_FLIP_Y = rr.Transform3D(scale=[1.0, -1.0, 1.0])


def entity(*parts: str) -> str:
    """An entity path from a root (taken as is) and further parts (escaped: a body or axis name may hold ``/``)."""
    return "/".join(rr.escape_entity_path_part(p) if i else p for i, p in enumerate(parts))


def time_column(t) -> rr.TimeColumn:
    """Times [s], shape (M,), as a column on the ``sim_time`` timeline."""
    return rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))


def decimated_indices(n: int, decimate: int) -> np.ndarray:
    """Every ``decimate``-th index of ``range(n)``, always including the last one; shape (M,)."""
    if n == 0:
        return np.zeros(0, dtype=int)
    idx = np.arange(0, n, decimate)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def log_plots(rec: rr.RecordingStream, name: str, trace: AxisTrace, time: np.ndarray, idx: np.ndarray) -> None:
    """``plots/{name}/...``: each signal of ``trace`` at the ticks ``idx`` of ``time`` [s], one column each."""
    for signal, (attr, label, color) in SIGNALS.items():
        path = entity("plots", name, signal)
        rec.log(path, rr.SeriesLines(names=f"{name}: {label}", colors=[color]), static=True)
        values = np.asarray(getattr(trace, attr), dtype=float)[idx]
        rec.send_columns(path, indexes=[time_column(time[idx])], columns=rr.Scalars.columns(scalars=values))
    if shows_load(trace):
        for signal, (attr, label, color) in LOAD_SIGNALS.items():
            series = getattr(trace, attr)
            if series is None:
                continue
            path = entity("plots", name, "load", signal)
            rec.log(path, rr.SeriesLines(names=f"{name}: {label}", colors=[color]), static=True)
            values = np.asarray(series, dtype=float)[idx]
            rec.send_columns(path, indexes=[time_column(time[idx])], columns=rr.Scalars.columns(scalars=values))
    if trace.u_rate is not None and idx.size:
        _log_rate(rec, name, trace, time, idx)
    cap = trace.model.v_max
    if np.isfinite(cap) and idx.size:  # the velocity cap, drawn in the velocity panel at the run's ends
        ends = time[idx[[0, -1]]]
        for side, value in (("upper", cap), ("lower", -cap)):
            path = entity("plots", name, "v_max", side)
            rec.log(path, rr.SeriesLines(names=f"{name}: v_max [m/s]", colors=[(120, 120, 120)]), static=True)
            rec.send_columns(path, indexes=[time_column(ends)], columns=rr.Scalars.columns(scalars=[value, value]))


def _log_rate(rec: rr.RecordingStream, name: str, trace: AxisTrace, time: np.ndarray, idx: np.ndarray) -> None:
    """``plots/{name}/rate`` and its bound ``plots/{name}/u_rate/upper | lower``."""
    period = float(time[1] - time[0]) if time.size > 1 else 1.0
    rate = np.diff(np.concatenate(([0.0], np.asarray(trace.control, dtype=float)))) / period
    path = entity("plots", name, "rate")
    rec.log(path, rr.SeriesLines(names=f"{name}: du/dt [u/s]", colors=[(214, 39, 40)]), static=True)
    rec.send_columns(path, indexes=[time_column(time[idx])], columns=rr.Scalars.columns(scalars=rate[idx]))
    ends = time[idx[[0, -1]]]
    for side, value in (("upper", trace.u_rate), ("lower", -trace.u_rate)):
        path = entity("plots", name, "u_rate", side)
        rec.log(path, rr.SeriesLines(names=f"{name}: u_rate [u/s]", colors=[(120, 120, 120)]), static=True)
        rec.send_columns(path, indexes=[time_column(ends)], columns=rr.Scalars.columns(scalars=[value, value]))


def shows_load(trace: AxisTrace) -> bool:
    """Whether the recording draws the axis's load panel: it carried a disturbance or its controller estimated a
    load (a nominal run's recording stays as it was)."""
    est = trace.load_estimate
    return bool(np.any(np.asarray(trace.disturbance) != 0.0)) or (est is not None and bool(np.any(est != 0.0)))


def log_phase(rec: rr.RecordingStream, name: str, trace: AxisTrace, time: np.ndarray, idx: np.ndarray) -> None:
    """``phase/{name}/...``: the state and its path at the ticks ``idx``, and each planned move's curve and points."""
    root = entity("phase", name)
    for child in PHASE_CHILDREN:
        rec.log(f"{root}/{child}", _FLIP_Y, static=True)
    x1 = np.asarray(trace.position, dtype=float)
    x2 = np.asarray(trace.velocity, dtype=float)
    points = rr.Points2D.columns(positions=np.stack([x1[idx], x2[idx]], axis=-1))
    rec.log(f"{root}/state", rr.Points2D.from_fields(radii=-4.0, colors=[(255, 255, 255)]), static=True)
    rec.send_columns(f"{root}/state", indexes=[time_column(time[idx])], columns=points)
    rec.log(f"{root}/trajectory", rr.Points2D.from_fields(radii=-1.5, colors=[(31, 119, 180)]), static=True)
    rec.send_columns(f"{root}/trajectory", indexes=[time_column(time[idx])], columns=points)
    cap = trace.model.v_max
    if np.isfinite(cap) and x1.size:  # the cap in the phase plane: two lines over the positions visited
        lo, hi = float(np.min(x1)), float(np.max(x1))
        pad = 0.1 * (hi - lo) + 1e-3
        strips = [[(lo - pad, cap), (hi + pad, cap)], [(lo - pad, -cap), (hi + pad, -cap)]]
        rec.log(f"{root}/v_max", _FLIP_Y, static=True)
        rec.log(f"{root}/v_max", rr.LineStrips2D(strips, colors=[(120, 120, 120)], radii=-1.0), static=True)
    for k, move in enumerate(trace.moves):
        mi = move_indices(time, move)
        if mi.size == 0 or move.plan is None:
            continue
        rec.set_time(TIMELINE, duration=move.t_start)
        move_name = f"move_{move.index}"
        neg, pos = curve_velocities(trace, x2[mi])
        rec.log(
            f"{root}/switching_curve/{move_name}",
            rr.LineStrips2D(
                [switching_curve(trace, move.target, neg, move.executed.axis),
                 switching_curve(trace, move.target, pos, move.executed.axis)],
                colors=[(148, 103, 189)],
                radii=-1.0,
            ),
        )
        rec.log(
            f"{root}/switch_point/{move_name}",
            rr.Points2D([move.executed.switch_state], colors=[(214, 39, 40)], radii=-5.0),
        )
        rec.log(f"{root}/target/{move_name}", rr.Points2D([(move.target, 0.0)], colors=[(255, 127, 14)], radii=-5.0))
        if k + 1 < len(trace.moves):
            # Clear at the end so old curves do not pile up in the view; the data stays in the store at t_start.
            rec.set_time(TIMELINE, duration=move.t_end)
            for child in _PER_MOVE:
                rec.log(f"{root}/{child}/{move_name}", rr.Clear(recursive=False))
    rec.reset_time()


def log_events(rec: rr.RecordingStream, name: str, trace: AxisTrace, move_metrics: list[MoveMetrics]) -> None:
    """``events/{name}``: each move's start and planned switch (from its plan) and its arrival (from the metrics).

    Args:
        rec: the open stream.
        name: the axis name.
        trace: the axis's trace; each move's plan gives T* and the switch.
        move_metrics: the axis's metrics, indexed by ``Move.index``; ``arrival_time`` [s after ``t_start``] is the
            measured arrival, logged as it is.
    """
    path = entity("events", name)
    for move in trace.moves:
        plan = move.plan
        tag = f"{name} move {move.index}"
        x0 = f"({move.x0[0]:.6g} m, {move.x0[1]:.6g} m/s)"
        rec.set_time(TIMELINE, duration=move.t_start)
        if plan is None:
            rec.log(path, rr.TextLog(f"{tag} start: x0 = {x0}, target {move.target:.6g} m, infeasible", level="WARN"))
        else:
            rec.log(
                path,
                rr.TextLog(
                    f"{tag} start at t = {move.t_start:.6f} s: x0 = {x0}, target {move.target:.6g} m, "
                    f"T* = {plan.duration:.9f} s (planned arrival t = {move.t_start + _planned(move):.6f} s)",
                    level="INFO",
                ),
            )
            ran = move.executed
            if 0.0 < ran.switch_time < ran.duration:
                t_sw = move.t_start + move.delay + ran.switch_time
                sx, sv = ran.switch_state
                rec.set_time(TIMELINE, duration=t_sw)
                rec.log(
                    path,
                    rr.TextLog(
                        f"{tag} switch (plan) at t = {t_sw:.6f} s: state ({sx:.6g} m, {sv:.6g} m/s), "
                        f"u {ran.controls[0]:.6g} -> {ran.controls[1]:.6g}",
                        level="INFO",
                    ),
                )
        rel = move_metrics[move.index].arrival_time
        if rel is None:
            rec.set_time(TIMELINE, duration=move.t_end)
            rec.log(path, rr.TextLog(f"{tag}: not arrived by t = {move.t_end:.6f} s", level="WARN"))
            continue
        t_arr = move.t_start + rel
        rec.set_time(TIMELINE, duration=t_arr)
        took = t_arr - move.t_start
        extra = "" if plan is None else (f", T* = {plan.duration:.9f} s, measured - planned = "
                                         f"{took - _planned(move):+.3e} s")
        rec.log(path, rr.TextLog(f"{tag} arrived at t = {t_arr:.6f} s (after {took:.6f} s{extra})"))
    rec.reset_time()


def _planned(move) -> float:
    """The arrival the controllers planned for a move [s after its start]: T_sync in a synchronized run, else T*."""
    return move.plan.duration if move.planned_time is None else move.planned_time
