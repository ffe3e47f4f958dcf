"""Tests of MJCF loading and axis identification (tmc_mujoco.sim.model) and of the bundled models."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from tmc_mujoco.errors import ModelError
from tmc_mujoco.resources import models_dir
from tmc_mujoco.sim.model import AxisIdentification, identify_axes, load_model

MODELS = models_dir()
CARTESIAN3 = MODELS / "cartesian3.xml"
PAPER_AXIS = MODELS / "paper_axis.xml"
G = 9.81  # MuJoCo's default |gravity| [m/s^2]

# Hand-written from the numbers in models/cartesian3.xml (not read from the code under test).
# Body masses [kg]: x carriage 12, y carriage 6, z ram + tool 2.5 + 0.5; armature [kg]: 0.05, 0.03, 0.02.
HAND_CARTESIAN3 = {
    "x": dict(mass=12 + 6 + 2.5 + 0.5 + 0.05, damping=20.0, ctrl=(-60.0, 60.0), hold=0.0, range=(-0.5, 0.5)),
    "y": dict(mass=6 + 2.5 + 0.5 + 0.03, damping=8.0, ctrl=(-40.0, 40.0), hold=0.0, range=(-0.4, 0.4)),
    # The armature adds inertia but no weight: the hold force is the carried body mass times g.
    "z": dict(mass=2.5 + 0.5 + 0.02, damping=4.0, ctrl=(-50.0, 50.0), hold=(2.5 + 0.5) * G, range=(-0.3, 0.3)),
}


def _xml(body: str, actuator: str = "", extra: str = "") -> str:
    return f"""
    <mujoco>
      <compiler autolimits="true"/>
      <option timestep="0.001" integrator="RK4"/>
      <default><geom type="box" size="0.05 0.05 0.05" contype="0" conaffinity="0"/></default>
      <worldbody>{body}</worldbody>
      <actuator>{actuator}</actuator>
      {extra}
    </mujoco>
    """


def _model(body: str, actuator: str = "", extra: str = "") -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(_xml(body, actuator, extra))


def _inertial(mass: float) -> str:
    return f'<inertial pos="0 0 0" mass="{mass}" diaginertia="0.001 0.001 0.001"/>'


# --- load_model -------------------------------------------------------------------------------------------------


def test_load_model_missing_file(tmp_path):
    path = tmp_path / "nope.xml"
    with pytest.raises(ModelError, match=r"^cannot load model '.*nope\.xml': file not found$"):
        load_model(path)


def test_load_model_compile_error_is_one_line(tmp_path):
    path = tmp_path / "bad.xml"
    path.write_text("<mujoco><worldbody><body><joint type='slide'/><geom size='x'/></body></worldbody></mujoco>")
    with pytest.raises(ModelError, match=r"^cannot load model '.*bad\.xml': ") as info:
        load_model(path)
    assert "\n" not in str(info.value)


def test_load_model_accepts_str():
    assert isinstance(load_model(str(CARTESIAN3)), mujoco.MjModel)


# --- identification of the bundled models -------------------------------------------------------------------------


def test_cartesian3_matches_hand_computation():
    axes = identify_axes(load_model(CARTESIAN3), ["x", "y", "z"])
    assert list(axes) == ["x", "y", "z"]
    for i, (name, hand) in enumerate(HAND_CARTESIAN3.items()):
        ax = axes[name]
        assert isinstance(ax, AxisIdentification)
        assert (ax.name, ax.joint) == (name, name)
        assert (ax.qpos_index, ax.dof_index, ax.actuator_index, ax.ctrl_index) == (i, i, i, i)
        assert ax.mass == pytest.approx(hand["mass"], rel=1e-14)
        assert ax.damping == hand["damping"]
        assert ax.gear == 1.0
        assert ax.ctrl_range == hand["ctrl"]
        assert ax.hold == pytest.approx(hand["hold"], rel=1e-14, abs=0.0)
        assert ax.joint_range == hand["range"]
        lo, hi = hand["ctrl"]
        assert ax.model.a == pytest.approx(-hand["damping"] / hand["mass"], rel=1e-14)
        assert ax.model.b == pytest.approx(1.0 / hand["mass"], rel=1e-14)
        assert ax.model.u_max == pytest.approx(hi - hand["hold"], rel=1e-14)
        assert ax.model.u_min == pytest.approx(lo - hand["hold"], rel=1e-14)
        assert ax.model.a < 0.0


def test_cartesian3_mass_matrix_is_diagonal_at_home_and_elsewhere():
    m = load_model(CARTESIAN3)
    d = mujoco.MjData(m)
    for qpos in ([0.0, 0.0, 0.0], [0.4, -0.3, 0.25], [-0.5, 0.4, -0.3]):
        mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
        d.qpos[:] = qpos
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        assert np.all(M[~np.eye(m.nv, dtype=bool)] == 0.0)


def test_cartesian3_mapping_renames_axes():
    axes = identify_axes(load_model(CARTESIAN3), {"lift": "z", "travel": "x"})
    assert list(axes) == ["lift", "travel"]
    assert axes["lift"].joint == "z" and axes["lift"].dof_index == 2
    assert axes["travel"].joint == "x" and axes["travel"].hold == 0.0


def test_paper_axis_is_exactly_the_paper_example():
    (ax,) = identify_axes(load_model(PAPER_AXIS), ["x"]).values()
    assert ax.model.a == 1.0
    assert ax.model.b == 2.0
    assert ax.model.u_max == 3.0
    assert ax.model.u_min == -3.0
    assert ax.hold == 0.0
    assert ax.joint_range is None
    assert (ax.mass, ax.damping, ax.gear) == (0.5, -0.5, 1.0)


def test_u_ctrl_conversion():
    z = identify_axes(load_model(CARTESIAN3), ["z"])["z"]
    assert z.ctrl_of_u(z.model.u_max) == pytest.approx(50.0, rel=1e-15)
    assert z.ctrl_of_u(z.model.u_min) == pytest.approx(-50.0, rel=1e-15)
    assert z.u_of_ctrl(z.hold) == 0.0


# --- physics of the bundled models ----------------------------------------------------------------------------------


@pytest.mark.parametrize("path", sorted(MODELS.glob("*.xml")), ids=lambda p: p.name)
def test_every_model_steps_one_second_without_warnings(path):
    m = load_model(path)
    d = mujoco.MjData(m)
    if m.nkey:
        mujoco.mj_resetDataKeyframe(m, d, 0)
    rng = np.random.default_rng(0)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    steps = round(1.0 / m.opt.timestep)
    for k in range(steps):
        if k % 50 == 0:  # a new random in-range input every 50 ms
            d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning), [(i, w.number) for i, w in enumerate(d.warning) if w.number]
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))


def test_hold_keeps_the_vertical_axis_static():
    m = load_model(CARTESIAN3)
    axes = identify_axes(m, ["x", "y", "z"])
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
    for ax in axes.values():
        d.ctrl[ax.ctrl_index] = ax.hold
    for _ in range(1000):
        mujoco.mj_step(m, d)
    assert np.max(np.abs(d.qvel)) < 1e-9
    assert np.max(np.abs(d.qpos)) < 1e-9


def test_zero_ctrl_lets_the_vertical_axis_fall():
    # Guards the sign of the hold: without it z must move down.
    m = load_model(CARTESIAN3)
    d = mujoco.MjData(m)
    for _ in range(100):
        mujoco.mj_step(m, d)
    assert d.qvel[2] < -0.5


def _closed_form(a: float, acc: float, t: float) -> tuple[float, float]:
    """Position and velocity from rest under constant acceleration input ``acc`` = b*u."""
    ex = math.expm1(a * t)
    return acc * (ex - a * t) / a**2, acc * ex / a


@pytest.mark.parametrize(("name", "u"), [("x", 30.0), ("x", -45.0), ("y", 20.0), ("y", -30.0), ("z", 5.0), ("z", -8.0)])
def test_constant_input_matches_closed_form(name, u):
    m = load_model(CARTESIAN3)
    axes = identify_axes(m, ["x", "y", "z"])
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
    for ax in axes.values():
        d.ctrl[ax.ctrl_index] = ax.ctrl_of_u(u if ax.name == name else 0.0)
    steps = 500  # 0.5 s at 1 ms
    for _ in range(steps):
        mujoco.mj_step(m, d)
    ax = axes[name]
    # sliding from rest in u's direction (|u| beats the friction): Coulomb's friction is the constant input offset
    # frictionloss/gear against the motion
    assert abs(u) > ax.frictionloss / abs(ax.gear)
    x1, x2 = _closed_form(ax.model.a, ax.model.b * (u - math.copysign(ax.frictionloss / abs(ax.gear), u)),
                          steps * m.opt.timestep)
    lo, hi = ax.joint_range
    assert lo < d.qpos[ax.qpos_index] < hi  # the joint limit must not interfere with the check
    assert d.qvel[ax.dof_index] == pytest.approx(x2, abs=1e-12)
    assert d.qpos[ax.qpos_index] == pytest.approx(x1, abs=1e-12)
    others = [a.dof_index for a in axes.values() if a.name != name]
    assert np.max(np.abs(d.qvel[others])) < 1e-9  # decoupled: the other axes stay at rest


def test_paper_axis_matches_closed_form():
    m = load_model(PAPER_AXIS)
    d = mujoco.MjData(m)
    d.ctrl[0] = -3.0
    for _ in range(500):
        mujoco.mj_step(m, d)
    x1, x2 = _closed_form(1.0, 2.0 * -3.0, 0.5)
    assert d.qvel[0] == pytest.approx(x2, abs=1e-12)
    assert d.qpos[0] == pytest.approx(x1, abs=1e-12)


# --- identification of inline models: gravity, gears, limits -----------------------------------------------------


@pytest.mark.parametrize(("axis", "gear"), [("0 0 1", 1.0), ("0 0 1", 2.0), ("0 0 -1", 1.0), ("0 0 1", -4.0)])
def test_hold_sign_and_gear(axis, gear):
    mass = 1.5
    m = _model(
        f'<body><joint name="q" type="slide" axis="{axis}" damping="1"/>{_inertial(mass)}<geom/></body>',
        f'<motor joint="q" gear="{gear}" ctrlrange="-20 20"/>',
    )
    ax = identify_axes(m, ["q"], keyframe=None)["q"]
    up = 1.0 if axis == "0 0 1" else -1.0
    assert ax.hold == pytest.approx(up * mass * G / gear, rel=1e-14)
    assert ax.gear == gear
    assert ax.model.b == pytest.approx(gear / mass, rel=1e-14)
    d = mujoco.MjData(m)
    d.ctrl[0] = ax.hold
    for _ in range(1000):
        mujoco.mj_step(m, d)
    assert abs(d.qvel[0]) < 1e-9


def test_tilted_vertical_axis_hold():
    # A slide at 60 deg from vertical carries g*cos(60 deg) along the joint.
    c, s = math.cos(math.radians(60)), math.sin(math.radians(60))
    m = _model(
        f'<body><joint name="q" type="slide" axis="{s} 0 {c}"/>{_inertial(2.0)}<geom/></body>',
        '<motor joint="q" ctrlrange="-20 20"/>',
    )
    ax = identify_axes(m, ["q"], keyframe=None)["q"]
    assert ax.hold == pytest.approx(2.0 * G * c, rel=1e-12)


def test_force_limits_intersect_in_ctrl_units():
    # ctrlrange +-10; forcerange +-6 clamps gain*ctrl (before the gear); actuatorfrcrange +-8 clamps gear*force.
    body = (
        '<body><joint name="q" type="slide" axis="1 0 0" actuatorfrcrange="-8 8"/>' + _inertial(1.0) + "<geom/></body>"
    )
    m = _model(body, '<motor joint="q" gear="2" ctrlrange="-10 10" forcerange="-6 6"/>')
    ax = identify_axes(m, ["q"], keyframe=None)["q"]
    assert ax.ctrl_range == (-4.0, 4.0)
    # MuJoCo agrees: a ctrl beyond the range produces the joint force of the range's end.
    d = mujoco.MjData(m)
    d.ctrl[0] = 9.0
    mujoco.mj_forward(m, d)
    assert d.qfrc_actuator[0] == pytest.approx(ax.gear * ax.ctrl_range[1])


def test_forcerange_alone_is_a_force_limit():
    m = _model(
        '<body><joint name="q" type="slide" axis="1 0 0"/>' + _inertial(1.0) + "<geom/></body>",
        '<motor joint="q" gear="0.5" forcerange="-3 5"/>',
    )
    ax = identify_axes(m, ["q"], keyframe=None)["q"]
    assert ax.ctrl_range == (-3.0, 5.0)
    assert (ax.model.u_min, ax.model.u_max) == (-3.0, 5.0)


# --- refusals -------------------------------------------------------------------------------------------------------


def test_unknown_joint_lists_joints():
    with pytest.raises(ModelError, match=r"^joint 'q' not found; joints: x, y, z$"):
        identify_axes(load_model(CARTESIAN3), ["x", "q"])


def test_unknown_keyframe_lists_keyframes():
    with pytest.raises(ModelError, match=r"^keyframe 'park' not found; keyframes: home$"):
        identify_axes(load_model(CARTESIAN3), ["x"], keyframe="park")


def test_coupled_axes_are_refused():
    # The second slide is tilted 45 deg in the plane of the first: M_01 = m2*cos(45 deg) != 0.
    body = (
        '<body><joint name="a" type="slide" axis="1 0 0"/>' + _inertial(1.0) + "<geom/>"
        '<body><joint name="b" type="slide" axis="1 1 0"/>' + _inertial(1.0) + "<geom/></body></body>"
    )
    m = _model(body, '<motor joint="a" ctrlrange="-1 1"/><motor joint="b" ctrlrange="-1 1"/>')
    with pytest.raises(ModelError, match=r"joints 'a' and 'b' are coupled by the mass matrix"):
        identify_axes(m, ["a", "b"], keyframe=None)
    # Alone, 'a' still carries the free slide 'b', which moves under a's force: refused too.
    with pytest.raises(ModelError, match=r"^joints 'a' and 'b' are coupled by the mass matrix at qpos0: M\[0,1\] = "
                                         r"0\.7071.*'b' is a slide joint, not selected"):
        identify_axes(m, ["a"], keyframe=None)


def test_hinge_joint_is_refused():
    m = _model(
        '<body><joint name="h" type="hinge" axis="0 0 1"/>' + _inertial(1.0) + "<geom/></body>",
        '<motor joint="h" ctrlrange="-1 1"/>',
    )
    with pytest.raises(ModelError, match=r"^joint 'h' is a hinge joint, not a slide joint$"):
        identify_axes(m, ["h"], keyframe=None)


def test_joint_without_actuator_is_refused():
    body = (
        '<body><joint name="a" type="slide" axis="1 0 0"/>' + _inertial(1.0) + "<geom/>"
        '<body><joint name="b" type="slide" axis="0 1 0"/>' + _inertial(1.0) + "<geom/></body></body>"
    )
    m = _model(body, '<motor name="ma" joint="a" ctrlrange="-1 1"/>')
    with pytest.raises(ModelError, match=r"^joint 'b' has no actuator; actuators: ma$"):
        identify_axes(m, ["a", "b"], keyframe=None)


def test_actuator_without_force_limits_is_refused():
    m = _model(
        '<body><joint name="q" type="slide" axis="1 0 0"/>' + _inertial(1.0) + "<geom/></body>", '<motor joint="q"/>'
    )
    with pytest.raises(ModelError, match=r"joint 'q' has no force limits"):
        identify_axes(m, ["q"], keyframe=None)


def test_two_actuators_on_one_joint_are_refused():
    m = _model(
        '<body><joint name="q" type="slide" axis="1 0 0"/>' + _inertial(1.0) + "<geom/></body>",
        '<motor name="m1" joint="q" ctrlrange="-1 1"/><motor name="m2" joint="q" ctrlrange="-1 1"/>',
    )
    with pytest.raises(ModelError, match=r"^joint 'q' is driven by 2 actuators \(m1, m2\); exactly one expected$"):
        identify_axes(m, ["q"], keyframe=None)


def test_position_actuator_is_refused():
    m = _model(
        '<body><joint name="q" type="slide" axis="1 0 0"/>' + _inertial(1.0) + "<geom/></body>",
        '<position name="p" joint="q" kp="10" ctrlrange="-1 1"/>',
    )
    with pytest.raises(ModelError, match=r"actuator 'p' on joint 'q' has a bias"):
        identify_axes(m, ["q"], keyframe=None)


@pytest.mark.parametrize("attr", ['stiffness="3"', 'frictionloss="0.5"'])
def test_spring_and_friction_are_refused(attr):
    m = _model(
        f'<body><joint name="q" type="slide" axis="1 0 0" {attr}/>' + _inertial(1.0) + "<geom/></body>",
        '<motor joint="q" ctrlrange="-1 1"/>',
    )
    with pytest.raises(ModelError, match=r"^joint 'q' has (stiffness|frictionloss) "):
        identify_axes(m, ["q"], keyframe=None)


def test_axis_that_cannot_be_held_is_refused():
    # 3 kg * 9.81 m/s^2 = 29.43 N > 20 N.
    m = _model(
        '<body><joint name="z" type="slide" axis="0 0 1"/>' + _inertial(3.0) + "<geom/></body>",
        '<motor name="mz" joint="z" ctrlrange="-20 20"/>',
    )
    with pytest.raises(ModelError, match=r"^joint 'z' cannot be held at rest against gravity: hold ctrl 29\.43"):
        identify_axes(m, ["z"], keyframe=None)


def test_joint_selected_twice_is_refused():
    with pytest.raises(ModelError, match=r"joint 'x' is selected twice"):
        identify_axes(load_model(CARTESIAN3), {"a": "x", "b": "x"})


def test_keyframe_ctrl_does_not_change_the_hold():
    body = '<body><joint name="z" type="slide" axis="0 0 1"/>' + _inertial(1.0) + "<geom/></body>"
    m = _model(body, '<motor joint="z" ctrlrange="-20 20"/>', '<keyframe><key name="home" ctrl="7"/></keyframe>')
    assert identify_axes(m, ["z"])["z"].hold == pytest.approx(G, rel=1e-14)


# --- the joint-range check every caller shares ------------------------------------------------------------------


def test_outside_range_of_a_position_and_of_an_interval():
    ids = identify_axes(load_model(CARTESIAN3), ["x"])
    x = ids["x"]
    assert x.joint_range == (-0.5, 0.5)
    for inside in (-0.5, 0.0, 0.5):
        assert x.outside_range(inside) is None
    assert x.outside_range(-0.5, 0.5) is None
    expected = "outside joint 'x' range [-0.5, 0.5] m"
    assert x.outside_range(0.5000001) == expected
    assert x.outside_range(float("nan")) == expected  # NaN is never within
    assert x.outside_range(-0.6, 0.0) == x.outside_range(0.0, 0.6) == expected


def test_an_unlimited_joint_has_no_range_to_be_outside():
    m = _model('<body><joint name="q" type="slide" axis="1 0 0"/><geom mass="1"/></body>',
               '<motor joint="q" ctrlrange="-1 1"/>')
    q = identify_axes(m, ["q"], keyframe=None)["q"]
    assert q.joint_range is None and q.outside_range(1e300) is None
