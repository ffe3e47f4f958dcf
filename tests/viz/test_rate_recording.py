"""The rate panel of a recording: an axis with a rate limit shows its input's rate into every tick and the bound;
read back, the rates are the ones the input was built with. Absent without a rate limit."""

from __future__ import annotations

import dataclasses

import numpy as np
import rerun as rr
from readback import read, schema_paths, view_names
from synthetic_run import DT, make_result

from tmc_mujoco.viz import recording


def _rated(result, rate):
    """x's input built from known rates: +rate for 0.2 s, held, -rate/2 back to where the rates sum to 0."""
    n = result.time.size
    rates = np.zeros(n)
    rates[1:41] = rate
    rates[100:180] = -rate / 2
    control = np.cumsum(rates) * DT  # control[0] = 0: the first tick's rate from the hold input is 0
    x = dataclasses.replace(result.axes["x"], control=control, u_rate=rate)
    return dataclasses.replace(result, axes={**result.axes, "x": x}), rates


def test_the_rate_and_its_bound_are_recorded(tmp_path):
    result, rates = _rated(make_result(), 5.0)
    path = recording.write_rrd(result, tmp_path / "rate.rrd")
    server = rr.server.Server(host="127.0.0.1", datasets={"run": [path]})
    try:
        dataset = server.client().get_dataset("run")
        paths = schema_paths(dataset)
        assert {"/plots/x/rate", "/plots/x/u_rate/upper", "/plots/x/u_rate/lower"} <= paths
        assert not [p for p in paths if p.startswith("/plots/z/rate") or p.startswith("/plots/z/u_rate")]
        t, values = read(dataset, "/plots/x/rate", "Scalars:scalars")
        np.testing.assert_allclose(t, result.time, rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.array([v[0] for v in values], dtype=float), rates, rtol=0, atol=1e-9)
        _, upper = read(dataset, "/plots/x/u_rate/upper", "Scalars:scalars")
        _, lower = read(dataset, "/plots/x/u_rate/lower", "Scalars:scalars")
        assert [v[0] for v in upper] == [5.0, 5.0] and [v[0] for v in lower] == [-5.0, -5.0]
    finally:
        server.shutdown()
    names = view_names(result)
    assert names.count("x: rate du/dt [u/s]") == 1 and not [n for n in names if n.startswith("z: rate")]
