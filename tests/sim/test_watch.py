"""The health checks of one physics step (tmc_mujoco.sim.health.Watch) on states set by hand, without a run: the
limit band (the range less the margin, widened by the arrival tolerance 1e-6 m, inclusive), the clock's jump back
by more than half a step, every warning counter, a contact with a force on the axis, the first bad row of a
rollout's positions, and ``advance`` checking after each of its steps.

Expected values: the joint's range and margin as written in the MJCF below, the times passed in, and MuJoCo's
own contact of two overlapping boxes.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from tmc_mujoco.errors import RunFailed
from tmc_mujoco.sim.health import Watch
from tmc_mujoco.sim.model import identify_axes

H = 0.002
XML = """<mujoco><option timestep="0.002" integrator="RK4" gravity="0 0 0"/>
  <worldbody>
    <geom name="wall" type="box" size="0.01 0.2 0.2" pos="{wall} 0 0"/>
    <body name="cart"><joint name="x" type="slide" axis="1 0 0" range="-0.5 0.5" margin="0.01" damping="1"/>
      <geom name="cart" type="box" size="0.05 0.05 0.05" mass="1"/></body>
  </worldbody>
  <actuator><motor joint="x" ctrlrange="-10 10"/></actuator></mujoco>"""
EDGE = 0.5 - 0.01 + 1e-6  # the range less the margin, widened by the arrival tolerance


def _watch(wall: float = 3.0):
    m = mujoco.MjModel.from_xml_string(XML.format(wall=wall))
    ids = identify_axes(m, ["x"])
    return m, mujoco.MjData(m), Watch(m, ids, 0.01, [])


@pytest.mark.parametrize("x", [EDGE, -EDGE, 0.0])
def test_at_the_widened_free_range_is_no_failure(x):
    m, d, w = _watch()
    assert w.per_step  # a limited axis is checked after every physics step
    d.qpos[0], d.time = x, 0.5
    w.physics(d, 0.5)


@pytest.mark.parametrize("x", [math.nextafter(EDGE, 1.0), -math.nextafter(EDGE, 1.0), 0.6])
def test_beyond_it_fails_naming_the_axis_range_margin_and_time(x):
    m, d, w = _watch()
    d.qpos[0], d.time = x, 0.246
    with pytest.raises(RunFailed, match=r"^run failed at t = 0\.246 s: axis 'x' \(joint 'x'\) reached its joint limit "
                                        r"at -?0\.\d+ m \(range \[-0\.5, 0\.5\] m less its margin 0\.01 m\); the axis "
                                        r"equations have no limit forces$"):
        w.physics(d, 0.246)


def test_the_clock_going_back_by_more_than_half_a_step_is_a_reset():
    m, d, w = _watch()
    d.time = 0.3 - 0.49 * H
    w.physics(d, 0.3)
    d.time = 0.3 - 0.51 * H
    with pytest.raises(RunFailed, match=r"^run failed at t = 0\.3 s: MuJoCo reset the state \(clock at 0\.29"):
        w.physics(d, 0.3)
    # at a control tick the same test, with the control period's half
    d.time = 0.3 - 0.49 * 0.01
    w.tick(d, 30)
    d.time = 0.0
    with pytest.raises(RunFailed, match=r"MuJoCo reset the state \(clock at 0 s\)"):
        w.tick(d, 30)


@pytest.mark.parametrize("kind", list(range(int(mujoco.mjtWarning.mjNWARNING))))
def test_every_warning_counter_fails(kind):
    m, d, w = _watch()
    w.counters(d, 1.0)  # all zero
    d.warning[kind].number = 1
    with pytest.raises(RunFailed, match=r"^run failed by t = 1 s: .+ \(mjWARN_\w+: no message, last info 0\)$"):
        w.counters(d, 1.0)


def test_a_contact_with_a_force_on_the_axis_fails_and_one_out_of_reach_is_not_checked():
    m, d, w = _watch(wall=0.3)
    assert w.contact_possible
    d.qpos[0], d.time = 0.245, 0.1  # the cart's face (0.295) 5 mm into the wall's (0.29)
    mujoco.mj_forward(m, d)
    assert d.ncon >= 1
    with pytest.raises(RunFailed, match=r"^run failed at t = 0\.1 s: a contact between geoms 'wall' and 'cart' acts "
                                        r"on axis 'x' \(joint 'x'\)"):
        w.physics(d, 0.1)
    d.qpos[0] = 0.2  # 4 cm clear of it
    mujoco.mj_forward(m, d)
    w.physics(d, 0.1)


def test_a_rollouts_first_bad_row_names_its_step():
    m, d, w = _watch()
    rows = np.zeros((5, m.nq))
    rows[:, 0] = [0.1, 0.3, EDGE, math.nextafter(EDGE, 1.0), 0.7]
    with pytest.raises(RunFailed, match=r"at t = 1\.008 s: axis 'x'"):  # row 3: the 4th step after t0 = 1.0
        w.positions(rows, 1.0)
    w.positions(rows[:3], 1.0)


def test_advance_checks_after_each_step():
    """Driven into the limit band within one control period: the failure is at the physics step it happened (the
    run's stepping checks after each physics step of a tick, not once per tick)."""
    from types import SimpleNamespace

    from tmc_mujoco.sim import stepping

    m, d, w = _watch()
    d.qpos[0], d.qvel[0] = 0.48, 1.0  # 1e-2 m + 1e-6 m from the widened edge at 1 m/s: crossed on step 6
    assert w.per_step
    advance = stepping._advancer(SimpleNamespace(m=m, d=d, n_sub=10, watch=w, steps=None))
    with pytest.raises(RunFailed, match=r"at t = 0\.012 s: axis 'x'"):
        advance(0)
