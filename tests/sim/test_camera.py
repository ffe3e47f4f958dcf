"""Offscreen camera frames (``--camera``): rendered headless with EGL, logged under world/camera at <= 30 Hz."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

_PROBE = ("import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"1\"/></worldbody>"
          "</mujoco>'); r = mujoco.Renderer(m, 8, 8); r.update_scene(mujoco.MjData(m)); r.render()")


@functools.cache
def _egl_unavailable() -> str | None:
    """Why offscreen EGL rendering does not work here (None if it does), probed once in a fresh process."""
    env = {**os.environ, "MUJOCO_GL": "egl"}
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, env=env, timeout=120)
    except subprocess.TimeoutExpired:
        return "the EGL probe timed out"
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
        return lines[-1] if lines else f"exit status {proc.returncode}"
    return None


@pytest.fixture(autouse=True)
def _needs_egl():
    reason = _egl_unavailable()
    if reason is not None:
        pytest.skip(f"offscreen EGL rendering unavailable (MUJOCO_GL=egl): {reason}")

SCRIPT = r"""
import sys
import numpy as np
from tmc_mujoco import scenario as scen
from tmc_mujoco.sim.camera import render_frames
from tmc_mujoco.resources import models_dir
from tmc_mujoco.sim.run import run

sc = scen.from_dict({"model": str(models_dir() / "cartesian3.xml"), "duration": 0.5,
                     "axes": {"x": {"reference": [[0.0, 0.2]]}}})
result = run(sc)
t, img = render_frames(result, width=64, height=48)
assert img.shape == (len(t), 48, 64, 3) and img.dtype == np.uint8, img.shape
assert np.all(np.diff(t) >= 1.0 / 30.0 - 1e-9), np.diff(t)   # <= 30 Hz
assert img.std() > 0.0, "blank frames"                        # something was drawn
assert not np.array_equal(img[0], img[-1]), "the gantry did not move in the frames"
print(len(t))
"""


def test_camera_frames_render_headless():
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout.strip()) == 15  # ticks 0, 34, ..., 476 of 0.5 s: every 34 ms, the first <= 30 Hz


def test_simulate_with_camera_writes_frames(tmp_path):
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(REPO)}
    toml = tmp_path / "short.toml"
    toml.write_text(f'model = "{REPO / "models" / "paper_axis.xml"}"\nduration = 0.3\n'
                    '[axes.x]\ninitial = [0.0, 0.0]\nreference = [[0.0, 0.1]]\n')
    rrd = tmp_path / "cam.rrd"
    proc = subprocess.run([sys.executable, "-m", "tmc_mujoco.cli", "simulate", str(toml), "--camera", "--rrd",
                           str(rrd), "--summary", str(tmp_path / "s.json")], capture_output=True, text=True,
                          env=env, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    rerun = Path(sys.executable).parent / "rerun"
    out = subprocess.run([str(rerun), "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=120)
    assert "world/camera" in out.stdout
