"""Joint limits and contacts: a run never reports a move a limit or a contact shaped, and a start that cannot stop
inside the range is refused before anything runs. Hand-built single-slide models (1 kg, no damping, |F| <= 1 N)."""

from __future__ import annotations

import math
import re

import pytest

from tmc_mujoco.errors import RunFailed, ScenarioError
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.resources import models_dir
from tmc_mujoco.scenario import from_dict
from tmc_mujoco.sim.run import run

G = 9.81


def _slide(tmp_path, joint: str = 'range="-0.5 0.5"', extra: str = "") -> str:
    xml = f"""<mujoco>
      <option timestep="0.001" integrator="RK4"/>
      <worldbody>
        <body name="cart"><joint name="x" type="slide" axis="1 0 0" {joint}/>
          <geom name="cart" type="box" size="0.1 0.1 0.05" mass="1"/></body>
        {extra}
      </worldbody>
      <actuator><motor joint="x" ctrlrange="-1 1"/></actuator>
    </mujoco>"""
    path = tmp_path / "m.xml"
    path.write_text(xml)
    return str(path)


def _scenario(model, initial, target, duration=2.0, period=0.001, **more):
    return from_dict({"model": model, "duration": duration, "control_period": period, "controller": "exact",
                      "axes": {"x": {"joint": "x", "initial": list(initial), "reference": [[0.0, target]]}}, **more})


def test_the_gantry_start_that_cannot_stop_inside_the_range_is_refused():
    # x of the bundled gantry at 0.48 m moving at 0.6 m/s toward its limit 0.5 m: the strongest braking is the
    # 60 N drive plus 2 N friction plus 20 N*s/m * 0.6 m/s on 21.05 kg, so it needs at least
    # 0.6^2 / (2 * 74/21.05) = 0.0512 m and at most 0.6^2 / (2 * 62/21.05) = 0.0611 m (by hand).
    sc = from_dict({"model": str(models_dir() / "cartesian3.xml"), "duration": 2.0, "control_period": 0.001,
                    "axes": {"x": {"joint": "x", "initial": [0.48, 0.6], "reference": [[0.0, 0.0]]}}})
    with pytest.raises(ScenarioError, match=r"axes.x.initial: from 0.48 m at 0.6 m/s axis 'x' cannot stop") as exc:
        run(sc)
    reached = float(re.search(r"reaches ([0-9.]+) m", str(exc.value)).group(1))
    assert 0.48 + 0.0512 <= reached <= 0.48 + 0.0611


def test_a_start_far_too_fast_is_refused(tmp_path):
    with pytest.raises(ScenarioError, match="cannot stop inside joint 'x' range"):
        run(_scenario(_slide(tmp_path), (0.0, 1e6), 0.0))


def test_a_start_that_can_stop_runs(tmp_path):
    # From 0.2 m at 0.5 m/s toward the limit, braking at 1 m/s^2 stops at 0.2 + 0.125 = 0.325 m < 0.5 m.
    assert run_metrics(run(_scenario(_slide(tmp_path), (0.2, 0.5), 0.0, duration=3.0)))["x"][0].arrival_time


def test_the_margin_narrows_the_range_for_targets(tmp_path):
    model = _slide(tmp_path, 'range="-0.5 0.5" margin="0.2"')
    with pytest.raises(ScenarioError, match=r"0.4 m is outside joint 'x' range \[-0.5, 0.5\] m less its margin 0.2"):
        run(_scenario(model, (0.0, 0.0), 0.4))
    # 0.25 m stays 0.05 m clear of the margin: T* = 2*sqrt(0.25) = 1 s at +-1 m/s^2.
    mm = run_metrics(run(_scenario(model, (0.0, 0.0), 0.25)))["x"][0]
    assert mm.arrival_time == pytest.approx(1.0, abs=2e-3)


@pytest.mark.parametrize("mode", ["callback", "batched"])
def test_a_load_that_pushes_the_axis_into_its_limit_fails_the_run(tmp_path, mode):
    # A load of 3 (units of u) pushes the cart from rest at 0 toward +0.5 m; the input adds between -1 and +1, so
    # the acceleration is within [2, 4] m/s^2 and the limit is reached between sqrt(2*0.5/4) and sqrt(2*0.5/2) s.
    sc = _scenario(_slide(tmp_path), (0.0, 0.0), 0.0,
                   disturbances=[{"axis": "x", "start": 0.0, "stop": 2.0, "amplitude": 3.0}])
    with pytest.raises(RunFailed, match=r"axis 'x' \(joint 'x'\) reached its joint limit at 0.5") as exc:
        run(sc, mode=mode)
    t = float(re.search(r"at t = ([0-9.]+) s", str(exc.value)).group(1))
    assert math.sqrt(0.25) <= t <= math.sqrt(0.5) + 1e-3


def test_a_path_waypoint_outside_the_range_is_refused():
    sc = from_dict({"model": str(models_dir() / "cartesian3.xml"), "duration": 3.0, "control_period": 0.001,
                    "axes": {n: {"joint": n} for n in "xyz"},
                    "path": {"waypoints": [[0.0, 0.0, 0.0], [0.6, 0.1, 0.0], [0.1, 0.1, 0.0]]}})
    with pytest.raises(ScenarioError, match=r"path.waypoints\[1\]: x = 0.6 m is outside joint 'x' range"):
        run(sc)


@pytest.mark.parametrize("mode", ["callback", "batched"])
def test_a_contact_between_ticks_fails_the_run_when_it_happens(tmp_path, mode):
    # A ball (radius 0.05 m) dropped from 0.029 m above the cart's top reaches it at sqrt(2*0.029/9.81) = 0.0769 s,
    # inside the control period 0 .. 0.05 .. 0.1 s.
    ball = ('<body name="ball" pos="0 0 0.129"><freejoint/>'
            '<geom name="ball" type="sphere" size="0.05" mass="0.1"/></body>')
    sc = _scenario(_slide(tmp_path, extra=ball), (0.0, 0.0), 0.0, duration=0.5, period=0.05)
    with pytest.raises(RunFailed, match="a contact between geoms") as exc:
        run(sc, mode=mode)
    t = float(re.search(r"at t = ([0-9.]+) s", str(exc.value)).group(1))
    assert math.sqrt(2 * 0.029 / G) <= t <= math.sqrt(2 * 0.029 / G) + 2e-3
