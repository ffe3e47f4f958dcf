"""Axis identification for a user's own MuJoCo loop: a compiled model or an MJCF file in, the axes out."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from os import PathLike

import mujoco

from .model import AxisIdentification, load_model
from .model import identify_axes as _identify_axes


def identify_axes(model: mujoco.MjModel | str | PathLike, joints: Mapping[str, str] | Sequence[str],
                  keyframe: str | None = None) -> dict[str, AxisIdentification]:
    """The decoupled prismatic axes of a MuJoCo model, each with its :class:`~tmc_mujoco.core.axis.AxisModel`.

    Args:
        model: a compiled ``mujoco.MjModel``, or the path of an MJCF file.
        joints: axis name -> slide joint name; a sequence of joint names names each axis after its joint.
        keyframe: where the mass matrix and the gravity hold are evaluated (None: ``home`` if the model has it,
            else ``qpos0``).

    Returns:
        Axis name -> :class:`~tmc_mujoco.sim.model.AxisIdentification`, in the order given: ``.model`` is the
        ``AxisModel`` (u in ctrl units above ``.hold``: write ``data.ctrl[.ctrl_index] = u + .hold``), with
        ``.qpos_index``, ``.dof_index``, ``.mass`` [kg], ``.damping`` [N*s/m], ``.gear`` [N/ctrl], ``.frictionloss``
        [N] and ``.joint_range`` [m].

    Raises:
        ModelError: the file does not load, or a joint the axis equations cannot describe; one line naming the
            joint and what was refused (``joint 'q' not found; joints: x, y, z``).
    """
    if not isinstance(model, mujoco.MjModel):
        model = load_model(model)
    return _identify_axes(model, joints, keyframe)
