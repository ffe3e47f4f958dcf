"""``[path]`` scenarios: a per-axis ``reference`` beside ``[path]`` is refused, ``simulate`` writes the path's
summary fields, and the docs' complete ``[path]`` example runs as written."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tmc_mujoco import AxisModel
from tmc_mujoco import scenario as scen
from tmc_mujoco.cli import main
from tmc_mujoco.errors import ScenarioError

PATHS_PAGE = Path(__file__).resolve().parents[1] / "docs" / "paths.md"
PATH_SCENARIO = """name = "p"
model = "cartesian3"
duration = 1.5
[axes.x]
joint = "x"
[axes.y]
joint = "y"
[axes.z]
joint = "z"
[path]
waypoints = [[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]]
"""


def test_a_reference_beside_path_is_refused(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(PATH_SCENARIO.replace('joint = "y"\n', 'joint = "y"\nreference = [[0.0, 0.3]]\n'))
    with pytest.raises(ScenarioError) as exc:
        scen.load(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: axes.y.reference: a [path] scenario moves every axis along the path") and (
        "remove reference" in msg and "\n" not in msg)


def test_simulate_writes_the_path_fields(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text(PATH_SCENARIO)
    summ = tmp_path / "s.json"
    assert main(["simulate", str(path), "--no-rrd", "--summary", str(summ)]) == 0
    s = json.loads(summ.read_text())
    # the line is x-bound: x's own T* from rest to 0.3 m, its dry friction taken off both bounds as it slides on
    ax = s["axes"]["x"]
    x = AxisModel(ax["a"], ax["b"], ax["u_max"] - ax["coulomb"], ax["u_min"] - ax["coulomb"])
    assert s["t_line"] == pytest.approx(x.plan((0.0, 0.0), 0.3).duration, rel=1e-12)
    assert 0.0 <= s["max_path_deviation"] < 10e-6 and 0.0 <= s["held_deviation_bound"] < s["max_path_deviation"]
    assert s["waypoints"] == [[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]] and s["replans"] == 0


def test_an_ordinary_summary_has_no_path_fields(tmp_path, capsys):
    summ = tmp_path / "s.json"
    assert main(["simulate", "--scenario", "paper", "--no-rrd", "--summary", str(summ)]) == 0
    assert not {"t_line", "max_path_deviation", "waypoints"} & set(json.loads(summ.read_text()))


def readme_path_example() -> str:
    """The docs' complete ``[path]`` scenario (docs/paths.md): the toml block right after the line naming it."""
    text = PATHS_PAGE.read_text()
    m = re.search(r"A complete `\[path\]` scenario[^\n]*\n+```toml\n(.*?)```", text, re.S)
    assert m, "docs/paths.md: no toml block after 'A complete `[path]` scenario'"
    return m.group(1)


def test_the_readme_path_example_runs_and_arrives(tmp_path, capsys):
    path = tmp_path / "path_demo.toml"
    path.write_text(readme_path_example())
    sc = scen.load(path)
    assert sc.path is not None and len(sc.path.waypoints) >= 3  # a polyline, corners included
    summ = tmp_path / "s.json"
    assert main(["simulate", str(path), "--no-rrd", "--summary", str(summ)]) == 0
    s = json.loads(summ.read_text())
    assert s["status"] == "ok" and s["waypoints"] == [list(p) for p in sc.path.waypoints]
    # x binds on both segments (the weakest drive, and the lowest cap): t_line is the sum of its own T* per segment,
    # sliding forward (friction off both bounds) and cruising at its cap
    ax = s["axes"]["x"]
    x = AxisModel(ax["a"], ax["b"], ax["u_max"] - ax["coulomb"], ax["u_min"] - ax["coulomb"], v_max=ax["v_max"])
    xs = [p[0] for p in sc.path.waypoints]
    assert all(q > p for p, q in zip(xs, xs[1:], strict=False))
    t_line = sum(x.plan((p, 0.0), q).duration for p, q in zip(xs, xs[1:], strict=False))
    assert s["t_line"] == pytest.approx(t_line, rel=1e-12)
    assert s["max_path_deviation"] <= 10e-6
    for name, goal in zip(sc.axes, sc.path.waypoints[-1], strict=True):
        mv = s["axes"][name]["moves"][0]
        assert mv["target"] == goal and abs(mv["final_error"][0]) <= 1e-9
        assert mv["arrival_time"] - s["t_line"] <= 3 * (len(sc.path.waypoints) - 1) * sc.control_period  # per segment


@pytest.mark.parametrize("controller", ["lqr", "ptos", "paper"])
def test_a_controller_other_than_the_exact_law_beside_path_is_refused(tmp_path, controller):
    path = tmp_path / "p.toml"
    path.write_text(f'controller = "{controller}"\n' + PATH_SCENARIO)
    with pytest.raises(ScenarioError) as exc:
        scen.load(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: controller: a [path] scenario is driven by the path law") and (
        repr(controller) in msg and "\n" not in msg)
    path.write_text(PATH_SCENARIO)
    with pytest.raises(ScenarioError, match=r"^controller '\w+': a \[path\] scenario is driven by the path law"):
        scen.load(path).with_controller(controller)


def test_the_exact_controller_beside_path_is_accepted(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('controller = "exact"\n' + PATH_SCENARIO)
    s = scen.load(path)
    assert s.path is not None and s.with_controller("exact").controller == "exact"


def test_simulate_with_another_controller_on_a_path_scenario_exits_2(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text(PATH_SCENARIO)
    assert main(["simulate", str(path), "--no-rrd", "--controller", "lqr", "--summary", str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err
    assert "path law" in err and "Traceback" not in err and not (tmp_path / "s.json").exists()
