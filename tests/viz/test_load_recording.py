"""The load panel of a recording: the disturbance the run applied beside the load the controller planned with, read
back exactly; absent where there is no load to show."""

from __future__ import annotations

import dataclasses

import numpy as np
import rerun as rr
from readback import read, schema_paths, view_names
from synthetic_run import make_result

from tmc_mujoco.viz import entities, recording


def _loaded(result):
    """The synthetic run with a load on x from 0.5 s (a step, then a second level) and an estimate that follows it
    one tick late, and an estimate without a load on z (a controller that took a model error for one)."""
    n = result.time.size
    applied = np.where(result.time >= 0.5, 3.0, 0.0) + np.where(result.time >= 1.2, -1.25, 0.0)
    x = dataclasses.replace(result.axes["x"], disturbance=applied, load_estimate=np.concatenate(([0.0], applied[:-1])))
    z = dataclasses.replace(result.axes["z"], load_estimate=np.linspace(0.0, 0.5, n))
    return dataclasses.replace(result, axes={"x": x, "z": z})


def test_the_load_applied_and_estimated_are_recorded_beside_each_other(tmp_path):
    result = _loaded(make_result())
    path = recording.write_rrd(result, tmp_path / "loads.rrd")
    server = rr.server.Server(host="127.0.0.1", datasets={"run": [path]})
    try:
        dataset = server.client().get_dataset("run")
        paths = schema_paths(dataset)
        assert {"/plots/x/load/applied", "/plots/x/load/estimated", "/plots/z/load/applied",
                "/plots/z/load/estimated"} <= paths
        for axis, trace in result.axes.items():
            for signal, series in (("applied", trace.disturbance), ("estimated", trace.load_estimate)):
                t, values = read(dataset, f"/plots/{axis}/load/{signal}", "Scalars:scalars")
                np.testing.assert_allclose(t, result.time, rtol=0, atol=1e-9)
                np.testing.assert_array_equal(np.array([v[0] for v in values], dtype=float), series)
    finally:
        server.shutdown()
    names = view_names(result)
    assert names.count("x: load [u]: applied, estimated") == names.count("z: load [u]: applied, estimated") == 1
    assert not [n for n in view_names(make_result()) if "load" in n]


def test_no_load_panel_without_a_load(result, dataset):
    """The synthetic run carries no disturbance and no estimate: its recording (the session's) has no load entity,
    and an estimate that stays 0 shows nothing either."""
    assert not any("/load/" in p for p in schema_paths(dataset))
    trace = result.axes["x"]
    assert not entities.shows_load(dataclasses.replace(trace, load_estimate=np.zeros(result.time.size)))
    assert entities.shows_load(dataclasses.replace(trace, disturbance=np.where(result.time > 1.0, -0.1, 0.0)))
