"""Waypoint moves: a polyline that stops at each corner, each segment the exact time-optimal line.

A sharp corner needs zero path speed (the direction changes discontinuously and no axis can change its velocity
instantly), so the minimum time through a polyline that stops at its corners is the sum of the segments' rest-to-rest
line times, and each segment is a :class:`~tmc_mujoco.core.line.LinePlan` (a line is a path of one segment).
:func:`project_polyline` measures points against the polyline.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from .line import LinePlan, plan_line


@dataclass(frozen=True)
class PathPlan:
    """Consecutive line plans, each from rest to rest.

    Attributes:
        waypoints: the corners [m], shape (n_points, n_axes) as tuples.
        segments: one :class:`LinePlan` per pair of consecutive waypoints.
        starts: start time [s] of each segment.
    """

    waypoints: tuple[tuple[float, ...], ...]
    segments: tuple[LinePlan, ...]
    starts: tuple[float, ...]

    @property
    def duration(self) -> float:
        """T [s]: the sum of the segments' minimum times."""
        return self.starts[-1] + self.segments[-1].duration

    def segment_at(self, t: float) -> int:
        """Index of the segment running at time ``t`` [s] (the last one from its start on)."""
        k = 0
        while k + 1 < len(self.segments) and t >= self.starts[k + 1]:
            k += 1
        return k

    def state_at(self, t):
        """Per-axis position [m] and velocity [m/s] at time(s) ``t`` [s]; shape ``t.shape + (n_axes, 2)``."""
        return self._per_segment(t, "state_at", (len(self.waypoints[0]), 2))

    def acceleration_at(self, t):
        """Per-axis acceleration [m/s^2] at time(s) ``t`` [s] (:meth:`LinePlan.acceleration_at` of the segment that
        runs then); shape ``t.shape + (n_axes,)``; 0 from the end on."""
        return self._per_segment(t, "acceleration_at", (len(self.waypoints[0]),))

    def _per_segment(self, t, method: str, shape: tuple[int, ...]):
        t = np.asarray(t, dtype=float)
        out = np.empty(t.shape + shape)
        out[...] = getattr(self.segments[0], method)(np.minimum(t, 0.0))
        for k, (seg, t0) in enumerate(zip(self.segments, self.starts, strict=True)):
            sel = t >= t0
            if k + 1 < len(self.segments):
                sel = sel & (t < self.starts[k + 1])
            if sel.any():
                out[sel] = getattr(seg, method)(t[sel] - t0)
        return out


def plan_path(axes: Sequence, waypoints) -> PathPlan:
    """The time-optimal polyline move through ``waypoints``, at rest at each of them.

    Args:
        axes: one :class:`~tmc_mujoco.core.axis.AxisModel` per coordinate (caps and dry friction as
            :func:`~tmc_mujoco.core.line.plan_line`).
        waypoints: at least two points [m], shape (n_points, n_axes); consecutive points must differ.

    Returns:
        A :class:`PathPlan`.

    Raises:
        InvalidParameter: fewer than two waypoints, a point with the wrong number of coordinates or not finite, or
            two consecutive points equal.
    """
    axes = tuple(axes)
    try:
        pts = tuple(tuple(float(x) for x in p) for p in waypoints)
    except (TypeError, ValueError):
        raise InvalidParameter(f"waypoints must be a sequence of points [m], got {waypoints!r}") from None
    if len(pts) < 2:
        raise InvalidParameter(f"a path needs at least two waypoints, got {len(pts)}")
    for k, p in enumerate(pts):
        if len(p) != len(axes):
            raise InvalidParameter(f"waypoints[{k}] has {len(p)} coordinates, expected one per axis ({len(axes)})")
        if not all(map(math.isfinite, p)):
            raise InvalidParameter(f"waypoints[{k}] must be finite, got {p!r}")
        if k and p == pts[k - 1]:
            raise InvalidParameter(f"waypoints[{k}] repeats waypoints[{k - 1}] = {p!r}: a segment needs two points")
    segments, starts, t = [], [], 0.0
    for p, q in zip(pts, pts[1:], strict=False):
        seg = plan_line(axes, p, q)
        segments.append(seg)
        starts.append(t)
        t += seg.duration
    return PathPlan(pts, tuple(segments), tuple(starts))


def project_polyline(points, waypoints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each point's nearest point on the polyline through ``waypoints``.

    Args:
        points: shape (M, n) [m].
        waypoints: shape (K, n) [m], K >= 2, consecutive points distinct.

    Returns:
        ``(distance, segment, s)``, each shape (M,): the distance [m] from the polyline; the index of the segment
        the point is on, at a corner (where two segments are equally near) the later one once the point has left the
        corner along it; and the arc length [m] of the nearest point on that segment from the polyline's start.
    """
    pts = np.asarray(points, dtype=float)
    w = np.asarray(waypoints, dtype=float)
    dist = np.empty((len(w) - 1, len(pts)))
    along = np.empty_like(dist)  # from each segment's start
    offsets = [0.0]
    for k, (p, q) in enumerate(zip(w, w[1:], strict=False)):
        seg = q - p
        length = math.hypot(*seg)  # not seg @ seg: a segment shorter than ~1e-154 m has a squared length of 0
        along[k] = np.clip((pts - p) @ (seg / length), 0.0, length)
        dist[k] = np.linalg.norm(pts - p - along[k][:, None] * (seg / length), axis=1)
        offsets.append(offsets[-1] + length)
    # at a corner both segments are at distance 0: the later one once the point has left the corner on it
    k = np.argmin(dist - 1e-12 * (along > 0.0), axis=0)
    cols = np.arange(len(pts))
    return dist.min(axis=0), k, np.asarray(offsets)[k] + along[k, cols]
