"""A run that failed is never reported: MuJoCo's warnings and contacts on an axis fail it (tmc_mujoco.sim.health).

Exit code 3, one line, nothing written, no MUJOCO_LOG.TXT, MuJoCo's warning handler restored.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tmc_mujoco.cli import main
from tmc_mujoco.errors import RunFailed
from tmc_mujoco.scenario import from_dict
from tmc_mujoco.sim.run import MODES, run


def _paper_pushed(duration: float) -> dict:
    # a = 1, b = 2, u_max = 3: the band is |x2| < u_max*b/a = 6 m/s. A load of 50 units of u for 0.2 s adds
    # 2*50*0.2 = 20 m/s, far outside it: from there x2 - 6 grows like e^t whatever the input, and MuJoCo resets
    # the state when |qpos| passes 1e10 m, after about ln(1e10/20) = 20 s.
    return {"model": "paper_axis", "duration": duration, "axes": {"x": {"reference": [[0.0, 1.0]]}},
            "disturbances": [{"axis": "x", "start": 0.5, "stop": 0.7, "amplitude": 50.0}]}


def _gantry_pulse() -> dict:
    # 1e12 N on x's 21.05 kg: |qacc| = 4.8e10 m/s^2 > 1e10, MuJoCo's limit, at the first step of the pulse.
    return {"model": "cartesian3", "duration": 1.0, "axes": {"x": {"reference": [[0.0, 0.3]]}},
            "disturbances": [{"axis": "x", "start": 0.5, "stop": 0.51, "amplitude": 1e12}]}


@pytest.fixture
def handler_kept():
    """A warning handler of the embedding program's own: the run must put it back."""
    seen: list[str] = []
    mujoco.set_mju_user_warning(seen.append)
    yield seen
    assert mujoco.get_mju_user_warning() is not None
    mujoco.set_mju_user_warning(None)


@pytest.mark.parametrize("mode", MODES)
def test_unstable_axis_pushed_out_of_its_band_fails(mode, handler_kept, capfd):
    with pytest.raises(RunFailed, match=r"^run failed at t = 2\d\.\d+ s: the position diverged and MuJoCo reset the "
                                        r"state \(mjWARN_BADQPOS: Nan, Inf or huge value in QPOS at DOF 0\. "):
        run(from_dict(_paper_pushed(30.0)), mode=mode)
    assert handler_kept == []  # the run's handler got MuJoCo's message, the program's did not
    assert capfd.readouterr().err == ""


def test_the_same_push_on_a_shorter_run_is_not_a_failure():
    # Before the reset the run is a valid, if unsuccessful, run: the state is far outside the band, not arrived.
    result = run(from_dict(_paper_pushed(10.0)), mode="batched")
    x = result.axes["x"].position
    assert np.all(np.isfinite(x)) and x[-1] > 1e4


@pytest.mark.parametrize("mode", MODES)
def test_huge_pulse_on_the_gantry_fails_at_the_pulse(mode):
    with pytest.raises(RunFailed, match=r"^run failed at t = 0\.501 s: the acceleration diverged and MuJoCo reset the "
                                        r"state \(mjWARN_BADQACC: .* Time = 0\.5000\.\)$"):
        run(from_dict(_gantry_pulse()), mode=mode)


def _write_toml(path, data: dict) -> None:
    """A scenario dict of this file as TOML (flat tables only)."""
    lines = [f'model = "{data["model"]}"', f'duration = {data["duration"]!r}']
    for name, ax in data["axes"].items():
        lines += [f"[axes.{name}]", f"reference = {ax['reference']!r}"]
    for d in data.get("disturbances", []):
        lines += ["[[disturbances]]"] + [f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v!r}" for k, v in d.items()]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize(("case", "mode"), [("paper", "callback"), ("paper", "batched"), ("gantry", "callback"),
                                            ("gantry", "batched")])
def test_cli_exit_3_one_line_nothing_written_no_log(tmp_path, monkeypatch, capfd, case, mode):
    monkeypatch.chdir(tmp_path)
    _write_toml(tmp_path / "s.toml", _paper_pushed(30.0) if case == "paper" else _gantry_pulse())
    assert main(["simulate", "s.toml", "--mode", mode]) == 3  # outputs default to out/ in the working directory
    err = capfd.readouterr().err
    assert err.startswith("tmc-mujoco: error: run failed at t = ") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]  # no out/, no MUJOCO_LOG.TXT


# --- contacts ------------------------------------------------------------------------------------------------------


def _wall_model(tmp_path, wall_x: float):
    """A 1 kg cart on slide x (colliding geom) and a fixed wall at ``wall_x`` [m]."""
    xml = f"""
    <mujoco>
      <option timestep="0.001" integrator="RK4"/>
      <worldbody>
        <geom name="wall" type="box" size="0.01 0.2 0.2" pos="{wall_x} 0 0"/>
        <body name="cart">
          <joint name="x" type="slide" axis="1 0 0"/>
          <geom name="cart" type="box" size="0.05 0.05 0.05" mass="1"/>
        </body>
      </worldbody>
      <actuator><motor joint="x" ctrlrange="-10 10"/></actuator>
    </mujoco>"""
    (tmp_path / "wall.xml").write_text(xml)
    return from_dict({"model": "wall.xml", "duration": 1.5, "axes": {"x": {"reference": [[0.0, 0.5]]}}}, tmp_path)


@pytest.mark.parametrize("mode", MODES)
def test_contact_on_the_axis_fails_the_run(tmp_path, mode):
    # The cart's face reaches the wall's at x = 0.3 - 0.01 - 0.05 = 0.24 m, before the 0.5 m target.
    with pytest.raises(RunFailed, match=r"^run failed at t = 0\.\d+ s: a contact between geoms 'wall' and 'cart' acts "
                                        r"on axis 'x' \(joint 'x'\); the axis equations have no contact forces$"):
        run(_wall_model(tmp_path, 0.3), mode=mode)


def test_contact_that_never_happens_is_no_failure_and_both_modes_agree(tmp_path):
    scenario = _wall_model(tmp_path, 5.0)
    a, b = run(scenario, mode="callback"), run(scenario, mode="batched")
    assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.ctrl, b.ctrl)
    assert abs(a.axes["x"].position[-1] - 0.5) < 1e-9
