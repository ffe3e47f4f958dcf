"""Models whose numbers say one thing and whose flags another: identified as MuJoCo steps them, or refused.

Each model is a single slide of hand-chosen numbers; the expected identification and minimum times are solved by
hand (a double integrator: distance d with accelerations A1 then A2 takes T = v/A1 + v/A2, v = sqrt(2d/(1/A1 +
1/A2))).
"""

from __future__ import annotations

import math

import mujoco
import pytest

from tmc_mujoco.errors import ModelError
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.scenario import from_dict
from tmc_mujoco.sim.model import identify_axes
from tmc_mujoco.sim.run import run


def _model(tmp_path, joint: str, *, flags: str = "", body: str = "", axis: str = "1 0 0", motor: str = "") -> str:
    xml = f"""<mujoco>
      <option timestep="0.001" integrator="RK4" {"" if "gravcomp" in body else 'gravity="0 0 0"'}>{flags}</option>
      <worldbody><body {body}><joint name="x" type="slide" axis="{axis}" {joint}/>
        <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody>
      <actuator><motor joint="x" {motor or 'ctrlrange="-1 1"'}/></actuator>
    </mujoco>"""
    path = tmp_path / "m.xml"
    path.write_text(xml)
    return str(path)


def _arrival(path: str, target: float, duration: float = 3.0) -> tuple[float, float]:
    sc = from_dict({"model": path, "duration": duration, "control_period": 0.001, "controller": "exact",
                    "axes": {"x": {"joint": "x", "initial": [0.0, 0.0], "reference": [[0.0, target]]}}})
    mm = run_metrics(run(sc))["x"][0]
    return mm.arrival_time, mm.analytic_time


@pytest.mark.parametrize("flag", ['<flag damper="disable"/>', ""])
def test_disabled_damper_is_identified_as_no_damping(tmp_path, flag):
    path = _model(tmp_path, 'damping="3"', flags=flag)
    a = identify_axes(mujoco.MjModel.from_xml_path(path), ["x"])["x"].model.a
    # 3 N*s/m on 1 kg: a = -3 1/s, unless the flag switches the damper off.
    assert a == (0.0 if flag else -3.0)
    if flag:  # the run arrives at the double integrator's T* = 2 s (1 m at +-1 m/s^2)
        arrival, t_star = _arrival(path, 1.0)
        assert t_star == pytest.approx(2.0, abs=1e-9) and arrival == pytest.approx(2.0, abs=2e-3)


@pytest.mark.parametrize("flag", ['<flag frictionloss="disable"/>', '<flag constraint="disable"/>'])
def test_disabled_friction_is_identified_as_none_and_runs(tmp_path, flag):
    # Without the flag this frictionloss needs noslip (refused); with it the friction does not act at all.
    path = _model(tmp_path, 'frictionloss="0.5"', flags=flag)
    ident = identify_axes(mujoco.MjModel.from_xml_path(path), ["x"])["x"]
    assert ident.frictionloss == 0.0 and ident.model.coulomb == 0.0
    arrival, t_star = _arrival(path, 1.0)
    assert t_star == pytest.approx(2.0, abs=1e-9) and arrival == pytest.approx(2.0, abs=2e-3)


def test_friction_without_the_flag_is_still_refused_without_noslip(tmp_path):
    with pytest.raises(ModelError, match="noslip_iterations 0"):
        identify_axes(mujoco.MjModel.from_xml_path(_model(tmp_path, 'frictionloss="0.5"')), ["x"])


def test_gravity_compensation_through_the_actuator_takes_its_share_of_actuatorfrcrange(tmp_path):
    # Vertical, 1 kg, fully compensated (9.81 N up) through the actuator, whose joint force is clamped to +-20 N:
    # the motor has 20 - 9.81 N up and 20 + 9.81 N down, and needs no hold.
    path = _model(tmp_path, 'actuatorgravcomp="true" actuatorfrcrange="-20 20"', body='gravcomp="1"',
                  axis="0 0 1", motor='ctrlrange="-100 100"')
    ident = identify_axes(mujoco.MjModel.from_xml_path(path), ["x"])["x"]
    assert ident.hold == pytest.approx(0.0, abs=1e-12)
    assert ident.model.u_max == pytest.approx(20 - 9.81, rel=1e-12)
    assert ident.model.u_min == pytest.approx(-20 - 9.81, rel=1e-12)
    a1, a2 = 20 - 9.81, 20 + 9.81
    v = math.sqrt(2 * 0.1 / (1 / a1 + 1 / a2))
    arrival, t_star = _arrival(path, 0.1, duration=1.0)
    assert t_star == pytest.approx(v / a1 + v / a2, rel=1e-9)
    assert arrival == pytest.approx(v / a1 + v / a2, abs=2e-3)


def test_gravity_compensation_beyond_actuatorfrcrange_is_refused(tmp_path):
    path = _model(tmp_path, 'actuatorgravcomp="true" actuatorfrcrange="-5 5"', body='gravcomp="1"', axis="0 0 1",
                  motor='ctrlrange="-100 100"')
    with pytest.raises(ModelError, match=r"actuatorgravcomp\) 9.81 N is outside its actuatorfrcrange \[-5.0, 5.0\]"):
        identify_axes(mujoco.MjModel.from_xml_path(path), ["x"])


def test_disabled_actuation_is_refused(tmp_path):
    path = _model(tmp_path, "", flags='<flag actuation="disable"/>')
    with pytest.raises(ModelError, match="disables actuation"):
        identify_axes(mujoco.MjModel.from_xml_path(path), ["x"])


def test_a_nul_in_a_joint_name_is_refused_not_cut_short(tmp_path):
    m = mujoco.MjModel.from_xml_path(_model(tmp_path, ""))
    with pytest.raises(ModelError, match=r"joint name 'x\\x00y' contains a NUL character; joints: x"):
        identify_axes(m, {"x": "x\0y"})
