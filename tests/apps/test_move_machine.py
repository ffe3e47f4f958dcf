"""``tmc-mujoco move`` on a machine: the bundled gantry within its drives' caps, another gantry from
``--scenario`` (its model, joints, caps, friction, control period, integrator and initial state), and the
refusals of scenarios move cannot take."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from line_oracle import line_time

from tmc_mujoco import AxisModel
from tmc_mujoco.apps.move import move
from tmc_mujoco.cli import main

# Three nested perpendicular slides without gravity: axis u carries 4 + 2 + 1 = 7 kg, v 3 kg, w 1 kg, so by hand
# a = -damping/mass and b = gear/mass: u (-1, 1/7, +-7 N, dry friction 0.7 N), v (-0.5, 1/3, +-3 N), w (0, 1,
# [-2, 1] N). implicitfast, 1 ms steps, and a control period of 2 ms.
TINY_XML = """<mujoco model="tiny_gantry">
  <compiler autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 0" noslip_iterations="20"/>
  <default>
    <geom type="box" size="0.02 0.02 0.02" contype="0" conaffinity="0"/>
    <joint type="slide" solreffriction="0.002 1"/>
  </default>
  <worldbody>
    <body name="bx">
      <joint name="jx" axis="1 0 0" range="-0.6 0.6" damping="7" frictionloss="0.7"/>
      <inertial pos="0 0 0" mass="4" diaginertia="0.01 0.01 0.01"/>
      <geom/>
      <body name="by">
        <joint name="jy" axis="0 1 0" range="-0.6 0.6" damping="1.5"/>
        <inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/>
        <geom/>
        <body name="bz">
          <joint name="jz" axis="0 0 1" range="-0.6 0.6"/>
          <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
          <geom/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="jx" gear="1" ctrlrange="-7 7"/>
    <motor joint="jy" gear="1" ctrlrange="-3 3"/>
    <motor joint="jz" gear="1" ctrlrange="-2 1"/>
  </actuator>
</mujoco>
"""
# The scenario's set-points, duration and controller are its own run: move takes the machine only.
TINY_TOML = """model = "tiny.xml"
duration = 1.0
control_period = 0.002
controller = "paper"

[axes.u]
joint = "jx"
initial = [0.1, 0.0]
reference = [[0.0, 0.1]]

[axes.v]
joint = "jy"
v_max = 0.15
reference = [[0.0, 0.0]]

