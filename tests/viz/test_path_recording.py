"""A path run's recording: the planned polyline, the path speed against the plan, the deviation at every physics
step, the (s, v) phase plane with both switching curves; read back through a local Rerun server."""

from __future__ import annotations

import numpy as np
import pytest
import rerun as rr
from readback import read, schema_paths

from tmc_mujoco.apps.gantry import MARGIN
from tmc_mujoco.apps.line_move import line_scenario
from tmc_mujoco.sim.run import run
from tmc_mujoco.viz import recording

WAYPOINTS = [(0.0, 0.0, 0.0), (0.2, 0.1, 0.0), (0.3, 0.2, 0.1)]


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    result = run(line_scenario(WAYPOINTS), margin=MARGIN)
    path = recording.write_rrd(result, tmp_path_factory.mktemp("path") / "path.rrd", tool_path=True)
    server = rr.server.Server(host="127.0.0.1", datasets={"path": [path]})
    try:
        yield result, server.client().get_dataset("path")
    finally:
        server.shutdown()


def _scalars(ds, entity):
    t, v = read(ds, entity, "Scalars:scalars")
    return t, np.array([x[0] for x in v])


def test_every_path_entity(served):
    _, ds = served
    paths = schema_paths(ds)
    for e in ("/world/gantry/planned_path", "/world/gantry/tool_path", "/plots/path/speed", "/plots/path/speed_planned",
              "/plots/path/deviation", "/plots/path/held_bound", "/phase/path/planned", "/phase/path/trajectory",
              "/phase/path/state", "/phase/path/switching_curve/segment_0", "/phase/path/switching_curve/segment_1"):
        assert e in paths, e


def test_deviation_every_physics_step_and_speeds(served):
    result, ds = served
    t, dev = _scalars(ds, "/plots/path/deviation")
    assert len(t) == len(result.path.step_time)
    assert dev.max() == result.path.max_deviation
    # the measured path speed is the velocity along the segment the tool is on: on the first segment, x' . d
    t, v = _scalars(ds, "/plots/path/speed")
    d = np.subtract(WAYPOINTS[1], WAYPOINTS[0]) / np.linalg.norm(np.subtract(WAYPOINTS[1], WAYPOINTS[0]))
    k = int(np.searchsorted(result.time, 0.1))
    vel = np.array([result.axes[n].velocity[k] for n in "xyz"])
    assert v[k] == pytest.approx(vel @ d, rel=1e-12)
    # the planned speed: zero at the start and at the corner, the plan's peak in between
    tp, vp = _scalars(ds, "/plots/path/speed_planned")
    seg = result.path.plan.segments[0]
    # sampled at the ticks, the peak is missed by at most the plan's largest acceleration over a sample's spacing
    # (measured 2.3 mm/s below it, 2.5e-3 of the peak, on the bundled gantry with its dry friction)
    v_peak = max(s.v_peak for s in result.path.plan.segments)
    acc = max(np.abs(s.path_at(np.linspace(0.0, s.duration, 2001))[:, 2]).max() for s in result.path.plan.segments)
    assert vp[0] == 0.0 and v_peak - acc * np.diff(tp).max() <= vp.max() <= v_peak * (1.0 + 1e-12)
    assert seg.v_peak > 0.0
