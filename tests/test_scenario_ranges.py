"""Inputs at their extremes are one line naming the key (issue: outputs that never destroy data...): mismatch
factors, lut_size, the tick limit, events and durations between control ticks."""

from __future__ import annotations

import pytest

from tmc_mujoco import cli, scenario
from tmc_mujoco.apps import sweep
from tmc_mujoco.errors import ScenarioError
from tmc_mujoco.resources import models_dir

PAPER = str(models_dir() / "paper_axis.xml")


def _data(**over):
    d = {"model": PAPER, "duration": 3.0, "control_period": 0.1,
         "axes": {"x": {"initial": [0.0, 0.0], "reference": [[0.0, 1.0]]}}}
    d.update(over)
    return d


@pytest.mark.parametrize(("over", "message"), [
    ({"mismatch": {"a": 1e308}}, "mismatch.a: expected a number in [-10.0, 10.0], got 1e+308"),  # was OverflowError
    ({"mismatch": {"a": -1e308}}, "mismatch.a: expected a number in [-10.0, 10.0], got -1e+308"),
    ({"mismatch": {"b": 1e-300}}, "mismatch.b: expected a number in [0.1, 10.0], got 1e-300"),
    # MemoryError before
    ({"options": {"lut_size": 1e12}}, "options.lut_size: expected an integer in [2, 65536], got 1000000000000.0"),
    ({"options": {"lut_size": 1e8}}, "options.lut_size: expected an integer in [2, 65536], got 100000000.0"),  # 106 s
    ({"options": {"lut_size": 65537}}, "options.lut_size: expected an integer in [2, 65536], got 65537"),
    ({"options": {"lut_size": 257.5}}, "options.lut_size: expected an integer in [2, 65536], got 257.5"),
    # Two steps inside one 0.1 s tick: the run kept only the second set-point.
    ({"axes": {"x": {"reference": [[0.0, 1.0], [0.31, 2.0], [0.33, 3.0]]}}},
     "axes.x.reference[1][0]: 0.31 s is not on a control tick (control_period = 0.1 s); nearest ticks: 0.3 s and "
     "0.4 s"),
    # A pulse on [0.31, 0.32) at 0.1 s contains no tick: it vanished.
    ({"disturbances": [{"axis": "x", "start": 0.31, "stop": 0.32, "amplitude": 1.0}]},
     "disturbances[0].start: 0.31 s is not on a control tick (control_period = 0.1 s); nearest ticks: 0.3 s and 0.4 s"),
    ({"disturbances": [{"axis": "x", "start": 0.3, "stop": 0.32, "amplitude": 1.0}]},
     "disturbances[0].stop: 0.32 s is not on a control tick (control_period = 0.1 s); nearest ticks: 0.3 s and 0.4 s"),
    ({"duration": 1e5, "control_period": 0.001},
     f"duration: 100000.0 s at control_period = 0.001 s is 1e+08 ticks; at most {scenario.MAX_TICKS} (every tick is "
     "stored, ~640 B per tick for the 3-axis gantry: 4 GB)"),  # 1e8 ticks were accepted: ~60 GB
])
def test_extremes_are_one_line_naming_the_key(over, message):
    with pytest.raises(ScenarioError) as exc:
        scenario.from_dict(_data(**over), source="t")
    assert str(exc.value) == f"t: {message}"


def test_the_limits_themselves_are_accepted():
    s = scenario.from_dict(_data(mismatch={"a": -10.0, "b": 0.1}, options={"lut_size": 2**16},
                                 disturbances=[{"axis": "x", "start": 0.3, "stop": 0.4, "amplitude": 1.0}]))
    assert (s.mismatch_a, s.mismatch_b, s.options["lut_size"]) == (-10.0, 0.1, 65536)
    ticks = scenario.MAX_TICKS * 0.001
    assert scenario.from_dict(_data(duration=ticks, control_period=0.001)).duration == ticks
    assert scenario.MAX_TICKS == 6_250_000 == scenario.MEMORY_BUDGET // scenario.BYTES_PER_TICK


