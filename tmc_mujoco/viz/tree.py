"""The kinematic tree of a run: parent indices checked, the world body told apart, poses made local to the parent.

Plain numpy on :class:`~tmc_mujoco.result.RunResult` fields; quaternions are MuJoCo's w-x-y-z throughout (the
conversion to Rerun's x-y-z-w is :func:`quat_xyzw`, applied only where an archetype is built).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..result import RunResult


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


def is_world_body(result: RunResult, b: int, parents: Sequence[int]) -> bool:
    """Whether body ``b`` is MuJoCo's world body: a root named ``world`` that stays at the identity pose."""
    if parents[b] != -1 or result.body_names[b] != "world":
        return False
    pos = np.asarray(result.body_pos, dtype=float)
    quat = np.asarray(result.body_quat, dtype=float)
    if pos.ndim != 3 or pos.shape[1] <= b:
        return True  # no poses at all: nothing would be logged for it anyway
    return bool(np.all(pos[:, b] == 0.0) and np.all(quat[:, b] == (1.0, 0.0, 0.0, 0.0)))


def tool_index(names: Sequence[str]) -> int:
    """The tool body: the first whose name contains ``tool``, else the last body."""
    return next((b for b, n in enumerate(names) if "tool" in n.lower()), len(names) - 1)


def quat_xyzw(wxyz) -> np.ndarray:
    """MuJoCo's w-x-y-z quaternions (..., 4) in Rerun's (and scipy's) x-y-z-w order; (..., 4)."""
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
