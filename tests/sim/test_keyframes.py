"""Keyframes and models by name: the scenario's ``keyframe`` key, foreign models without keyframes, ``model =
"cartesian3"`` from any directory."""

from __future__ import annotations

import math
import shutil

import pytest

from tmc_mujoco.cli import main
from tmc_mujoco.errors import ModelError, ScenarioError
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.resources import models_dir, scenarios_dir
from tmc_mujoco.scenario import from_dict, load
from tmc_mujoco.sim.run import prepare, run

G = 9.81  # MuJoCo's default |gravity| [m/s^2]


def _foreign(tmp_path, keyframes: str = "") -> str:
    """A vertical 2 kg slide 'z' (damping 4 N*s/m, +-40 N) carrying a perpendicular, unactuated slide 'y'."""
    xml = f"""
    <mujoco>
      <option timestep="0.001" integrator="RK4"/>
      <default><geom type="box" size="0.05 0.05 0.05" contype="0" conaffinity="0"/></default>
      <worldbody>
        <body name="ram">
          <joint name="z" type="slide" axis="0 0 1" damping="4"/>
          <geom mass="2"/>
          <body name="slider"><joint name="y" type="slide" axis="0 1 0"/><geom mass="1"/></body>
        </body>
      </worldbody>
      <actuator><motor name="mz" joint="z" ctrlrange="-40 40"/></actuator>
      {keyframes}
    </mujoco>"""
    (tmp_path / "foreign.xml").write_text(xml)
    return "foreign.xml"


def _scenario(tmp_path, model: str, **top):
    data = {"model": model, "duration": 3.0, "axes": {"z": {"reference": [[0.0, 0.2]]}}, **top}
    return from_dict(data, tmp_path, source="s.toml")


def test_foreign_model_without_keyframes_runs_from_qpos0(tmp_path):
    result = run(_scenario(tmp_path, _foreign(tmp_path)), mode="batched")
    z = result.axes["z"]
    # Hand: z carries 2 + 1 kg, so the hold is 3 g; a = -4/3, b = 1/3.
    assert z.u_hold == pytest.approx(3 * G, rel=1e-14)
    assert (z.model.a, z.model.b) == (pytest.approx(-4 / 3, rel=1e-14), pytest.approx(1 / 3, rel=1e-14))
    mm = run_metrics(result)["z"][0]
    assert mm.arrival_time is not None and mm.arrival_time - mm.analytic_time <= 2 * result.control_period + 1e-9


KEYS = '<keyframe><key name="home" qpos="0 0.05"/><key name="park" qpos="0.1 -0.07"/></keyframe>'


@pytest.mark.parametrize(("keyframe", "y0"), [(None, 0.05), ("home", 0.05), ("park", -0.07)])
def test_keyframe_key_picks_the_start_of_the_unselected_dofs(tmp_path, keyframe, y0):
    top = {} if keyframe is None else {"keyframe": keyframe}
    result = run(_scenario(tmp_path, _foreign(tmp_path, KEYS), **top), mode="callback")
    # y is decoupled and unactuated: it stays where the keyframe put it; z starts at the scenario's initial state.
    assert set(result.qpos[:, 1]) == {y0}
    assert result.qpos[0, 0] == 0.0


def test_unknown_keyframe_names_the_ones_that_exist(tmp_path, capsys):
    with pytest.raises(ModelError, match=r"^keyframe 'rest' not found; keyframes: home, park$"):
        prepare(_scenario(tmp_path, _foreign(tmp_path, KEYS), keyframe="rest"))
    (tmp_path / "s.toml").write_text('model = "foreign.xml"\nkeyframe = "rest"\nduration = 1.0\n'
                                     '[axes.z]\nreference = [[0.0, 0.1]]\n')
    assert main(["simulate", str(tmp_path / "s.toml"), "--no-rrd", "--summary", str(tmp_path / "x.json")]) == 2
    assert capsys.readouterr().err == "tmc-mujoco: error: keyframe 'rest' not found; keyframes: home, park\n"
    assert not (tmp_path / "x.json").exists()


def test_no_keyframes_and_a_name_given(tmp_path):
    with pytest.raises(ModelError, match=r"^keyframe 'home' not found; keyframes: \(none\)$"):
        prepare(_scenario(tmp_path, _foreign(tmp_path), keyframe="home"))


@pytest.mark.parametrize("value", [3, "", ["home"]])
def test_keyframe_must_be_a_name(tmp_path, value):
    with pytest.raises(ScenarioError, match=r"^s\.toml: keyframe: expected a (string|keyframe name)"):
        _scenario(tmp_path, _foreign(tmp_path), keyframe=value)


@pytest.mark.parametrize("name", ["cartesian3", "cartesian3.xml"])
def test_bundled_model_by_name_from_any_directory(tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    sc = from_dict({"model": name, "duration": 1.0, "axes": {"x": {"reference": [[0.0, 0.1]]}}}, tmp_path)
    assert sc.model == (models_dir() / "cartesian3.xml").resolve()


def test_a_local_file_comes_before_the_bundled_name(tmp_path):
    shutil.copy(models_dir() / "paper_axis.xml", tmp_path / "cartesian3.xml")
    sc = from_dict({"model": "cartesian3.xml", "duration": 1.0, "axes": {"x": {"reference": [[0.0, 0.1]]}}}, tmp_path)
    assert sc.model == (tmp_path / "cartesian3.xml").resolve()


def test_unknown_model_lists_the_bundled_ones(tmp_path):
    with pytest.raises(ScenarioError, match=r"^<dict>: model: file not found: .*gantry3; bundled models: cartesian3, "
                                            r"paper_axis$"):
        from_dict({"model": "gantry3", "duration": 1.0, "axes": {"x": {"reference": [[0.0, 0.1]]}}}, tmp_path)


@pytest.mark.parametrize("name", ["gantry", "paper", "sync_demo"])
def test_a_copied_bundled_scenario_runs_as_is(tmp_path, monkeypatch, name):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.copy(scenarios_dir() / f"{name}.toml", elsewhere / "copy.toml")
    monkeypatch.chdir(tmp_path)
    m, ids = prepare(load(elsewhere / "copy.toml"))
    assert set(ids) == set(load(scenarios_dir() / f"{name}.toml").axes)
    assert math.isclose(m.opt.timestep, 0.001)
