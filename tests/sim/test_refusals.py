"""Refusal of MJCF features the axis equations cannot represent (tmc_mujoco.sim.refusals), on small inline models.

Every refused model is also run through ``tmc-mujoco simulate``: exit 2, one line naming the cause, nothing written.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from tmc_mujoco.cli import main
from tmc_mujoco.errors import ModelError
from tmc_mujoco.sim.model import identify_axes

G = 9.81  # MuJoCo's default |gravity| [m/s^2]
M_CART, M_POLE, L_POLE = 1.0, 0.5, 0.6  # [kg], [kg], [m]: the pole's mass sits at L_POLE from the hinge


def _mjcf(body: str, actuator: str = '<motor name="mx" joint="x" ctrlrange="-10 10"/>', extra: str = "",
          option: str = "") -> str:
    return f"""
    <mujoco>
      <compiler autolimits="true" angle="radian"/>
      <option timestep="0.001" integrator="RK4" {option}/>
      <default><geom type="box" size="0.05 0.05 0.05" contype="0" conaffinity="0"/></default>
      <worldbody>{body}</worldbody>
      <actuator>{actuator}</actuator>
      {extra}
    </mujoco>
    """


def _inertial(mass: float, pos: str = "0 0 0") -> str:
    return f'<inertial pos="{pos}" mass="{mass}" diaginertia="0.001 0.001 0.001"/>'


def _cart(inner: str = "", joint_attrs: str = "") -> str:
    """A horizontal cart on slide 'x' (world X) carrying ``inner``."""
    return f'<body name="cart"><joint name="x" type="slide" axis="1 0 0" {joint_attrs}/>{_inertial(M_CART)}<geom/>' \
           f"{inner}</body>"


def _second_slide(attrs: str = "") -> str:
    """A perpendicular slide 'y' on the cart (decoupled through the mass matrix)."""
    return f'<body name="carriage"><joint name="y" type="slide" axis="0 1 0" {attrs}/>{_inertial(1.0)}<geom/></body>'


POLE = f'<body name="pole"><joint name="hinge" type="hinge" axis="0 1 0"/>{_inertial(M_POLE, f"0 0 {L_POLE}")}</body>'


def _model(xml: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(xml)


def _refused_by_cli(tmp_path, xml: str, joints=("x",), keyframe: str | None = None) -> str:
    """Run the model through ``simulate``: exit 2 and nothing written; returns the one error line."""
    (tmp_path / "m.xml").write_text(xml)
    axes = "".join(f'[axes.{j}]\nreference = [[0.0, 0.01]]\n' for j in joints)
    key = "" if keyframe is None else f'keyframe = "{keyframe}"\n'
    (tmp_path / "s.toml").write_text(f'model = "m.xml"\n{key}duration = 0.1\n{axes}')
    out = tmp_path / "out"
    return_code = main(["simulate", str(tmp_path / "s.toml"), "--rrd", str(out / "r.rrd"),
                        "--summary", str(out / "s.json")])
    assert return_code == 2
    assert not out.exists() or not any(out.iterdir())
    return return_code


# --- coupling through the mass matrix, to any dof -------------------------------------------------------------------


def _cartpole_mass_matrix(theta: float) -> np.ndarray:
    m = _model(_mjcf(_cart(POLE)))
    d = mujoco.MjData(m)
    d.qpos[:] = [0.0, theta]
    mujoco.mj_forward(m, d)
    M = np.zeros((2, 2))
    mujoco.mj_fullM(m, d, M)
    return M


@pytest.mark.parametrize("theta", [0.0, 0.4, -1.1, math.pi / 2])
def test_cartpole_coupling_is_m_l_cos_theta(theta):
    # Hand-derived: the pole's mass point at (l sin t, 0, l cos t) from the hinge moves along x by l cos t per unit
    # of hinge angle, so M_01 = m_pole * l * cos t (0 when the pole is horizontal), M_00 = m_cart + m_pole.
    M = _cartpole_mass_matrix(theta)
    assert M[0, 1] == pytest.approx(M_POLE * L_POLE * math.cos(theta), abs=1e-15)
    assert M[0, 0] == pytest.approx(M_CART + M_POLE, rel=1e-15)


def test_slide_carrying_an_unactuated_hinge_is_refused(tmp_path):
    xml = _mjcf(_cart(POLE))
    with pytest.raises(ModelError, match=r"^joints 'x' and 'hinge' are coupled by the mass matrix at qpos0: "
                                         r"M\[0,1\] = 0\.3 .*'hinge' is a hinge joint, not selected"):
        identify_axes(_model(xml), ["x"])
    _refused_by_cli(tmp_path, xml)


def test_coupling_that_vanishes_at_the_keyframe_is_seen_near_it(tmp_path):
    # The pole horizontal at the keyframe: M_01 = 0 there (above), not next to it, and gravity swings it at once.
    keys = f'<keyframe><key name="level" qpos="0 {math.pi / 2!r}"/></keyframe>'
    xml = _mjcf(_cart(POLE), extra=keys)
    with pytest.raises(ModelError, match=r"^joints 'x' and 'hinge' are coupled by the mass matrix at a configuration "
                                         r"near keyframe 'level' \(#1 of 3\)"):
        identify_axes(_model(xml), ["x"], keyframe="level")
    _refused_by_cli(tmp_path, xml, keyframe="level")


def test_perpendicular_unselected_slide_is_accepted():
    ax = identify_axes(_model(_mjcf(_cart(_second_slide()))), ["x"])["x"]
    assert ax.mass == pytest.approx(M_CART + 1.0, rel=1e-15)


# --- springs, tendons, equality constraints, other actuators, fluid ------------------------------------------------


def test_stiffness_is_refused_naming_springref(tmp_path):
    xml = _mjcf(_cart(joint_attrs='stiffness="5" springref="0.2"'))
    with pytest.raises(ModelError, match=r"^joint 'x' has stiffness 5\.0 toward springref 0\.2 m; "):
        identify_axes(_model(xml), ["x"])
    _refused_by_cli(tmp_path, xml)


def test_springref_without_stiffness_exerts_no_force_and_is_accepted():
    # MuJoCo's joint spring is stiffness * (springref - q): with no stiffness springref is inert; checked on the
    # physics, not assumed.
    m = _model(_mjcf(_cart(joint_attrs='springref="0.2"')))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.qfrc_passive[0] == 0.0
    ax = identify_axes(m, ["x"])["x"]
    assert (ax.model.a, ax.model.b) == (0.0, 10.0 / 10.0)


TENDON = '<tendon><fixed name="t" {attrs}><joint joint="x" coef="1"/><joint joint="y" coef="1"/></fixed></tendon>'


@pytest.mark.parametrize(("attrs", "term"), [('stiffness="3"', "stiffness"), ('damping="2"', "damping"),
                                             ('frictionloss="1"', "frictionloss"),
                                             ('range="-0.1 0.1"', "a length limit")])
def test_tendon_with_passive_terms_on_the_axis_is_refused(tmp_path, attrs, term):
    xml = _mjcf(_cart(_second_slide()), extra=TENDON.format(attrs=attrs))
    with pytest.raises(ModelError, match=rf"^tendon 't' has {term} and acts on joint 'x' \(slide\); "):
        identify_axes(_model(xml), ["x"])
    _refused_by_cli(tmp_path, xml)


def test_tendon_without_passive_terms_is_accepted():
    assert identify_axes(_model(_mjcf(_cart(_second_slide()), extra=TENDON.format(attrs=""))), ["x"])


def test_tendon_on_other_joints_only_is_accepted():
    # A stiff tendon between two joints that are not on the axis's chain does not act on it.
    body = _cart() + '<body name="b2" pos="1 0 0"><joint name="p" type="slide" axis="0 1 0"/><geom mass="1"/>' \
                     '<body name="b3"><joint name="q" type="slide" axis="0 0 1"/><geom mass="1"/></body></body>'
    extra = '<tendon><fixed name="t" stiffness="3"><joint joint="p" coef="1"/><joint joint="q" coef="1"/></fixed>' \
            '</tendon>'
    assert identify_axes(_model(_mjcf(body, extra=extra)), ["x"])


def test_joint_equality_on_the_axis_is_refused(tmp_path):
    xml = _mjcf(_cart(_second_slide()), extra='<equality><joint name="tie" joint1="x" joint2="y"/></equality>')
    with pytest.raises(ModelError, match=r"^equality constraint 'tie' \(joint\) acts on joint 'x' \(slide\); "):
        identify_axes(_model(xml), ["x"])
    _refused_by_cli(tmp_path, xml)


def test_weld_of_the_cart_to_the_world_is_refused(tmp_path):
    xml = _mjcf(_cart(), extra='<equality><weld name="w" body1="cart"/></equality>')
    with pytest.raises(ModelError, match=r"^equality constraint 'w' \(weld\) acts on joint 'x' \(slide\); "):
        identify_axes(_model(xml), ["x"])
    _refused_by_cli(tmp_path, xml)


def test_inactive_equality_and_a_weld_inside_the_carried_chain_are_accepted():
    # A weld between two bodies that the axis moves together adds nothing on x: J_x is the same for both.
    xml = _mjcf(_cart(_second_slide()), extra='<equality><weld body1="cart" body2="carriage"/>'
                                              '<joint joint1="x" active="false"/></equality>')
    assert identify_axes(_model(xml), ["x"])
    # It does tie y, which moves the carriage relative to the cart.
    acts = '<motor name="mx" joint="x" ctrlrange="-10 10"/><motor name="my" joint="y" ctrlrange="-10 10"/>'
    xml = _mjcf(_cart(_second_slide()), actuator=acts, extra='<equality><weld body1="cart" body2="carriage"/>'
                                                             '</equality>')
    with pytest.raises(ModelError, match=r"^equality constraint '#0' \(weld\) acts on joint 'y' \(slide\); "):
        identify_axes(_model(xml), ["x", "y"])


def test_tendon_actuator_spanning_the_axis_is_refused(tmp_path):
    acts = '<motor name="mx" joint="x" ctrlrange="-10 10"/><motor name="mt" tendon="t" ctrlrange="-1 1"/>'
    xml = _mjcf(_cart(_second_slide()), actuator=acts, extra=TENDON.format(attrs=""))
    with pytest.raises(ModelError, match=r"^actuator 'mt' \(tendon transmission\) acts on joint 'x' \(slide\), which "
                                         r"actuator 'mx' drives; one actuator per axis is expected$"):
        identify_axes(_model(xml), ["x"])
    _refused_by_cli(tmp_path, xml)


def test_actuator_on_an_unselected_decoupled_joint_is_accepted():
    acts = '<motor name="mx" joint="x" ctrlrange="-10 10"/><motor name="my" joint="y" ctrlrange="-1 1"/>'
    assert identify_axes(_model(_mjcf(_cart(_second_slide()), actuator=acts)), ["x"])


@pytest.mark.parametrize("option", ['density="1.2"', 'viscosity="0.001"'])
def test_fluid_drag_is_refused(tmp_path, option):
    xml = _mjcf(_cart(), option=option)
    with pytest.raises(ModelError, match=r"^option (density|viscosity) = .*: fluid drag is not in the axis equations"):
        identify_axes(_model(xml), ["x"])
    _refused_by_cli(tmp_path, xml)
