"""Offscreen camera frames of a finished run, rendered from its recorded joint positions (no physics)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import TmcError
from ..progress import bar
from ..result import RunResult


def render_frames(result: RunResult, fps: float = 30.0, width: int = 480, height: int = 360, *,
                  progress: bool = False):
    """Render the model at ``fps`` (<= 30 Hz) from ``result.qpos``; with ``progress``, a bar on standard error
    (if it is a terminal: rendering takes seconds).

    Returns ``(times (K,), images (K, height, width, 3) uint8)``. Headless machines need an offscreen GL:
    ``MUJOCO_GL=egl`` (Mesa's EGL works on CPU-only machines) must be set before mujoco is first imported; the CLI
    does that for ``--camera``.
    """
    import mujoco

    from .model import load_model

    fps = min(float(fps), 30.0)
    m = load_model(result.model_path)
    d = mujoco.MjData(m)
    step = max(1, math.ceil(1.0 / (fps * result.control_period) - 1e-9))  # at most fps
    idx = np.arange(0, len(result.time), step)
    try:
        renderer = mujoco.Renderer(m, height=height, width=width)
    except Exception as exc:  # no GL context: say what to do, in one line
        raise TmcError(f"offscreen rendering unavailable ({type(exc).__name__}: {exc}); try MUJOCO_GL=egl") from None
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(m, cam)
    cam.azimuth, cam.elevation, cam.distance = 135.0, -22.0, 1.1 * m.stat.extent
    cam.lookat[2] = m.stat.center[2] + 0.3 * m.stat.extent  # the moving carriages, not the floor
    images = np.empty((len(idx), height, width, 3), dtype=np.uint8)
    with renderer, bar(len(idx), "camera frames", enabled=progress, unit="frame") as shown:
        for j, k in enumerate(idx):
            d.qpos[:] = result.qpos[k]
            mujoco.mj_forward(m, d)
            renderer.update_scene(d, camera=cam)
            images[j] = renderer.render()
            shown.update()
    return result.time[idx], images
