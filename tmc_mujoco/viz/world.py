"""The ``world/...`` entities: the gantry's bodies and geoms, the Cartesian target, the tool path, the camera.

Layout and conventions: :mod:`tmc_mujoco.viz.entities`. Poses come from ``RunResult.body_pos``/``body_quat`` as
recorded; nothing here re-runs the model.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from ..result import GeomInfo, RunResult
from .entities import TIMELINE, decimated_indices, entity, time_column
from .tree import body_parents, is_world_body, local_poses, quat_xyzw, tool_index

WORLD_ROOT = "world/gantry"
# Body poses are sent at about this rate [Hz]: enough for smooth playback, far less data than 1 kHz.
WORLD_RATE_HZ = 100.0
# Children of ``world/gantry`` that the recording itself uses (world coordinates); a root body of that name is
# renamed ``{name}_body``.
_RESERVED = ("target", "tool_path")


def body_entities(result: RunResult) -> tuple[str, ...]:
    """Entity path of each body of ``result.body_names``: the kinematic tree under ``world/gantry``.

    The world body (a root named ``world`` at the identity pose) is ``world/gantry`` itself; every other body is
    ``{parent's entity}/{name}`` (roots directly under ``world/gantry``).

    Raises:
        ValueError: ``result.body_parents`` is not a tree (see :func:`~tmc_mujoco.viz.tree.body_parents`).
    """
    parents = body_parents(result)
    out: list[str | None] = [None] * len(parents)

    def path(b: int) -> str:
        if out[b] is None:
            if is_world_body(result, b, parents):
                out[b] = WORLD_ROOT
            else:
                name = result.body_names[b]
                if parents[b] == -1:
                    base = WORLD_ROOT
                    name = f"{name}_body" if name in _RESERVED else name
                else:
                    base = path(parents[b])
                out[b] = entity(base, name)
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
        base = bodies.get(g.body) or (WORLD_ROOT if g.body == "world" else entity(WORLD_ROOT, g.body))
        path = entity(base, g.name) if g.name else None
        if path is None or path in taken:
            path = entity(base, f"geom_{i}")
        taken.add(path)
        out.append(path)
    return tuple(out)


def _validate_geom(g: GeomInfo) -> None:
    for field, n in (("size", 3), ("pos", 3), ("quat", 4), ("rgba", 4)):
        value = np.asarray(getattr(g, field), dtype=float)
        if value.shape != (n,) or not np.all(np.isfinite(value)):
            raise ValueError(
                f"geom {g.name!r} of body {g.body!r}: {field} must be {n} finite numbers, got {getattr(g, field)!r}"
            )


def geom_archetype(g: GeomInfo):
    """A Rerun archetype for one MuJoCo geom in its body frame (MuJoCo ``size`` semantics per type).

    Raises:
        ValueError: a size, pose or color that is not the right number of finite values.
    """
    _validate_geom(g)
    color = [tuple(g.rgba)]
    quat = [rr.Quaternion(xyzw=quat_xyzw(g.quat))]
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


def log_world(rec: rr.RecordingStream, result: RunResult, tool_path: bool = False) -> None:
    """``world/...``: static geoms, each body's transform local to its parent, the target, and the tool path.

    Body poses are skipped (geoms still logged) when ``result`` has no bodies, no ticks, or poses whose shape is
    not ``(len(time), len(body_names), 3)``.

    Raises:
        ValueError: a bad geom, or ``body_parents`` not a tree.
    """
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for path, g in zip(geom_entities(result), result.geoms, strict=True):
        rec.log(path, geom_archetype(g), static=True)

    time = np.asarray(result.time, dtype=float)
    pos = np.asarray(result.body_pos, dtype=float)
    quat = np.asarray(result.body_quat, dtype=float)
    names = tuple(result.body_names)
    if not names or time.size == 0 or pos.ndim != 3 or pos.shape[0] != time.size or pos.shape[1] != len(names):
        return
    parents = body_parents(result)
    stride = max(1, round(1.0 / (WORLD_RATE_HZ * result.control_period))) if result.control_period > 0 else 1
    idx = decimated_indices(time.size, stride)
    for b, path in enumerate(body_entities(result)):
        if path == WORLD_ROOT:
            continue  # the world body: identity
        p = parents[b]
        if p == -1:
            trans, rot = pos[idx, b], quat[idx, b] / np.linalg.norm(quat[idx, b], axis=-1, keepdims=True)
        else:
            trans, rot = local_poses(pos[idx, p], quat[idx, p], pos[idx, b], quat[idx, b])
        if np.all(trans == trans[:1]) and np.all(rot == rot[:1]):
            # Fixed in its parent (the frame, a tool flange): one static transform instead of a column.
            rec.log(
                path,
                rr.Transform3D(translation=trans[0], quaternion=rr.Quaternion(xyzw=quat_xyzw(rot[0]))),
                static=True,
            )
        else:
            rec.send_columns(
                path,
                indexes=[time_column(time[idx])],
                columns=rr.Transform3D.columns(translation=trans, quaternion=quat_xyzw(rot)),
            )
    _log_target(rec, result, time, pos, names)
    if tool_path:
        strip = pos[idx, tool_index(names)]
        rec.log(f"{WORLD_ROOT}/tool_path", rr.LineStrips3D([strip], colors=[(255, 215, 0)], radii=-1.5), static=True)


def _log_target(rec, result: RunResult, time: np.ndarray, pos: np.ndarray, names: Sequence[str]) -> None:
    """``world/gantry/target`` at every tick where a named axis's reference changes (and at the first tick)."""
    named = [(i, result.axes[c]) for i, c in enumerate("xyz") if c in result.axes]
    if not named or time.size == 0:
        return
    tool = tool_index(names)
    target = np.repeat(pos[:1, tool], time.size, axis=0)
    changed = np.zeros(time.size, dtype=bool)
    changed[0] = True
    for i, trace in named:
        ref = np.asarray(trace.reference, dtype=float)
        target[:, i] += ref - float(trace.position[0])
        changed[1:] |= ref[1:] != ref[:-1]
    idx = np.flatnonzero(changed)
    path = f"{WORLD_ROOT}/target"
    rec.log(path, rr.Points3D.from_fields(colors=[(255, 127, 14)], radii=-6.0), static=True)
    rec.send_columns(path, indexes=[time_column(time[idx])], columns=rr.Points3D.columns(positions=target[idx]))


def log_camera(rec: rr.RecordingStream, times: np.ndarray, images: np.ndarray) -> None:
    """``world/camera``: image ``images[k]`` (H, W, 3) uint8 at ``times[k]`` [s]."""
    for t, img in zip(times, images, strict=True):
        rec.set_time(TIMELINE, duration=float(t))
        rec.log("world/camera", rr.Image(img))
    rec.reset_time()
