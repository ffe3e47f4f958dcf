"""``tmc-mujoco move --line`` / ``--via``: the summary's t_line and max_path_deviation, the per-axis moves, and
one-line refusals; the line benchmark's rows against toppra and the synchronized move."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tmc_mujoco import AxisModel
from tmc_mujoco.cli import main


@pytest.fixture(scope="module")
def line_summary(tmp_path_factory):
    out = tmp_path_factory.mktemp("line") / "s.json"
    assert main(["move", "0.3", "0.2", "0.1", "--line", "--no-rrd", "--summary", str(out)]) == 0
    return json.loads(out.read_text())


def test_line_summary(line_summary):
    s = line_summary
    # the line is x-bound everywhere here: T equals x's own T* from (0, 0) to 0.3 as it slides forward, its dry
    # friction taken off both bounds, cruising at its drive's cap (y needs 2/3 of x's speed, under its own cap)
    ax = s["axes"]["x"]
    assert ax["v_max"] == 0.25 and s["axes"]["y"]["v_max"] == 0.3
    x = AxisModel(ax["a"], ax["b"], ax["u_max"] - ax["coulomb"], ax["u_min"] - ax["coulomb"], v_max=ax["v_max"])
    assert s["t_line"] == pytest.approx(x.plan((0.0, 0.0), 0.3).duration, rel=1e-12)
    assert 0.0 <= s["max_path_deviation"] < 1e-5
    assert s["waypoints"] == [[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]]
    for name, goal in zip("xyz", (0.3, 0.2, 0.1), strict=True):
        mv = s["axes"][name]["moves"][0]
        assert mv["analytic_time"] == s["t_line"]
        assert mv["target"] == goal and abs(mv["final_error"][0]) <= 1e-9
        assert mv["arrival_time"] - s["t_line"] <= 3e-3  # within 3 ticks (measured 1.39)


def test_simulate_on_the_same_path_writes_the_same_path_fields(line_summary, tmp_path):
    # the bundled gantry machine as a [path] scenario of the line move's length: one run, so the same numbers
    toml = tmp_path / "line.toml"
    toml.write_text(f"""name = "move"
model = "cartesian3"
duration = {line_summary["duration"]!r}
control_period = 0.001
[axes.x]
joint = "x"
v_max = 0.25
[axes.y]
joint = "y"
v_max = 0.3
[axes.z]
joint = "z"
[path]
waypoints = [[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]]
""")
    out = tmp_path / "s.json"
    assert main(["simulate", str(toml), "--no-rrd", "--summary", str(out)]) == 0
    s = json.loads(out.read_text())
    keys = ("t_line", "max_path_deviation", "held_deviation_bound", "waypoints", "replans")
    assert {k: s[k] for k in keys} == {k: line_summary[k] for k in keys}
    assert s["axes"] == line_summary["axes"]


def test_via_points(tmp_path):
    out = tmp_path / "s.json"
    assert main(["move", "0.3", "0.2", "0.1", "--via", "0.1", "0", "0", "--via", "0.3", "0.1", "0", "--no-rrd",
                 "--summary", str(out)]) == 0
    s = json.loads(out.read_text())
    assert len(s["waypoints"]) == 4 and s["max_path_deviation"] < 1e-5
    for name in "xyz":
        assert abs(s["axes"][name]["moves"][0]["final_error"][0]) <= 1e-9
        assert s["axes"][name]["moves"][0]["arrival_time"] is not None


@pytest.mark.parametrize("argv, message", [
    (["--line", "--controller", "lut"], "--controller does not apply to --line"),
    (["--via", "0", "0", "0", "--from", "0", "0", "0"], "move --line: path.waypoints[1]: repeats the previous point"),
    (["--via", "9", "0", "0"], "move --line: path.waypoints[1]: x = 9.0 m is outside joint 'x' range"),
    (["--line", "--from", "0.6", "0", "0"], "move --line: path.waypoints[0]: x = 0.6 m is outside joint 'x' range"),
    (["--via", "nan", "0", "0"], "move --line: path.waypoints[1]: expected a finite number, got nan"),
])
def test_refusals(argv, message, tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["move", "0.3", "0.2", "0.1", *argv, "--no-rrd", "--summary", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_bench_rows_against_toppra_and_the_synchronized_move():
    pytest.importorskip("toppra")
    from tmc_mujoco.apps.bench.line import bench_gantry_lines, bench_toppra, undamped_lines

    rng = np.random.default_rng(0)
    tp = bench_toppra(4, rng, grids=(50,))
    assert tp["grids"][50]["worst_rel"] <= 1e-9  # toppra's grid can only lengthen the exact T
    axes = [AxisModel(-0.95, 0.0475, 60.0), AxisModel(-0.886, 0.111, 40.0), AxisModel(-1.32, 0.331, 20.57, -79.43)]
    for row in bench_gantry_lines(axes, mujoco=False):
        assert row["t_line"] >= row["t_sync"] * (1.0 - 1e-12)  # the line is a constrained synchronized move
        assert row["sync_planned_dev"] > 1e-3
    assert len(undamped_lines(2, rng)) == 2 and math.isfinite(tp["ours_us"].median)
