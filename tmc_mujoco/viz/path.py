"""The entities of a path run (``RunResult.path`` set): the planned polyline, the path speed, the deviation, and the
(s, v) phase plane. Nothing here re-runs the model; the curves are evaluated from the plan.

Entity layout (timeline ``sim_time``; ``s`` is the arc length along the polyline from its first waypoint [m]):

``world/gantry/planned_path``
    static ``rr.LineStrips3D``: the waypoints in world coordinates (the tool's start plus each waypoint's offset from
    the first, the convention of ``world/gantry/target``); the tool's own path is ``world/gantry/tool_path``.
``plots/path/speed``, ``plots/path/speed_planned``
    ``rr.Scalars`` per (decimated) tick: the measured path speed ``v = x' . d`` [m/s] on the segment nearest the
    tool, and the plan's.
``plots/path/deviation``
    ``rr.Scalars`` per physics step: the tool's distance from the polyline [m] (what ``max_path_deviation`` is the
    maximum of), and ``plots/path/held_bound`` the bound under a held input [m], static level.
``phase/path/planned``, ``phase/path/trajectory``, ``phase/path/state``
    the (s [m], v [m/s]) phase plane: the planned profile (``rr.LineStrips2D``, static), the measured (s, v) per
    decimated tick (``rr.Points2D`` columns, drawn up to the cursor), and the current point.
``phase/path/switching_curve/segment_{k}``
    static ``rr.LineStrips2D``, two strips per segment: accelerating from rest on the upper envelope (green) and
    braking to rest at the segment's end on the lower one (red), up to the highest admissible path speed (or 1.3 x
    the plan's peak); they cross at the plan's switch.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from ..core.line import switching_curves
from ..core.path import PathPlan, project_polyline
from ..result import RunResult
from .entities import decimated_indices, time_column
from .tree import tool_index

PATH_PLOTS = "plots/path"
PATH_PHASE = "phase/path"
_FLIP_Y = rr.Transform3D(scale=[1.0, -1.0, 1.0])
CURVE_SAMPLES = 256


def locate(plan: PathPlan, points: np.ndarray, velocities: np.ndarray):
    """Per sample the nearest segment's arc length s [m] (from the polyline's start) and path speed v [m/s]."""
    _, k, s = project_polyline(points, plan.waypoints)
    directions = np.array([seg.direction for seg in plan.segments])
    return s, np.einsum("ij,ij->i", velocities, directions[k])


def planned_profile(plan: PathPlan, t: np.ndarray):
    """The plan's arc length s [m] and path speed v [m/s] at times ``t`` [s] from its start."""
    segs = plan.segments
    s, v = np.zeros_like(t), np.zeros_like(t)
    offset = 0.0
    for k, (seg, t0) in enumerate(zip(segs, plan.starts, strict=True)):
        sel = t >= t0
        if k + 1 < len(segs):
            sel = sel & (t < plan.starts[k + 1])
        p = seg.path_at(t[sel] - t0)
        s[sel], v[sel] = offset + p[:, 0], p[:, 1]
        offset += seg.length
    return s, v