[axes.w]
joint = "jz"
reference = [[0.0, 0.0]]
"""
START, GOAL = (0.1, 0.0, 0.0), (0.4, 0.3, -0.1)
# (a, b, u_min, u_max, v_max, coulomb) by hand from TINY_XML and TINY_TOML
TINY_AXES = [(-1.0, 1 / 7, -7.0, 7.0, math.inf, 0.7), (-0.5, 1 / 3, -3.0, 3.0, 0.15, 0.0),
             (0.0, 1.0, -2.0, 1.0, math.inf, 0.0)]


def _cap_slack(ax: dict, h: float) -> float:
    """What a sampled law can add to the speed in one control period at most: the axis's largest acceleration held
    for a tick (its strongest input, and its damping at the cap)."""
    return h * (abs(ax["b"]) * max(abs(ax["u_min"]), abs(ax["u_max"])) + abs(ax["a"]) * ax["v_max"])


def _peaks(outcome) -> dict:
    return {n: float(np.abs(a.velocity).max()) for n, a in outcome.result.axes.items()}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("tiny")
    (d / "tiny.xml").write_text(TINY_XML)
    (d / "tiny.toml").write_text(TINY_TOML)
    return d / "tiny.toml"


@pytest.mark.parametrize("line", [False, True], ids=["point-to-point", "line"])
def test_the_bundled_move_keeps_the_drives_caps(line, capsys):
    # scenarios/gantry.toml caps x at 0.25 m/s and y at 0.3 m/s; x alone would peak near 0.9 m/s on this move
    kw = dict(rrd=None, summary=None)
    if line:
        from tmc_mujoco.apps.line_move import line_move

        out = line_move([(0.0, 0.0, 0.0), (0.3, 0.2, 0.1)], **kw)
    else:
        out = move((0.0, 0.0, 0.0), (0.3, 0.2, 0.1), **kw)
    capsys.readouterr()
    h = out.result.control_period
    caps = {n: a.model.v_max for n, a in out.result.axes.items()}
    assert caps == {"x": 0.25, "y": 0.3, "z": math.inf}
    peaks = _peaks(out)
    # the move cruises at x's cap: the cap binds (a line's cruise a little under it, so that it starts and ends on
    # ticks: by less than a tick in the cruise's 1200, measured 5.7e-4 relative)
    assert peaks["x"] >= 0.25 * (1 - (1e-3 if line else 1e-9))
    for n in ("x", "y"):
        m = out.result.axes[n].model
        slack = _cap_slack({"a": m.a, "b": m.b, "u_min": m.u_min, "u_max": m.u_max, "v_max": m.v_max}, h)
        assert peaks[n] <= caps[n] + (0.0 if line else slack), (n, peaks[n])  # measured: 0 over (either)
    if not line:
        assert peaks["x"] <= 0.25 * (1 + 1e-12)  # the exact law cruises on the cap itself


def test_move_on_another_gantry(tiny, tmp_path, capsys):
    summ = tmp_path / "s.json"
    assert main(["move", *map(str, GOAL), "--scenario", str(tiny), "--no-rrd", "--summary", str(summ)]) == 0
    s = json.loads(summ.read_text())
    assert s["control_period"] == 0.002 and s["controller"] == "exact" and s["model"].endswith("tiny.xml")
    assert list(s["axes"]) == ["u", "v", "w"] and [a["joint"] for a in s["axes"].values()] == ["jx", "jy", "jz"]
    # T_sync independently: the slowest of the axes' own T*, each from the hand-derived model, from the scenario's
    # initial state (u starts at 0.1 m)
    models = [AxisModel(a, b, hi, lo, v_max=v, coulomb=c) for a, b, lo, hi, v, c in TINY_AXES]
    t_sync = max(m.plan((x, 0.0), t).duration for m, x, t in zip(models, START, GOAL, strict=True))
    assert s["t_sync"] == pytest.approx(t_sync, rel=1e-9) and s["slowest"] == "v"  # v cruises at its cap
    for (name, ax), x0, goal in zip(s["axes"].items(), START, GOAL, strict=True):
        mv = ax["moves"][0]
        assert mv["x0"] == [x0, 0.0] and mv["target"] == goal
        assert abs(mv["final_error"][0]) <= 1e-9
        assert mv["arrival_time"] - t_sync <= 3 * 0.002, name  # measured 0.93 periods
    assert s["axes"]["u"]["coulomb"] == pytest.approx(0.7, rel=1e-12)
    assert s["axes"]["v"]["v_max"] == 0.15
    assert abs(s["axes"]["v"]["moves"][0]["peak_output"]) <= 0.3 + 1e-9


def test_line_on_another_gantry(tiny, tmp_path, capsys):
    summ = tmp_path / "s.json"
    assert main(["move", *map(str, GOAL), "--line", "--scenario", str(tiny), "--no-rrd", "--summary",
                 str(summ)]) == 0
    s = json.loads(summ.read_text())
    assert s["control_period"] == 0.002 and s["waypoints"] == [list(START), list(GOAL)]
    # the 50-digit phase-plane reference on the hand-derived axes
    assert s["t_line"] == pytest.approx(line_time(TINY_AXES, START, GOAL), rel=1e-9)
    assert s["max_path_deviation"] <= 10e-6  # measured 2.6 um
    for name, ax in s["axes"].items():
        mv = ax["moves"][0]
        assert abs(mv["final_error"][0]) <= 1e-9, name
        # implicitfast: the path law plans on the continuous axis, not yet on the map MuJoCo steps; measured 11.2
        assert mv["arrival_time"] - s["t_line"] <= 30 * 0.002, name


def test_from_overrides_the_scenarios_start(tiny, tmp_path, capsys):
    summ = tmp_path / "s.json"
    assert main(["move", *map(str, GOAL), "--scenario", str(tiny), "--from", "-0.1", "0.1", "0", "--no-rrd",
                 "--summary", str(summ)]) == 0
    s = json.loads(summ.read_text())
    assert [ax["moves"][0]["x0"][0] for ax in s["axes"].values()] == [-0.1, 0.1, 0.0]


def test_a_bundled_scenario_by_name(tmp_path, capsys):
    summ = tmp_path / "s.json"
    assert main(["move", "0.1", "0", "0", "--scenario", "sync_demo", "--no-rrd", "--summary", str(summ)]) == 0
    s = json.loads(summ.read_text())
    assert all(ax["v_max"] is None for ax in s["axes"].values())  # sync_demo has no caps: its machine is uncapped


@pytest.mark.parametrize("change, argv, message", [
    (lambda t: t.replace('[axes.w]\njoint = "jz"\nreference = [[0.0, 0.0]]\n', ""), [],
     "axes: move takes three coordinates X Y Z, one per axis; the scenario has 2: u, v"),
    (lambda t: t + '[[disturbances]]\naxis = "u"\nstart = 0.0\nstop = 0.5\namplitude = 1.0\n', [],
     "disturbances: move runs the machine without a scenario's loads"),
    (lambda t: t + "[mismatch]\na = 1.1\n", ["--line"], "mismatch: move runs the machine without a scenario's model"),
    (lambda t: t.replace("initial = [0.1, 0.0]", "initial = [0.1, 0.05]"), ["--line"],
     "a line move starts at rest; "),
    (lambda t: t, ["--line", "--via", "0.9", "0", "0"], "move --line: path.waypoints[1]: u = 0.9 m is outside joint"),
    (lambda t: t, ["--from", "0.9", "0", "0"], "start for axis 'u' = 0.9 m is outside joint 'jx'"),
])
def test_refusals(tiny, tmp_path, capsys, change, argv, message):
    scen = tmp_path / "t.toml"
    scen.write_text(change(TINY_TOML).replace('model = "tiny.xml"', f'model = "{tiny.parent / "tiny.xml"}"'))
    summ = tmp_path / "s.json"
    assert main(["move", *map(str, GOAL), "--scenario", str(scen), *argv, "--no-rrd", "--summary", str(summ)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not summ.exists()


def test_the_scenario_is_not_an_output(tiny, capsys):
    before = tiny.read_text()
    assert main(["move", *map(str, GOAL), "--scenario", str(tiny), "--no-rrd", "--summary", str(tiny)]) == 2
    assert "scenario" in capsys.readouterr().err
    assert tiny.read_text() == before


def test_no_such_scenario(capsys):
    assert main(["move", "0.1", "0", "0", "--scenario", "no_such", "--no-rrd", "--summary", "-"]) == 2
    assert "no scenario file or bundled scenario 'no_such'" in capsys.readouterr().err


def test_a_line_move_loads_identifies_and_plans_once(monkeypatch, capsys):
    import tmc_mujoco.control.path as path_law
    import tmc_mujoco.sim.model as model_mod
    import tmc_mujoco.sim.prepare as prepare_mod
    import tmc_mujoco.sim.run as run_mod
    from tmc_mujoco.apps.line_move import line_move

    calls = {"load": 0, "identify": 0, "plan": 0, "law plan": 0, "tick map": 0}

    def counted(key, f):
        def g(*args, **kwargs):
            calls[key] += 1
            return f(*args, **kwargs)
        return g

    for mod in (model_mod, prepare_mod):  # the module's own names, and the run's
        monkeypatch.setattr(mod, "load_model", counted("load", mod.load_model))
        monkeypatch.setattr(mod, "identify_axes", counted("identify", mod.identify_axes))
    monkeypatch.setattr(run_mod, "sliding_path", counted("plan", run_mod.sliding_path))  # the plant's t_line
    monkeypatch.setattr(path_law, "sliding_path", counted("law plan", path_law.sliding_path))  # the law's own
    monkeypatch.setattr(run_mod, "identify_tick_map", counted("tick map", run_mod.identify_tick_map))
    out = line_move([(0.0, 0.0, 0.0), (0.1, 0.05, 0.0)], rrd=None, summary=None)
    # once each, and one tick map per axis (the law's is the plant's: no model error)
    assert calls == {"load": 1, "identify": 1, "plan": 1, "law plan": 1, "tick map": 3}
    # the run lasts the plan it followed plus the margin, in whole ticks
    assert out.result.duration == pytest.approx(math.ceil((out.result.path.plan.duration + 0.5) / 1e-3) * 1e-3)
