"""Fixtures shared by the viz tests: the synthetic run, camera frames, its recording (written once per session)
and that recording served by a local Rerun server."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from synthetic_run import DECIMATE, make_result

from tmc_mujoco.result import RunResult
from tmc_mujoco.viz import recording


@pytest.fixture(scope="session")
def result() -> RunResult:
    return make_result()


@pytest.fixture(scope="session")
def camera():
    times = np.array([0.0, 1.0, 2.0])
    images = np.zeros((3, 8, 12, 3), dtype=np.uint8)
    images[:, :, :, 0] = np.arange(3)[:, None, None] * 100
    return times, images


@pytest.fixture(scope="session")
def rrd(result, camera, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "run.rrd"
    assert recording.write_rrd(result, path, decimate=DECIMATE, camera_frames=camera) == path
    return path


@pytest.fixture(scope="session")
def dataset(rrd):
    server = rr.server.Server(host="127.0.0.1", datasets={"run": [rrd]})
    try:
        yield server.client().get_dataset("run")
    finally:
        server.shutdown()
