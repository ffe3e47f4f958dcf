"""Outcomes a script can trust: a run that finished with a move that did not arrive says so (status, exit 4)."""

from __future__ import annotations

import json

import pytest

from tmc_mujoco.cli import main

# A double integrator: 1 kg, no damping, no gravity, |F| <= 1 N. From rest at 0 to 1 m the minimum time is 2 s
# (accelerate 1 s to 1 m/s at 0.5 m, brake 1 s), by hand.
AXIS = """<mujoco>
  <option timestep="0.001" integrator="RK4" gravity="0 0 0"/>
  <worldbody><body><joint name="x" type="slide" axis="1 0 0"/>
    <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody>
  <actuator><motor joint="x" ctrlrange="-1 1"/></actuator>
</mujoco>"""


def _scenario(tmp_path, duration: float):
    (tmp_path / "axis.xml").write_text(AXIS)
    path = tmp_path / "s.toml"
    path.write_text(f'name = "s"\nmodel = "axis.xml"\nduration = {duration}\ncontrol_period = 0.001\n'
                    'controller = "exact"\n[axes.x]\njoint = "x"\ninitial = [0.0, 0.0]\nreference = [[0.0, 1.0]]\n')
    return path


def test_a_run_shorter_than_t_star_exits_4_with_every_output_written(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["simulate", str(_scenario(tmp_path, 1.5)), "--rrd", str(out / "r.rrd"), "--summary",
                 str(out / "s.json"), "--trajectory", str(out / "t.csv"), "--no-progress"])
    assert code == 4
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["tmc-mujoco: not arrived: axis 'x' move 0 (status not_arrived; outputs written)"]
    s = json.loads((out / "s.json").read_text())
    assert s["status"] == "not_arrived"
    assert s["not_arrived"] == [{"axis": "x", "move": 0}]
    assert s["axes"]["x"]["moves"][0]["arrival_time"] is None
    assert s["axes"]["x"]["moves"][0]["analytic_time"] == pytest.approx(2.0, abs=1e-9)
    assert (out / "r.rrd").stat().st_size > 0 and (out / "t.csv").stat().st_size > 0


def test_the_same_move_long_enough_is_ok_and_exits_0(tmp_path, capsys):
    code = main(["simulate", str(_scenario(tmp_path, 2.5)), "--no-rrd", "--summary", str(tmp_path / "s.json")])
    assert code == 0
    assert "not arrived" not in capsys.readouterr().err
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["status"] == "ok" and "not_arrived" not in s
    assert s["axes"]["x"]["moves"][0]["arrival_time"] == pytest.approx(2.0, abs=2e-3)


def test_summary_to_stdout_carries_the_status(tmp_path, capsys):
    assert main(["simulate", str(_scenario(tmp_path, 1.0)), "--no-rrd", "--summary", "-"]) == 4
    assert json.loads(capsys.readouterr().out)["status"] == "not_arrived"


def test_a_path_run_too_short_is_not_arrived(tmp_path, capsys):
    # The straight line (0,0,0) -> (0.3,0.2,0.1) of the bundled gantry takes more than 0.3 s at its bounds
    # (x alone: 0.3 m at under 60 N / 21 kg ~ 2.9 m/s^2 needs > 2*sqrt(0.3/2.9) = 0.64 s).
    path = tmp_path / "p.toml"
    path.write_text('name = "p"\nmodel = "cartesian3"\nduration = 0.3\ncontrol_period = 0.001\n'
                    '[axes.x]\njoint = "x"\n[axes.y]\njoint = "y"\n[axes.z]\njoint = "z"\n'
                    '[path]\nwaypoints = [[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]]\n')
    assert main(["simulate", str(path), "--no-rrd", "--summary", str(tmp_path / "s.json")]) == 4
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["status"] == "not_arrived"
    assert s["not_arrived"] == [{"axis": n, "move": 0} for n in ("x", "y", "z")]
