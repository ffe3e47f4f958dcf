"""RunResult -> Rerun recording (.rrd) with a default blueprint. The only module that imports rerun.

Entity layout (``{axis}`` is a key of ``RunResult.axes``, ``{k}`` the move index; all on timeline ``sim_time``,
a duration in seconds):

``plots/{axis}/position | reference | velocity | control | switching_function``
    ``rr.Scalars``, one sample per (decimated) control tick, sent as columns; ``rr.SeriesLines`` style static.
    Units: [m], [m], [m/s], [ctrl units above the hold value], [m].
``phase/{axis}/state``
    ``rr.Points2D`` with one point, the current state ``(x1 [m], x2 [m/s])``, per decimated tick (columns); shown
    latest-at.
``phase/{axis}/trajectory``
    ``rr.Points2D``, the same one point per decimated tick (columns): the ``(x1, x2)`` path on ``sim_time``. The
    default blueprint gives this entity the visible time range ``(-inf, cursor]`` (:func:`trajectory_time_range`),
    so the phase view draws the path travelled so far, growing with the time cursor; storage is linear in the run.
``phase/{axis}/switching_curve/move_{k}``
    ``rr.LineStrips2D`` at ``t_start``: two strips, the branches ``v <= 0`` and ``v >= 0`` of the switching curve
    through ``(target, 0)`` of the true axis model, over the velocities the move visits (+20 % margin, always a
    little around 0), strictly inside the feasible velocity band.
``phase/{axis}/switch_point/move_{k}``, ``phase/{axis}/target/move_{k}``
    ``rr.Points2D`` at ``t_start``: the plan's switch state and ``(target, 0)``.
    Moves without a plan (infeasible start) have no curve, switch point or target entity. The move entities are
    cleared at ``t_end`` (except for the last move) so the phase view shows the current move only.
``world/gantry/{body}/{child body}/...``
    The kinematic tree of ``RunResult.body_parents`` (:func:`body_entities`): the world body (a root named
    ``world`` at the identity pose) is ``world/gantry`` itself, its children are ``world/gantry/{body}``, and each
    further body is an entity under its parent's, e.g. ``world/gantry/frame/x_carriage/y_carriage/z_carriage``.
    Each body carries an ``rr.Transform3D`` LOCAL to its parent, ``inverse(parent_world) * body_world``
    (translation [m] and quaternion, MuJoCo w-x-y-z converted to Rerun's x-y-z-w), per tick decimated to about
    100 Hz, or once as static if it never changes (a fixed frame). Composing the transforms down the entity path
    gives the body's world pose. Without ``body_parents`` every body is a root with its world pose.
``world/gantry/{...body}/{geom}``
    static ``rr.Boxes3D`` (``box``; other MuJoCo geom types as ``Ellipsoids3D``/``Cylinders3D``/``Capsules3D``)
    in the body frame, under its body's entity (:func:`geom_entities`); ``{geom}`` is the geom name, or
    ``geom_{i}`` if it has none or the name is taken by a child body or an earlier geom.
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
    ``rr.TextLog``: move start (with the analytic T*), the planned switch, and the measured arrival (first time
    after which ``|x1 - target| <= 1e-6`` m and ``|x2| <= 1e-6`` m/s hold to the end of the move).

Phase-plane entities carry a static ``Transform3D(scale=(1, -1, 1))``: Rerun's 2D views point y down, the flip makes
velocity point up on screen. The stored positions are the physical ``(x1, x2)``.
"""

from __future__ import annotations

import os
import uuid
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.error_utils import RerunWarning

from ..core import planner
from ..metrics import run_metrics
from ..result import AxisTrace, GeomInfo, Move, RunResult

TIMELINE = "sim_time"
# Body poses are sent at about this rate [Hz]: enough for smooth playback, far less data than 1 kHz.
WORLD_RATE_HZ = 100.0
# Samples per branch of a drawn switching curve.
CURVE_SAMPLES = 256

