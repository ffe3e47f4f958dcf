"""Scenario files: every key validated with a one-line error that names it."""

from __future__ import annotations

import pytest

from tmc_mujoco import scenario as scen
from tmc_mujoco.errors import ScenarioError
from tmc_mujoco.resources import bundled_scenarios, models_dir

MODEL = str(models_dir() / "cartesian3.xml")


def base(**over):
    data = {"model": MODEL, "duration": 2.0, "axes": {"x": {"initial": [0.0, 0.0], "reference": [[0.0, 0.1]]}}}
    data.update(over)
    return data


def test_defaults_and_types():
    sc = scen.from_dict(base(), source="t")
    assert sc.control_period == 0.001 and sc.controller == "exact" and not sc.synchronized
    assert sc.mismatch_a == sc.mismatch_b == 1.0 and sc.disturbances == ()
    assert sc.axes["x"].joint == "x" and sc.axes["x"].reference == ((0.0, 0.1),)


@pytest.mark.parametrize(("over", "pattern"), [
    ({"duration": float("nan")}, r"t: duration: expected a finite number, got nan"),
    ({"duration": float("inf")}, r"duration: expected a finite number"),
    ({"duration": -1.0}, r"duration: expected a number > 0, got -1.0"),
    ({"duration": "12"}, r"duration: expected a number, got '12'"),
    ({"duration": True}, r"duration: expected a number, got True"),
    ({"duration": 1e300}, r"duration: .* ticks; at most 6250000 \(every tick is stored, ~640 B per tick for the 3-axis gantry: 4 GB\)"),
    ({"control_period": 0.0}, r"control_period: expected a number > 0"),
    ({"control_period": 5.0}, r"control_period: 5.0 s is longer than duration = 2.0 s"),
    ({"controller": "pid"}, r"controller: unknown controller 'pid'; controllers: exact, paper"),
    ({"synchronized": "yes"}, r"synchronized: expected true or false, got 'yes'"),
    ({"axes": {}}, r"axes: expected at least one axis table"),
    ({"axes": {"x": {"reference": [[0.0, 0.1]], "speed": 1}}}, r"axes\.x\.speed: unknown key; allowed: initial, joint"),
    ({"axes": {"x": {"initial": [0.0], "reference": [[0.0, 0.1]]}}}, r"axes\.x\.initial: expected \[position, velocity\]"),
    ({"axes": {"x": {"initial": [0.0, float("nan")], "reference": [[0.0, 0.1]]}}}, r"axes\.x\.initial\[1\]: expected a finite"),
    ({"axes": {"x": {}}}, r"axes\.x\.reference: missing \(required\)"),
    ({"axes": {"x": {"reference": [[0.5, 0.1]]}}}, r"axes\.x\.reference\[0\]: the first step must be at time 0"),
    ({"axes": {"x": {"reference": [[0.0, 0.1], [1.0, 0.2], [1.0, 0.3]]}}}, r"axes\.x\.reference: step times must increase"),
    ({"axes": {"x": {"reference": [[0.0, 0.1], [2.0, 0.2]]}}}, r"axes\.x\.reference: step at t = 2.0 s is not before"),
    ({"axes": {"x": {"reference": [[0.0, "a"]]}}}, r"axes\.x\.reference\[0\]\[1\]: expected a number"),
    ({"disturbances": [{"axis": "q", "start": 0.0, "stop": 1.0, "amplitude": 1.0}]}, r"disturbances\[0\]\.axis: unknown axis 'q'; axes: x"),
    ({"disturbances": [{"axis": "x", "start": 1.0, "stop": 1.0, "amplitude": 1.0}]}, r"disturbances\[0\]\.stop: expected stop > start"),
    ({"disturbances": [{"axis": "x", "start": 0.0, "stop": 1.0}]}, r"disturbances\[0\]\.amplitude: missing"),
    ({"disturbances": [{"axis": "x", "start": 0.0, "stop": 1.0, "amplitude": 1.0, "kind": "step"}]}, r"disturbances\[0\]\.kind: unknown key"),
    ({"disturbances": {"axis": "x"}}, r"disturbances: expected an array of tables"),
    ({"mismatch": {"b": -1.0}}, r"mismatch\.b: expected a number > 0, got -1.0"),
    ({"mismatch": {"c": 1.0}}, r"mismatch\.c: unknown key; allowed: a, b"),
    ({"options": {"tanh_k": -1.0}}, r"options\.tanh_k: expected a number > 0"),
    ({"options": {"lqr_gains": [1.0]}}, r"options\.lqr_gains: expected \[k1, k2\]"),
    ({"options": {"lqr_saturate": 1}}, r"options\.lqr_saturate: expected true or false"),
    ({"options": {"gain": 1}}, r"options\.gain: unknown key"),
    ({"model": "nope.xml"}, r"model: file not found"),
    ({"colour": 1}, r"colour: unknown key; allowed:"),
])
def test_bad_values_name_their_key(over, pattern):
    with pytest.raises(ScenarioError, match=pattern) as exc:
        scen.from_dict(base(**over), source="t")
    assert "\n" not in str(exc.value)


def test_missing_required_keys():
    for key in ("model", "duration", "axes"):
        data = base()
        del data[key]
        with pytest.raises(ScenarioError, match=rf"t: {key}: missing \(required\)"):
            scen.from_dict(data, source="t")


def test_files_malformed_and_not_utf8(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = [\n")
    with pytest.raises(ScenarioError, match=r"bad\.toml: malformed TOML"):
        scen.load(bad)
    bad.write_bytes(b"duration = 1.0\n# \xff\xfe\n")
    with pytest.raises(ScenarioError, match=r"bad\.toml: not a UTF-8 text file"):
        scen.load(bad)
    with pytest.raises(ScenarioError, match=r"cannot read scenario .*missing\.toml"):
        scen.load(tmp_path / "missing.toml")


def test_model_path_is_relative_to_the_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "m.xml").write_text((models_dir() / "paper_axis.xml").read_text())
    (tmp_path / "s.toml").write_text('model = "sub/m.xml"\nduration = 1.0\n[axes.x]\nreference = [[0.0, 1.0]]\n')
    sc = scen.load(tmp_path / "s.toml")
    assert sc.model == (tmp_path / "sub" / "m.xml").resolve() and sc.name == "s"


def test_bundled_scenarios_load_and_resolve_by_name():
    names = set(bundled_scenarios())
    assert {"gantry", "paper", "sync_demo"} <= names
    for name in names:
        sc = scen.load(scen.resolve(name))
        assert sc.axes
    assert scen.resolve(None) == bundled_scenarios()["gantry"]
    with pytest.raises(ScenarioError, match=r"no scenario file or bundled scenario 'nope'; bundled: gantry"):
        scen.resolve("nope")
