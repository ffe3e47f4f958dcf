"""Scene data of a run for the recording: the geoms, the body tree and the body poses at every sample.

Kinematics only: nothing here steps physics, so the poses are those of the recorded ``qpos``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..result import GeomInfo

__all__ = ["Scene", "body_poses", "geoms", "scene"]


@dataclass(frozen=True)
class Scene:
    """The bodies of a model and their world poses at every sample.

    Attributes:
        body_names: one name per body, the world first ("world" or ``body_<id>`` where a body has no name).
        body_parents: index of each body's parent in ``body_names``; -1 for the world.
        body_pos: world positions, shape ``(n_samples, n_bodies, 3)`` [m].
        body_quat: world orientations (w, x, y, z), shape ``(n_samples, n_bodies, 4)``.
        geoms: every geom of the model.
    """

    body_names: tuple[str, ...]
    body_parents: tuple[int, ...]
    body_pos: np.ndarray
    body_quat: np.ndarray
    geoms: tuple[GeomInfo, ...]


def scene(m: mujoco.MjModel, qpos: np.ndarray) -> Scene:
    """The :class:`Scene` of ``m`` along ``qpos`` (shape ``(n_samples, nq)``)."""
    # Every body, the static ones (world, frame) too, so the 3D view is complete; gantries have few.
    body_ids = list(range(m.nbody))
    names = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or ("world" if b == 0 else f"body_{b}")
                  for b in body_ids)
    parents = tuple(-1 if b == 0 else body_ids.index(int(m.body_parentid[b])) for b in body_ids)
    pos, quat = body_poses(m, qpos, body_ids)
    return Scene(names, parents, pos, quat, geoms(m))


def geoms(m: mujoco.MjModel) -> tuple[GeomInfo, ...]:
    """Every geom of ``m``: its body, name, kind, size [m], pose in the body frame and colour (material first)."""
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


def body_poses(m: mujoco.MjModel, qpos: np.ndarray, body_ids: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """World poses of the bodies at every sample: kinematics only, no physics.

    With slide joints only (a gantry), body positions are affine in qpos and orientations constant, so one
    kinematics pass per joint gives the exact map and the poses of every sample are one matrix product.

    Args:
        m: the model.
        qpos: joint positions, shape ``(n_samples, nq)``.
        body_ids: the bodies wanted.

    Returns:
        ``(pos, quat)``, shapes ``(n_samples, len(body_ids), 3)`` [m] and ``(n_samples, len(body_ids), 4)``.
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
