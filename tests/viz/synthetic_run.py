"""The synthetic run the viz tests record: two axes (x, z) that follow their exact plans, a tilted fixed frame,
a rotated tool, and geoms on three bodies."""

from __future__ import annotations

import numpy as np

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.result import AxisTrace, GeomInfo, Move, RunResult

DT = 1e-3  # control period [s]
T_END = 2.0  # run length [s]
DECIMATE = 3
# MuJoCo w-x-y-z: 90 deg about z, to check the conversion to Rerun's x-y-z-w.
QUAT_Z90 = (np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4))
# A fixed frame tilted 30 deg about x (w-x-y-z), so that local poses need the rotation, not just a subtraction.
QUAT_X30 = (np.cos(np.pi / 12), np.sin(np.pi / 12), 0.0, 0.0)
FRAME_POS = np.array([0.0, 0.0, 0.2])
HOME = np.array([0.1, 0.0, 0.5])  # tool position [m] at zero joint positions
# Bodies: world (root) -> frame (fixed) -> x_carriage -> z_tool; entity paths follow the tree.
BODIES = ("world", "frame", "x_carriage", "z_tool")
PARENTS = (-1, 0, 1, 2)
ENTITIES = (
    "/world/gantry",
    "/world/gantry/frame",
    "/world/gantry/frame/x_carriage",
    "/world/gantry/frame/x_carriage/z_tool",
)


def _trace(name: str, model: AxisModel, targets: list[float], time: np.ndarray) -> AxisTrace:
    """Signals of an axis that follows the exact plans, move by move, switching targets at equal intervals."""
    n = time.size
    pos, vel, ctrl, ref = (np.zeros(n) for _ in range(4))
    bounds = np.linspace(0.0, T_END, len(targets) + 1)
    moves, x0 = [], (0.0, 0.0)
    for k, target in enumerate(targets):
        t0, t1 = bounds[k], bounds[k + 1]
        plan = model.plan(x0, target)
        # Later moves overwrite the tick at t0: the new set-point is commanded from that tick on.
        sel = (time >= t0 - 1e-12) & (time <= t1 + 1e-12)
        state = plan.state_at(time[sel] - t0)
        pos[sel], vel[sel] = state[:, 0], state[:, 1]
        ctrl[sel] = plan.control_at(time[sel] - t0)
        ref[sel] = target
        moves.append(Move(k, float(t0), float(t1), x0, target, plan))
        x0 = tuple(float(x) for x in plan.state_at(t1 - t0))
    s = model.switching_function(pos, vel, ref)
    return AxisTrace(name, f"{name}_slide", model, 0.0, pos, vel, ctrl, np.zeros(n), ref, s, tuple(moves))


def make_result() -> RunResult:
    time = np.round(np.arange(0.0, T_END + DT / 2, DT), 12)
    axes = {
        "x": _trace("x", AxisModel(-2.0, 0.1, 40.0), [0.3, -0.1], time),
        "z": _trace("z", AxisModel(-1.5, 0.3, 20.0, -10.0), [0.2, 0.05], time),
    }
    n = time.size
    x, z = axes["x"].position, axes["z"].position
    body_pos = np.zeros((n, 4, 3))
    body_pos[:, 1] = FRAME_POS
    body_pos[:, 2] = np.stack([x, np.zeros(n), np.full(n, 0.5)], axis=-1)
    body_pos[:, 3] = HOME + np.stack([x, np.zeros(n), z], axis=-1)
    body_quat = np.zeros((n, 4, 4))
    body_quat[:, 0] = body_quat[:, 2] = (1.0, 0.0, 0.0, 0.0)
    body_quat[:, 1] = QUAT_X30
    body_quat[:, 3] = QUAT_Z90
    geoms = (
        GeomInfo("world", "base", "box", (1.0, 0.1, 0.02), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.5, 0.5, 0.5, 1.0)),
        GeomInfo(
            "x_carriage", "x_box", "box", (0.1, 0.2, 0.05), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.2, 0.4, 0.8, 1.0)
        ),
        GeomInfo("z_tool", "", "box", (0.02, 0.02, 0.1), (0.0, 0.0, -0.1), QUAT_Z90, (0.8, 0.3, 0.2, 1.0)),
    )
    return RunResult(
        scenario="synthetic",
        model_path="none.xml",
        controller="exact",
        timestep=DT,
        control_period=DT,
        duration=T_END,
        time=time,
        qpos=np.stack([x, z], axis=-1),
        qvel=np.stack([axes["x"].velocity, axes["z"].velocity], axis=-1),
        ctrl=np.stack([axes["x"].control, axes["z"].control], axis=-1),
        axes=axes,
        body_names=BODIES,
        body_parents=PARENTS,
        body_pos=body_pos,
        body_quat=body_quat,
        geoms=geoms,
    )