def log_path(rec: rr.RecordingStream, result: RunResult, decimate: int) -> None:
    """Every entity of the module docstring, for a result with ``path``."""
    trace = result.path
    plan = trace.plan
    time = np.asarray(result.time, dtype=float)
    idx = decimated_indices(time.size, decimate)
    names = list(result.axes)
    pos = np.stack([np.asarray(result.axes[n].position, dtype=float) for n in names], axis=-1)
    vel = np.stack([np.asarray(result.axes[n].velocity, dtype=float) for n in names], axis=-1)
    _log_planned_path(rec, result, plan)
    s, v = locate(plan, pos[idx], vel[idx])
    t_plan = time[idx] - trace.t_start
    s_plan, v_plan = planned_profile(plan, np.clip(t_plan, 0.0, None))
    v_plan = np.where(t_plan < 0.0, 0.0, v_plan)
    for name, values, color, label in (("speed", v, (31, 119, 180), "v [m/s]"),
                                       ("speed_planned", v_plan, (255, 127, 14), "v planned [m/s]")):
        rec.log(f"{PATH_PLOTS}/{name}", rr.SeriesLines(names=f"path: {label}", colors=[color]), static=True)
        rec.send_columns(f"{PATH_PLOTS}/{name}", indexes=[time_column(time[idx])],
                         columns=rr.Scalars.columns(scalars=values))
    sidx = decimated_indices(len(trace.step_time), decimate)
    rec.log(f"{PATH_PLOTS}/deviation", rr.SeriesLines(names="path: deviation [m]", colors=[(214, 39, 40)]),
            static=True)
    rec.send_columns(f"{PATH_PLOTS}/deviation", indexes=[time_column(trace.step_time[sidx])],
                     columns=rr.Scalars.columns(scalars=np.asarray(trace.deviation, dtype=float)[sidx]))
    rec.log(f"{PATH_PLOTS}/held_bound", rr.SeriesLines(names="path: held-input bound [m]", colors=[(127, 127, 127)]),
            static=True)
    rec.send_columns(f"{PATH_PLOTS}/held_bound", indexes=[time_column(time[[0, -1]])],
                     columns=rr.Scalars.columns(scalars=np.full(2, float(trace.held_bound))))
    _log_phase(rec, plan, time[idx], s, v)


def _log_planned_path(rec, result: RunResult, plan) -> None:
    pos = np.asarray(result.body_pos, dtype=float)
    names = list(result.axes)
    if pos.ndim != 3 or pos.shape[0] == 0 or not result.body_names:
        return
    home = pos[0, tool_index(tuple(result.body_names))].copy()
    wps = np.asarray(plan.waypoints, dtype=float)
    pts = np.repeat(home[None], len(wps), axis=0)
    for i, c in enumerate("xyz"):
        if c in names:
            j = names.index(c)
            pts[:, i] += wps[:, j] - float(result.axes[c].position[0])
    rec.log("world/gantry/planned_path", rr.LineStrips3D([pts], colors=[(44, 160, 44)], radii=-2.0), static=True)


def _log_phase(rec, plan, t: np.ndarray, s: np.ndarray, v: np.ndarray) -> None:
    for child in ("planned", "trajectory", "state", "switching_curve"):
        rec.log(f"{PATH_PHASE}/{child}", _FLIP_Y, static=True)
    strips, offset = [], 0.0
    for k, seg in enumerate(plan.segments):
        tt = np.linspace(0.0, seg.duration, CURVE_SAMPLES)
        p = seg.path_at(tt)
        strips.append(np.stack([offset + p[:, 0], p[:, 1]], axis=-1))
        w = np.linspace(0.0, 1.3 * seg.v_peak, CURVE_SAMPLES)
        acc, brk = switching_curves(seg, w)
        curves = [np.stack([offset + c[ok], w[ok]], axis=-1) for c in (acc, brk) for ok in [np.isfinite(c)]]
        rec.log(f"{PATH_PHASE}/switching_curve/segment_{k}",
                rr.LineStrips2D(curves, colors=[(44, 160, 44), (214, 39, 40)], radii=-1.0), static=True)
        offset += seg.length
    rec.log(f"{PATH_PHASE}/planned", rr.LineStrips2D(strips, colors=[(255, 127, 14)], radii=-1.5), static=True)
    pts = rr.Points2D.columns(positions=np.stack([s, v], axis=-1))
    rec.log(f"{PATH_PHASE}/trajectory", rr.Points2D.from_fields(radii=-1.5, colors=[(31, 119, 180)]), static=True)
    rec.send_columns(f"{PATH_PHASE}/trajectory", indexes=[time_column(t)], columns=pts)
    rec.log(f"{PATH_PHASE}/state", rr.Points2D.from_fields(radii=-4.0, colors=[(255, 255, 255)]), static=True)
    rec.send_columns(f"{PATH_PHASE}/state", indexes=[time_column(t)], columns=pts)