def test_tick_count_limit_fits_the_measured_bytes_per_tick():
    """The budget is the measured peak per tick times the limit: a run of a 3-axis gantry holds its RunResult's
    arrays, 504 B per tick (qpos, qvel, ctrl, per-axis signals), below the 640 B peak the limit is set from."""
    from tmc_mujoco.sim.run import run

    r = run(scenario.from_dict({**_data(), "model": str(models_dir() / "cartesian3.xml"), "control_period": 0.001,
                                "duration": 1.0, "axes": {n: {"joint": n, "initial": [0.0, 0.0],
                                                              "reference": [[0.0, 0.0]]} for n in ("x", "y", "z")}}))
    stored = r.qpos.nbytes + r.qvel.nbytes + r.ctrl.nbytes + r.time.nbytes
    stored += sum(a.nbytes for tr in r.axes.values() for a in (tr.position, tr.velocity, tr.control, tr.reference))
    assert stored / r.time.size <= scenario.BYTES_PER_TICK


def test_duration_between_ticks_is_refused_in_a_scenario_file(tmp_path, capsys):
    """1.0 s at 0.3 s silently ran 0.9 s."""
    p = tmp_path / "s.toml"
    p.write_text(f'model = "{PAPER}"\nduration = 1.0\ncontrol_period = 0.3\n'
                 '[axes.x]\ninitial = [0.0, 0.0]\nreference = [[0.0, 1.0]]\n')
    out = tmp_path / "o.json"
    assert cli.main(["simulate", str(p), "--no-rrd", "--summary", str(out)]) == 2
    assert capsys.readouterr().err == (f"tmc-mujoco: error: {p}: duration: 1.0 s is not on a control tick "
                                       "(control_period = 0.3 s); nearest ticks: 0.9 s and 1.2 s\n")
    assert not out.exists()
    # A program's run length (move: T_sync + margin) is still rounded by the run, as before.
    assert scenario.from_dict(_data(duration=1.0, control_period=0.3)).duration == 1.0


@pytest.mark.parametrize(("table", "message"), [
    ("[mismatch]\na = 1e308", "mismatch.a[0]: expected a number in [-10.0, 10.0], got 1e+308"),
    ("[mismatch]\na = [-1e308, 1.0]", "mismatch.a[0]: expected a number in [-10.0, 10.0], got -1e+308"),
    ("[mismatch]\nb = [0.5, 11.0]", "mismatch.b[1]: expected a number in [0.1, 10.0], got 11.0"),
    ("[disturbance]\namplitude = 1.0\nstart = 0.1\nduration = [0.0005, 0.01]",
     "disturbance.duration: expected at least the control period 0.001 s (a shorter pulse may fall between two "
     "ticks and vanish), got 0.0005 s"),
])
def test_sweep_extremes_are_one_line_exit_2(tmp_path, capsys, table, message):
    p = tmp_path / "s.toml"
    p.write_text(f'base = "gantry"\nn_cases = 2\nseed = 0\nduration = 0.5\n[axes.x]\nposition = 0.0\n'
                 f'target = 0.1\n{table}\n')
    out = tmp_path / "o.csv"
    assert cli.main(["sweep", str(p), "--no-progress", "--out", str(out)]) == 2
    assert capsys.readouterr().err == f"tmc-mujoco: error: {p}: {message}\n"
    assert not out.exists()


def test_sweep_pulses_act_on_the_ticks_of_their_draw(tmp_path):
    """Draws are continuous, a case's scenario moves each edge to the first tick at or after it: the same ticks the
    run used before, so the physics of a case is unchanged; rows keep the drawn values."""
    p = tmp_path / "s.toml"
    p.write_text('base = "gantry"\nn_cases = 3\nseed = 4\nduration = 0.5\n[axes.x]\nposition = 0.0\ntarget = 0.1\n'
                 '[disturbance]\namplitude = 1.0\nstart = [0.1, 0.2]\nduration = [0.001, 0.002]\n')
    spec = sweep.load_spec(p)
    for k in range(3):
        scen, drawn = sweep.case_scenario(spec, k)
        d, dd = scen.disturbances[0], drawn["disturbances"]["x"]
        assert dd["start"] <= d.start < dd["start"] + 0.001 and dd["stop"] <= d.stop < dd["stop"] + 0.001
        assert d.stop - d.start >= 0.001 - 1e-12  # at least one tick: no pulse vanishes
