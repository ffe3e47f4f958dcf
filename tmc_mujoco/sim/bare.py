"""Bare stepping for the benchmark: a model stepped without the run's machinery, to time what the run adds.

Each function starts from the model's ``home`` keyframe with every axis's ctrl at its hold (what the run applies
at rest), steps in a plain Python loop and returns the process's CPU time of the loop alone [s] (the bench's clock:
on a shared machine the wall time also holds the waits for a core); nothing is recorded. MuJoCo's process-global
control callback is set for the loop and restored after it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence

import mujoco

from ..control import AxisController
from .model import AxisIdentification, start_data

__all__ = ["fresh_data", "mujoco_version", "time_bare_steps", "time_loop_control"]


def mujoco_version() -> str:
    """The version of the MuJoCo the simulation runs on."""
    return mujoco.__version__


def fresh_data(m: mujoco.MjModel, ids: Mapping[str, AxisIdentification]) -> mujoco.MjData:
    """Data at the ``home`` keyframe (if any) with every axis's ctrl at its hold, forward dynamics computed."""
    d = start_data(m, None)
    for ident in ids.values():
        d.ctrl[ident.ctrl_index] = ident.hold
    mujoco.mj_forward(m, d)
    return d


def time_bare_steps(m: mujoco.MjModel, ids: Mapping[str, AxisIdentification], n_steps: int,
                    callback: Callable | None = None) -> float:
    """CPU time [s] of ``n_steps`` single ``mj_step`` calls with constant controls.

    Args:
        m: the model.
        ids: its identified axes (their ctrl is held at the hold).
        n_steps: physics steps.
        callback: installed as MuJoCo's ``mjcb_control`` for the loop (MuJoCo calls it at every RK4 stage); None
            for none.
    """
    d = fresh_data(m, ids)
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(callback)
    step = mujoco.mj_step  # looked up once: the loop is the floor the run is compared with
    try:
        t0 = time.process_time()
        for _ in range(n_steps):
            step(m, d)
        return time.process_time() - t0
    finally:
        mujoco.set_mjcb_control(previous)


def time_loop_control(m: mujoco.MjModel, ids: Mapping[str, AxisIdentification],
                      controllers: Sequence[AxisController], n_ticks: int, n_sub: int) -> float:
    """CPU time [s] of ``n_ticks`` control ticks, the controllers called and the ctrl set from the Python loop.

    Args:
        m: the model.
        ids: its identified axes, in the order of ``controllers``.
        controllers: one per axis, targets set.
        n_ticks: control ticks.
        n_sub: single ``mj_step`` calls per tick.
    """
    d = fresh_data(m, ids)
    axes = [(ctl, ident.qpos_index, ident.dof_index, ident.ctrl_index, ident.hold)
            for ctl, ident in zip(controllers, ids.values(), strict=True)]
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(None)
    qpos, qvel, ctrl, step = d.qpos, d.qvel, d.ctrl, mujoco.mj_step
    try:
        t0 = time.process_time()
        for _ in range(n_ticks):
            for ctl, iq, iv, ic, hold in axes:
                ctrl[ic] = ctl(float(qpos[iq]), float(qvel[iv])) + hold
            for _ in range(n_sub):
                step(m, d)
        return time.process_time() - t0
    finally:
        mujoco.set_mjcb_control(previous)
