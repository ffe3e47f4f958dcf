"""An axis's input lives at its actuator's control address, not at the actuator's index.

Since MuJoCo 4 an actuator may take several inputs (a ``pid`` takes a position and a velocity setpoint), so with a
two-input actuator first, the motor of the slide is actuator 1 but its input is ``ctrl[2]``. The model is inline and
tiny: a hinge held by a pid servo (unrelated to the axis) and a damped slide driven by a motor.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tmc_mujoco import scenario as scen
from tmc_mujoco.errors import ModelError
from tmc_mujoco.sim import bare
from tmc_mujoco.sim.model import identify_axes, load_model
from tmc_mujoco.sim.run import run

GEAR = 3.0  # [N/ctrl]
MASS = 2.0  # [kg]
DAMPING = 1.0  # [N*s/m]

XML = f"""
<mujoco>
  <compiler autolimits="true"/>
  <option timestep="0.001" integrator="RK4"/>
  <default><geom size="0.1" contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="arm"><joint name="spin" type="hinge" axis="0 0 1"/><geom mass="1"/></body>
    <body name="cart" pos="1 0 0">
      <joint name="x" type="slide" axis="1 0 0" range="-2 2" damping="{DAMPING}"/><geom mass="{MASS}"/>
    </body>
  </worldbody>
  <actuator>
    <pid name="servo" joint="spin" kp="10" kv="1"/>
    <motor name="drive" joint="x" gear="{GEAR}" ctrlrange="-1 1"/>
  </actuator>
  <keyframe><key name="home"/></keyframe>
</mujoco>
"""


@pytest.fixture
def model_path(tmp_path):
    path = tmp_path / "two_input_first.xml"
    path.write_text(XML)
    return path


def test_this_mujoco_has_multi_input_actuators(model_path):
    m = load_model(model_path)
    assert (m.nactuator, m.nu) == (2, 3)  # nu counts inputs: 2 for the pid, 1 for the motor
    assert list(m.actuator_ctrlnum) == [2, 1] and list(m.actuator_ctrladr) == [0, 2]


def test_identification_gives_the_control_address(model_path):
    ax = identify_axes(load_model(model_path), ["x"])["x"]
    assert (ax.actuator_index, ax.ctrl_index) == (1, 2)
    assert ax.gear == GEAR and ax.mass == pytest.approx(MASS)


def test_the_ctrl_range_is_read_at_the_control_address():
    """``actuator_ctrlrange`` has one row per input; read at the actuator index (1) it would be the servo's
    unlimited velocity setpoint, and the axis would be refused for having no force limits."""
    xml = XML.replace('<pid name="servo" joint="spin" kp="10" kv="1"/>',
                      '<pid name="servo" joint="spin" kp="10" kv="1" ctrlrange="-7 7"/>')
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.actuator_ctrlrange.shape == (3, 2) and list(m.actuator_ctrllimited) == [True, False, True]
    ax = identify_axes(m, ["x"])["x"]
    assert ax.ctrl_range == (-1.0, 1.0)
    assert (ax.model.u_min, ax.model.u_max) == (-1.0, 1.0)


def test_a_two_input_actuator_on_the_axis_is_refused():
    xml = XML.replace('<pid name="servo" joint="spin"', '<pid name="servo" joint="x"').replace(
        f'<motor name="drive" joint="x" gear="{GEAR}" ctrlrange="-1 1"/>', "")
    with pytest.raises(ModelError, match=r"^actuator 'servo' on joint 'x' has a non-fixed gain"):
        identify_axes(mujoco.MjModel.from_xml_string(xml), ["x"])


def test_a_joint_without_actuator_lists_actuators_not_inputs(model_path):
    m = load_model(model_path)
    with pytest.raises(ModelError, match=r"^joint 'spin' is a hinge joint"):
        identify_axes(m, ["spin"])
    xml = XML.replace(f'<motor name="drive" joint="x" gear="{GEAR}" ctrlrange="-1 1"/>', "")
    with pytest.raises(ModelError, match=r"^joint 'x' has no actuator; actuators: servo$"):
        identify_axes(mujoco.MjModel.from_xml_string(xml), ["x"])


@pytest.mark.parametrize("mode", ["callback", "batched"])
def test_the_run_writes_the_axis_input_and_leaves_the_pid_alone(model_path, mode):
    sc = scen.from_dict({"model": model_path.name, "duration": 1.5,  # T* = 0.73 s
                         "axes": {"x": {"initial": [0.0, 0.0], "reference": [[0.0, 0.2]]}}}, model_path.parent)
    r = run(sc, mode=mode)
    x = r.axes["x"]
    assert r.ctrl.shape == (len(r.time), 3)
    np.testing.assert_array_equal(r.ctrl[:, 2], x.control + x.u_hold)
    assert not r.ctrl[:, :2].any()  # the servo's setpoints stay 0: the hinge is not driven
    assert np.abs(x.control).max() == 1.0  # a bang, so the motor did act
    assert not r.qpos[:, 0].any()  # and the arm did not move
    assert abs(x.position[-1] - 0.2) < 1e-6  # the move arrived


def test_callback_and_batched_runs_are_bitwise_equal_here_too(model_path):
    sc = scen.from_dict({"model": model_path.name, "duration": 1.0,
                         "axes": {"x": {"initial": [0.1, 0.0], "reference": [[0.0, -0.3], [0.5, 0.4]]}}},
                        model_path.parent)
    a, b = run(sc, mode="callback"), run(sc, mode="batched")
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)


def test_bare_stepping_holds_the_axis_input_at_its_address():
    """A vertical slide, so the hold is not 0: the benchmark's bare loops start from it, at the right address."""
    xml = XML.replace('axis="1 0 0"', 'axis="0 0 1"').replace('ctrlrange="-1 1"', 'ctrlrange="-20 20"')
    m = mujoco.MjModel.from_xml_string(xml)
    ids = identify_axes(m, ["x"])
    hold = ids["x"].hold
    assert hold == pytest.approx(MASS * 9.81 / GEAR)
    assert list(bare.fresh_data(m, ids).ctrl) == [0.0, 0.0, hold]

    from tmc_mujoco.control import make_controller

    def foreign(_m, _d):
        pass

    mujoco.set_mjcb_control(foreign)
    try:
        ctl = make_controller("exact", ids["x"].model, 0.001)
        ctl.set_target(0.1)
        assert bare.time_loop_control(m, ids, [ctl], n_ticks=5, n_sub=1) > 0.0
        assert bare.time_bare_steps(m, ids, 5) > 0.0
        assert mujoco.get_mjcb_control() is foreign  # set aside for the loops, then restored
    finally:
        mujoco.set_mjcb_control(None)