_SIGNALS = {
    # entity name: (AxisTrace attribute, series name suffix, color); a color per signal so that position and
    # reference differ in their shared panel.
    "position": ("position", "x1 [m]", (31, 119, 180)),
    "reference": ("reference", "reference [m]", (255, 127, 14)),
    "velocity": ("velocity", "x2 [m/s]", (44, 160, 44)),
    "control": ("control", "u", (214, 39, 40)),
    "switching_function": ("switching", "s [m]", (148, 103, 189)),
}
_FLIP_Y = rr.Transform3D(scale=[1.0, -1.0, 1.0])


def write_rrd(
    result: RunResult,
    path,
    *,
    decimate: int = 1,
    camera_frames: tuple[np.ndarray, np.ndarray] | None = None,
    application_id: str = "tmc_mujoco",
    recording_id: str | None = None,
    tool_path: bool = False,
    metrics: dict | None = None,
) -> Path:
    """Write ``result`` as a Rerun recording with a default blueprint; see the module docstring for the layout.

    The file appears atomically: data goes to a temporary ``*.rrd.tmp`` next to ``path`` that is renamed over
    ``path`` only once it is complete; on any error the temporary file is removed and an existing ``path`` is left
    untouched.

    Args:
        result: the finished run.
        path: output file [.rrd].
        decimate: keep every ``decimate``-th control tick in the plots and the phase plane (the last tick is
            always kept); >= 1.
        camera_frames: optional ``(times (K,) [s], images (K, H, W, 3) uint8)``.
        application_id: Rerun application id.
        recording_id: Rerun recording id; random if None.
        tool_path: also log the tool's 3D path as a line strip (``world/gantry/tool_path``).
        metrics: the run's :func:`~tmc_mujoco.metrics.run_metrics` (axis -> per-move metrics), so the events show
            the same arrivals as the table and the summary; computed with the default tolerances if None.

    Returns:
        The path written.

    Raises:
        ValueError: ``decimate`` < 1, or camera frames of the wrong shape or dtype.
    """
    decimate = int(decimate)
    if decimate < 1:
        raise ValueError(f"decimate must be >= 1, got {decimate}")
    if camera_frames is not None:
        cam_t, cam_img = (np.asarray(x) for x in camera_frames)
        if cam_img.ndim != 4 or cam_img.shape[-1] != 3 or cam_t.shape != cam_img.shape[:1]:
            raise ValueError(
                f"camera_frames must be (times (K,), images (K, H, W, 3)), got shapes {cam_t.shape} and {cam_img.shape}"
            )
        if cam_img.dtype != np.uint8:
            raise ValueError(f"camera images must be uint8 RGB, got dtype {cam_img.dtype}")
        camera_frames = (cam_t.astype(float), cam_img)

    if metrics is None:
        metrics = run_metrics(result)
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    parent.mkdir(parents=True, exist_ok=True)
    tmp = parent / f".{path.stem}.{uuid.uuid4().hex[:12]}.rrd.tmp"
    # O_EXCL: never clobber anything; mode 0o666 so the umask applies as for a normal file (mkstemp would give 0600).
    os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    rec = None
    try:
        rec = rr.RecordingStream(application_id, recording_id=recording_id)
        rec.save(tmp)
        with warnings.catch_warnings():
            # Outside strict mode Rerun turns bad input into a warning and logs a partial archetype; a recording
            # that silently lacks data is a half-written file too, so make those warnings errors.
            warnings.simplefilter("error", RerunWarning)
            _log_run(rec, result, metrics, decimate, camera_frames, tool_path)
            rec.send_blueprint(_blueprint(result, camera_frames is not None), make_active=True, make_default=True)
        # flush + disconnect close the file sink (writing the footer) before the rename; fsync makes the rename
        # durable so a crash cannot leave a renamed but empty file.
        rec.flush()
        rec.disconnect()
        rec = None
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if rec is not None:
            try:
                rec.disconnect()
            except Exception:  # noqa: BLE001 -- the original error matters, not a failure to close
                pass
        tmp.unlink(missing_ok=True)
        raise
    return path


# --- helpers ---------------------------------------------------------------------------------------------------
def decimated_indices(n: int, decimate: int) -> np.ndarray:
    """Every ``decimate``-th index of ``range(n)``, always including the last one; shape (M,)."""
    if n == 0:
        return np.zeros(0, dtype=int)
    idx = np.arange(0, n, decimate)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def move_indices(time: np.ndarray, move: Move) -> np.ndarray:
    """Indices of the ticks in ``[t_start, t_end]`` of a move."""
    return np.flatnonzero((time >= move.t_start) & (time <= move.t_end))


