"""The docs' "Python API" page (docs/python-api.md): its example runs as written and its files read back as the
run, and every name the page documents exists with the meaning it gives (``final_time`` the last arc's duration,
not T*)."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import tmc_mujoco as tmc
from tmc_mujoco import errors

PAGE = Path(__file__).resolve().parents[1] / "docs" / "python-api.md"


def _section() -> str:
    return PAGE.read_text()


def test_api_example_runs_and_its_files_are_the_run(tmp_path):
    block = re.search(r"```python\n(.*?)```", _section(), re.S).group(1)
    proc = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    result = tmc.run(tmc.load_scenario("paper").with_controller("exact"), mode="batched")
    metrics = tmc.run_metrics(result)
    saved = json.loads((tmp_path / "out" / "api_summary.json").read_text())
    assert saved["status"] == "ok" and saved["controller"] == "exact"
    moves = saved["axes"]["x"]["moves"]
    assert [m["arrival_time"] for m in moves] == [m.arrival_time for m in metrics["x"]]
    assert moves[0]["analytic_time"] == pytest.approx(2.5065251304613447, abs=1e-9)
    assert (tmp_path / "out" / "api.rrd").stat().st_size > 0
    last = proc.stdout.splitlines()[-1].split()
    assert float(last[0]) == metrics["x"][0].arrival_time and float(last[1]) == result.axes["x"].position[-1]


def test_documented_names_exist():
    section = _section()
    for name in ("TmcError", "InvalidParameter", "InfeasibleStateError", "ScenarioError", "ModelError", "RunFailed",
                 "MissingExtraError", "SyncError", "OutputConflict"):
        assert re.search(rf"`(tmc\.)?{name}`", section) and issubclass(getattr(errors, name), errors.TmcError), name
    plan = tmc.AxisModel(1.0, 2.0, 3.0).plan((-3.0, 5.0), 2.0)
    for attr in ("duration", "switch_time", "final_time", "switch_state", "controls", "acc1", "acc2", "state_at",
                 "control_at"):
        assert f"`{attr}" in section and hasattr(plan, attr), attr
    sync = tmc.plan_synchronized([tmc.AxisModel(-1.0, 1.0, 2.0)] * 2, [(0.0, 0.0), (0.0, 0.0)], [0.1, 0.2])
    for attr in ("t_sync", "own_times", "scales", "plans", "slowest", "arrival_times"):
        assert f"`{attr}`" in section and hasattr(sync, attr), attr


def test_final_time_is_the_last_arcs_duration_as_documented():
    plan = tmc.AxisModel(1.0, 2.0, 3.0).plan((-3.0, 5.0), 2.0)
    assert "**the last arc's\nduration**" in _section() or "**the last arc's duration**" in _section()
    assert plan.duration == plan.switch_time + plan.final_time and plan.final_time < plan.duration
    # from the switch state, the last arc reaches the target in final_time: the plan's state there is the target
    assert tuple(plan.state_at(plan.switch_time + plan.final_time)) == (2.0, 0.0)
