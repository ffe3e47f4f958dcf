"""``load_model`` and MuJoCo's process-global control callback.

The contract (sim/model.py): the compiler runs the model once, so a control callback installed by someone else is
set aside while compiling, neither called nor lost, and restored afterwards, also when the model does not compile.

Kills the mutation "load_model no longer sets a foreign callback aside".
"""

from __future__ import annotations

import mujoco
import pytest

from tmc_mujoco.errors import ModelError
from tmc_mujoco.resources import models_dir
from tmc_mujoco.sim.model import load_model

XML = """<mujoco><option timestep="0.001" integrator="RK4"/>
<worldbody><body><joint name="x" type="slide" axis="1 0 0" damping="0.5"/>
<geom type="box" size="0.1 0.1 0.1" mass="2" contype="0" conaffinity="0"/></body></worldbody>
<actuator><motor joint="x" gear="1" ctrlrange="-1 1" ctrllimited="true"/></actuator></mujoco>"""


@pytest.fixture
def foreign():
    calls = []

    def callback(m, d):
        calls.append(float(d.time))

    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(callback)
    try:
        yield callback, calls
    finally:
        mujoco.set_mjcb_control(previous)


@pytest.mark.parametrize("source", ["inline", "bundled"])
def test_foreign_callback_is_not_called_while_compiling_and_is_restored(tmp_path, foreign, source):
    callback, calls = foreign
    if source == "inline":
        path = tmp_path / "axis.xml"
        path.write_text(XML)
    else:
        path = models_dir() / "cartesian3.xml"
    m = load_model(path)
    assert isinstance(m, mujoco.MjModel) and m.njnt >= 1
    assert calls == []
    assert mujoco.get_mjcb_control() is callback
    # still installed and working for whoever installed it: one step calls it (RK4: 4 stages)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d)
    assert len(calls) == 4


def test_foreign_callback_is_restored_when_the_model_does_not_compile(tmp_path, foreign):
    callback, calls = foreign
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><joint type='slide'/></body></worldbody>")  # unclosed
    with pytest.raises(ModelError, match="cannot load model"):
        load_model(bad)
    assert calls == [] and mujoco.get_mjcb_control() is callback


def test_a_callback_that_raises_does_not_break_loading(tmp_path):
    """A foreign callback that raises (as one written for another model would) does not reach the compiler."""

    def hostile(m, d):
        raise RuntimeError("foreign callback ran during compilation")

    path = tmp_path / "axis.xml"
    path.write_text(XML)
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(hostile)
    try:
        m = load_model(path)
        assert m.nu == 1
        assert mujoco.get_mjcb_control() is hostile
    finally:
        mujoco.set_mjcb_control(previous)