def curve_velocities(trace: AxisTrace, velocities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity samples [m/s] of the two branches of a drawn switching curve: ``(v <= 0, v >= 0)``.

    The range covers ``velocities`` with a 20 % margin and at least a little around 0, clipped strictly inside the
    feasible band (the curve runs off to infinity on its edges, a > 0).
    """
    v_lo = float(np.min(velocities)) if velocities.size else 0.0
    v_hi = float(np.max(velocities)) if velocities.size else 0.0
    margin = 0.2 * (v_hi - v_lo)
    around0 = max(0.2 * max(abs(v_lo), abs(v_hi)), 1e-3)
    v_lo = min(v_lo - margin, -around0)
    v_hi = max(v_hi + margin, around0)
    band_lo, band_hi = trace.model.velocity_bounds
    if np.isfinite(band_lo) and np.isfinite(band_hi):
        inset = 1e-3 * (band_hi - band_lo)
        v_lo = max(v_lo, band_lo + inset)
        v_hi = min(v_hi, band_hi - inset)
    return np.linspace(v_lo, 0.0, CURVE_SAMPLES), np.linspace(0.0, v_hi, CURVE_SAMPLES)


def switching_curve(trace: AxisTrace, target: float, v: np.ndarray) -> np.ndarray:
    """Points ``(x1 [m], x2 [m/s])`` of the switching curve through ``(target, 0)`` at velocities ``v``; (M, 2)."""
    m = trace.model
    x1 = target + planner.curve_position(m.a, m.acc_pos, m.acc_neg, v)
    return np.stack([x1, v], axis=-1)


def _entity(*parts: str) -> str:
    return "/".join(rr.escape_entity_path_part(p) if i else p for i, p in enumerate(parts))


def _time_col(t) -> rr.TimeColumn:
    return rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))


# --- logging ---------------------------------------------------------------------------------------------------
def _log_run(rec: rr.RecordingStream, result: RunResult, metrics: dict, decimate: int, camera_frames,
             tool_path=False) -> None:
    rec.send_recording_name(result.scenario or "tmc_mujoco run")
    rec.send_property(
        "run",
        rr.AnyValues(
            scenario=result.scenario,
            model_path=result.model_path,
            controller=result.controller,
            timestep=result.timestep,
            control_period=result.control_period,
            duration=result.duration,
        ),
    )
    time = np.asarray(result.time, dtype=float)
    idx = decimated_indices(time.size, decimate)
    for name, trace in result.axes.items():
        _log_plots(rec, name, trace, time, idx)
        _log_phase(rec, name, trace, time, idx)
        _log_events(rec, name, trace, metrics[name])
    _log_world(rec, result, tool_path)
    if camera_frames is not None:
        _log_camera(rec, *camera_frames)


def _log_plots(rec, name: str, trace: AxisTrace, time: np.ndarray, idx: np.ndarray) -> None:
    for signal, (attr, label, color) in _SIGNALS.items():
        entity = _entity("plots", name, signal)
        rec.log(entity, rr.SeriesLines(names=f"{name}: {label}", colors=[color]), static=True)
        values = np.asarray(getattr(trace, attr), dtype=float)[idx]
        rec.send_columns(entity, indexes=[_time_col(time[idx])], columns=rr.Scalars.columns(scalars=values))


def _log_phase(rec, name: str, trace: AxisTrace, time: np.ndarray, idx: np.ndarray) -> None:
    root = _entity("phase", name)
    for child in ("state", "trajectory", "switching_curve", "switch_point", "target"):
        rec.log(f"{root}/{child}", _FLIP_Y, static=True)
    x1 = np.asarray(trace.position, dtype=float)
    x2 = np.asarray(trace.velocity, dtype=float)
    rec.log(f"{root}/state", rr.Points2D.from_fields(radii=-4.0, colors=[(255, 255, 255)]), static=True)
    rec.send_columns(
        f"{root}/state",
        indexes=[_time_col(time[idx])],
        columns=rr.Points2D.columns(positions=np.stack([x1[idx], x2[idx]], axis=-1)),
    )
    rec.log(f"{root}/trajectory", rr.Points2D.from_fields(radii=-1.5, colors=[(31, 119, 180)]), static=True)
    rec.send_columns(
        f"{root}/trajectory",
        indexes=[_time_col(time[idx])],
        columns=rr.Points2D.columns(positions=np.stack([x1[idx], x2[idx]], axis=-1)),
    )
    for k, move in enumerate(trace.moves):
        mi = move_indices(time, move)
        if mi.size == 0:
            continue
        rec.set_time(TIMELINE, duration=move.t_start)
        if move.plan is None:
            continue
        move_name = f"move_{move.index}"
        neg, pos = curve_velocities(trace, x2[mi])
        rec.log(
            f"{root}/switching_curve/{move_name}",
            rr.LineStrips2D(
                [switching_curve(trace, move.target, neg), switching_curve(trace, move.target, pos)],
                colors=[(148, 103, 189)],
                radii=-1.0,
            ),
        )
        rec.log(
            f"{root}/switch_point/{move_name}",
            rr.Points2D([move.plan.switch_state], colors=[(214, 39, 40)], radii=-5.0),
        )
        rec.log(f"{root}/target/{move_name}", rr.Points2D([(move.target, 0.0)], colors=[(255, 127, 14)], radii=-5.0))
        if k + 1 < len(trace.moves):
            # Clear at the end so old curves do not pile up in the view; the data stays in the store at t_start.
            rec.set_time(TIMELINE, duration=move.t_end)
            for child in ("switching_curve", "switch_point", "target"):
                rec.log(f"{root}/{child}/{move_name}", rr.Clear(recursive=False))
    rec.reset_time()


def _log_events(rec, name: str, trace: AxisTrace, move_metrics: list) -> None:
    entity = _entity("events", name)
    for move in trace.moves:
        plan = move.plan
        tag = f"{name} move {move.index}"
        x0 = f"({move.x0[0]:.6g} m, {move.x0[1]:.6g} m/s)"
        rec.set_time(TIMELINE, duration=move.t_start)
        if plan is None:
            rec.log(entity, rr.TextLog(f"{tag} start: x0 = {x0}, target {move.target:.6g} m, infeasible", level="WARN"))
        else:
            rec.log(
                entity,
                rr.TextLog(
                    f"{tag} start at t = {move.t_start:.6f} s: x0 = {x0}, target {move.target:.6g} m, "
                    f"T* = {plan.duration:.9f} s (planned arrival t = {move.t_start + plan.duration:.6f} s)",
                    level="INFO",
                ),
            )
            if 0.0 < plan.switch_time < plan.duration:
                t_sw = move.t_start + plan.switch_time
                sx, sv = plan.switch_state
                rec.set_time(TIMELINE, duration=t_sw)
                rec.log(
                    entity,
                    rr.TextLog(
                        f"{tag} switch (plan) at t = {t_sw:.6f} s: state ({sx:.6g} m, {sv:.6g} m/s), "
                        f"u {plan.controls[0]:.6g} -> {plan.controls[1]:.6g}",
                        level="INFO",
                    ),
                )
        rel = move_metrics[move.index].arrival_time
        t_arr = None if rel is None else move.t_start + rel
        if t_arr is None:
            rec.set_time(TIMELINE, duration=move.t_end)
            rec.log(entity, rr.TextLog(f"{tag}: not arrived by t = {move.t_end:.6f} s", level="WARN"))
        else:
            rec.set_time(TIMELINE, duration=t_arr)
            took = t_arr - move.t_start
            extra = (
                "" if plan is None else f", T* = {plan.duration:.9f} s, measured - T* = {took - plan.duration:+.3e} s"
            )
            rec.log(entity, rr.TextLog(f"{tag} arrived at t = {t_arr:.6f} s (after {took:.6f} s{extra})"))
    rec.reset_time()


def _quat_xyzw(wxyz) -> np.ndarray:
    q = np.asarray(wxyz, dtype=float)
    return q[..., [1, 2, 3, 0]]


def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p q`` of w-x-y-z quaternions, broadcast over leading axes; (..., 4)."""
    pw, px, py, pz = np.moveaxis(np.asarray(p, dtype=float), -1, 0)
    qw, qx, qy, qz = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by unit w-x-y-z quaternions ``q`` (..., 4): ``q v q*``; (..., 3)."""
    q = np.asarray(q, dtype=float)
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def local_poses(
    parent_pos: np.ndarray, parent_quat: np.ndarray, pos: np.ndarray, quat: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pose of a child in its parent's frame from both world poses: ``inverse(parent_world) * child_world``.

    Args:
        parent_pos, pos: world positions [m], (..., 3).
        parent_quat, quat: world orientations, w-x-y-z, (..., 4); normalized here.

    Returns:
        ``(translation [m] (..., 3), quaternion w-x-y-z (..., 4))`` with ``child_world = parent_world * local``.
    """
    qp = np.asarray(parent_quat, dtype=float)
    qp = qp / np.linalg.norm(qp, axis=-1, keepdims=True)
    qc = np.asarray(quat, dtype=float)
    qc = qc / np.linalg.norm(qc, axis=-1, keepdims=True)
    inv = qp * np.array([1.0, -1.0, -1.0, -1.0])
    trans = quat_rotate(inv, np.asarray(pos, dtype=float) - np.asarray(parent_pos, dtype=float))
    return trans, quat_mul(inv, qc)


def _validate_geom(g: GeomInfo) -> None:
    for field, n in (("size", 3), ("pos", 3), ("quat", 4), ("rgba", 4)):
        value = np.asarray(getattr(g, field), dtype=float)
        if value.shape != (n,) or not np.all(np.isfinite(value)):
            raise ValueError(
                f"geom {g.name!r} of body {g.body!r}: {field} must be {n} finite numbers, got {getattr(g, field)!r}"
            )


def _geom_archetype(g: GeomInfo):
    """A Rerun archetype for one MuJoCo geom in its body frame (MuJoCo ``size`` semantics per type)."""
    _validate_geom(g)
    color = [tuple(g.rgba)]
    quat = [rr.Quaternion(xyzw=_quat_xyzw(g.quat))]
    sx, sy, sz = (float(s) for s in g.size)
    if g.kind in ("sphere", "ellipsoid"):
        half = (sx, sx, sx) if g.kind == "sphere" else (sx, sy, sz)
        return rr.Ellipsoids3D(half_sizes=[half], centers=[g.pos], quaternions=quat, colors=color, fill_mode="solid")
    if g.kind == "cylinder":  # size = (radius, half length); both MuJoCo and Rerun put the axis on local z
        return rr.Cylinders3D(
            lengths=[2 * sy], radii=[sx], centers=[g.pos], quaternions=quat, colors=color, fill_mode="solid"
        )
    if g.kind == "capsule":
        return rr.Capsules3D(lengths=[2 * sy], radii=[sx], translations=[g.pos], quaternions=quat, colors=color)
    # box, and a box-like fallback for anything else (plane: half extents in x, y)
    if g.kind == "plane":
        sz = 1e-3
    return rr.Boxes3D(half_sizes=[(sx, sy, sz)], centers=[g.pos], quaternions=quat, colors=color, fill_mode="solid")


WORLD_ROOT = "world/gantry"
# Children of ``world/gantry`` that the recording itself uses (world coordinates); a root body of that name is
# renamed ``{name}_body``.
_RESERVED = ("target", "tool_path")


def body_parents(result: RunResult) -> tuple[int, ...]:
    """``result.body_parents``, checked to be a tree (indices into ``body_names``, -1 for a root); all roots if empty.

    Raises:
        ValueError: wrong length, an index out of range, or a cycle.
    """
    n = len(result.body_names)
    parents = tuple(int(p) for p in result.body_parents) if len(result.body_parents) else (-1,) * n
    if len(parents) != n:
        raise ValueError(f"body_parents has {len(parents)} entries for {n} bodies ({', '.join(result.body_names)})")
    for b, p in enumerate(parents):
        if not -1 <= p < n or p == b:
            raise ValueError(f"body {result.body_names[b]!r}: parent index {p} is not -1 or another body in 0..{n - 1}")
    for b in range(n):
        seen, p = {b}, parents[b]
        while p >= 0:
            if p in seen:
                raise ValueError(f"body_parents has a cycle through body {result.body_names[b]!r}")
            seen.add(p)
            p = parents[p]
    return parents


def _is_world_body(result: RunResult, b: int, parents: Sequence[int]) -> bool:
    """The MuJoCo world body: a root named ``world`` that stays at the identity pose; it *is* ``world/gantry``."""
    if parents[b] != -1 or result.body_names[b] != "world":
        return False
    pos = np.asarray(result.body_pos, dtype=float)
    quat = np.asarray(result.body_quat, dtype=float)
    if pos.ndim != 3 or pos.shape[1] <= b:
        return True  # no poses at all: nothing would be logged for it anyway
    return bool(np.all(pos[:, b] == 0.0) and np.all(quat[:, b] == (1.0, 0.0, 0.0, 0.0)))


def body_entities(result: RunResult) -> tuple[str, ...]:
    """Entity path of each body of ``result.body_names``: the kinematic tree under ``world/gantry``.

    The world body (a root named ``world`` at the identity pose) is ``world/gantry`` itself; every other body is
    ``{parent's entity}/{name}`` (roots directly under ``world/gantry``).
    """
    parents = body_parents(result)
    out: list[str | None] = [None] * len(parents)

    def path(b: int) -> str:
        if out[b] is None:
            if _is_world_body(result, b, parents):
                out[b] = WORLD_ROOT
            else:
                name = result.body_names[b]
                if parents[b] == -1:
                    base = WORLD_ROOT
                    name = f"{name}_body" if name in _RESERVED else name
                else:
                    base = path(parents[b])
                out[b] = _entity(base, name)
        return out[b]

    return tuple(path(b) for b in range(len(parents)))


def geom_entities(result: RunResult) -> tuple[str, ...]:
    """Entity path of each geom of ``result.geoms``: ``{body entity}/{geom name}`` (``geom_{i}`` if unnamed).

    A geom whose name equals a child entity of its body (a child body, ``target``/``tool_path`` at the root, or
    an earlier geom) is ``geom_{i}`` instead, so that no geom inherits another body's transform. A geom of a body
    not in ``body_names`` goes to ``world/gantry/{body}`` (``world/gantry`` for ``world``), without a transform.
    """
    bodies = dict(zip(result.body_names, body_entities(result), strict=True))
    taken = set(bodies.values()) | {f"{WORLD_ROOT}/{r}" for r in _RESERVED}
    out = []
    for i, g in enumerate(result.geoms):
        base = bodies.get(g.body) or (WORLD_ROOT if g.body == "world" else _entity(WORLD_ROOT, g.body))
        path = _entity(base, g.name) if g.name else None
        if path is None or path in taken:
            path = _entity(base, f"geom_{i}")
        taken.add(path)
        out.append(path)
    return tuple(out)


def _log_world(rec, result: RunResult, tool_path: bool = False) -> None:
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for entity, g in zip(geom_entities(result), result.geoms, strict=True):
        rec.log(entity, _geom_archetype(g), static=True)

    time = np.asarray(result.time, dtype=float)
    pos = np.asarray(result.body_pos, dtype=float)
    quat = np.asarray(result.body_quat, dtype=float)
    names = tuple(result.body_names)
    if not names or time.size == 0 or pos.ndim != 3 or pos.shape[0] != time.size or pos.shape[1] != len(names):
        return
    parents = body_parents(result)
    entities = body_entities(result)
    stride = max(1, round(1.0 / (WORLD_RATE_HZ * result.control_period))) if result.control_period > 0 else 1
    idx = decimated_indices(time.size, stride)
    for b, entity in enumerate(entities):
        if entity == WORLD_ROOT:
            continue  # the world body: identity
        p = parents[b]
        if p == -1:
            trans, rot = pos[idx, b], quat[idx, b] / np.linalg.norm(quat[idx, b], axis=-1, keepdims=True)
        else:
            trans, rot = local_poses(pos[idx, p], quat[idx, p], pos[idx, b], quat[idx, b])
        if np.all(trans == trans[:1]) and np.all(rot == rot[:1]):
            # Fixed in its parent (the frame, a tool flange): one static transform instead of a column.
            rec.log(
                entity,
                rr.Transform3D(translation=trans[0], quaternion=rr.Quaternion(xyzw=_quat_xyzw(rot[0]))),
                static=True,
            )
        else:
            rec.send_columns(
                entity,
                indexes=[_time_col(time[idx])],
                columns=rr.Transform3D.columns(translation=trans, quaternion=_quat_xyzw(rot)),
            )
    _log_target(rec, result, time, pos, names)
    if tool_path:
        strip = pos[idx, _tool_index(names)]
        rec.log("world/gantry/tool_path", rr.LineStrips3D([strip], colors=[(255, 215, 0)], radii=-1.5), static=True)


def _tool_index(names: Sequence[str]) -> int:
    """The tool body: the first whose name contains ``tool``, else the last body."""
    return next((b for b, n in enumerate(names) if "tool" in n.lower()), len(names) - 1)


def _log_target(rec, result: RunResult, time: np.ndarray, pos: np.ndarray, names: Sequence[str]) -> None:
    named = [(i, result.axes[c]) for i, c in enumerate("xyz") if c in result.axes]
    if not named or time.size == 0:
        return
    tool = _tool_index(names)
    target = np.repeat(pos[:1, tool], time.size, axis=0)
    changed = np.zeros(time.size, dtype=bool)
    changed[0] = True
    for i, trace in named:
        ref = np.asarray(trace.reference, dtype=float)
        target[:, i] += ref - float(trace.position[0])
        changed[1:] |= ref[1:] != ref[:-1]
    idx = np.flatnonzero(changed)
    rec.log("world/gantry/target", rr.Points3D.from_fields(colors=[(255, 127, 14)], radii=-6.0), static=True)
    rec.send_columns(
        "world/gantry/target", indexes=[_time_col(time[idx])], columns=rr.Points3D.columns(positions=target[idx])
    )


def _log_camera(rec, times: np.ndarray, images: np.ndarray) -> None:
    for t, img in zip(times, images, strict=True):
        rec.set_time(TIMELINE, duration=float(t))
        rec.log("world/camera", rr.Image(img))
    rec.reset_time()


# --- blueprint -------------------------------------------------------------------------------------------------
def trajectory_time_range() -> rrb.VisibleTimeRanges:
    """Visible time range of ``phase/{axis}/trajectory`` in the default blueprint: ``(-inf, cursor]`` on sim_time."""
    return rrb.VisibleTimeRanges(
        timeline=TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(seconds=0.0),
    )


def _blueprint(result: RunResult, with_camera: bool) -> rrb.Blueprint:
    rows = []
    for name in result.axes:
        plots = _entity("plots", name)
        series = rrb.Vertical(
            rrb.TimeSeriesView(
                origin=plots, contents=["$origin/position", "$origin/reference"], name=f"{name}: position [m]"
            ),
            rrb.TimeSeriesView(origin=plots, contents=["$origin/velocity"], name=f"{name}: velocity [m/s]"),
            rrb.TimeSeriesView(origin=plots, contents=["$origin/control"], name=f"{name}: control u"),
            rrb.TimeSeriesView(origin=plots, contents=["$origin/switching_function"], name=f"{name}: s [m]"),
        )
        phase_root = _entity("phase", name)
        phase = rrb.Spatial2DView(
            origin=phase_root,
            name=f"{name}: phase plane (x1 [m], x2 [m/s])",
            # The trajectory shows every point from the start of the run up to the time cursor; everything else
            # (state, curves, points) stays latest-at.
            overrides={f"/{phase_root}/trajectory": trajectory_time_range()},
        )
        rows.append(rrb.Horizontal(series, phase, column_shares=[3, 2]))
    left = [rrb.Spatial3DView(origin="world", contents=["+ $origin/**", "- /world/camera"], name="gantry")]
    if with_camera:
        left.append(rrb.Spatial2DView(origin="world/camera", name="camera"))
    left.append(rrb.TextLogView(origin="events", name="events"))
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(*left), rrb.Vertical(*rows), column_shares=[2, 3]),
        collapse_panels=True,
    )
