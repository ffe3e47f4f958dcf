"""MuJoCo with dry friction and velocity caps: identification, the per-sign tick map, runs at h = 2 ms."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tmc_mujoco.errors import ModelError
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.scenario import from_dict, load, resolve
from tmc_mujoco.sim.model import identify_axes
from tmc_mujoco.sim.plant import identify_tick_map
from tmc_mujoco.sim.run import run

# 2 kg slide, damping 1 N*s/m, frictionloss 1.5 N, gear 2 (so coulomb = 0.75 ctrl), RK4 at 1 ms.
XML = """<mujoco model="slide_friction">
  <option timestep="0.001" integrator="RK4" gravity="0 0 0" {noslip}/>
  <worldbody><body name="cart"><joint name="x" type="slide" axis="1 0 0" damping="1.0" frictionloss="1.5"/>
    <inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/>
    <geom type="box" size=".1 .1 .1" contype="0" conaffinity="0"/></body></worldbody>
  <actuator><motor joint="x" gear="2" ctrlrange="-5 5"/></actuator>
</mujoco>"""

def _model(noslip='noslip_iterations="20"'):
    return mujoco.MjModel.from_xml_string(XML.format(noslip=noslip))

def test_frictionloss_is_read_into_coulomb():
    ax = identify_axes(_model(), ["x"])["x"]
    assert ax.frictionloss == 1.5
    assert ax.model.coulomb == 1.5 / 2.0 and ax.model.friction_acc == pytest.approx(1.5 / 2.0)
    assert (ax.model.a, ax.model.b, ax.model.u_max) == (-0.5, 1.0, 5.0)

def test_frictionloss_without_noslip_is_refused():
    with pytest.raises(ModelError, match=r"^joint 'x' has frictionloss 1.5 N but the model has noslip_iterations 0: "
                                         r".*creeps at rest .*noslip_iterations=\"20\""):
        identify_axes(_model(""), ["x"])

def test_without_noslip_the_axis_creeps_at_rest():
    # The measurement behind the refusal: 1 s at rest under 0.5 N (a third of the friction).
    for noslip, creeps in (("", True), ('noslip_iterations="20"', False)):
        m = _model(noslip)
        d = mujoco.MjData(m)
        d.ctrl[0] = 0.25
        mujoco.mj_step(m, d, 1000)
        assert (abs(d.qvel[0]) > 1e-4) == creeps

@pytest.mark.parametrize("period", [1e-3, 2e-3])
def test_tick_map_per_sign_matches_mujoco_while_sliding(period):
    m = _model()
    ident = identify_axes(m, ["x"])["x"]
    tm = identify_tick_map(m, ident, period, m.qpos0)
    assert tm.coulomb == 0.75
    d = mujoco.MjData(m)
    for v0, u in ((0.6, 2.0), (0.6, -4.0), (-0.5, 1.0), (-0.9, -3.0)):
        mujoco.mj_resetData(m, d)
        d.qvel[0], d.ctrl[0] = v0, u
        mujoco.mj_step(m, d, round(period / m.opt.timestep))
        x, v = tm.advance(0.0, v0, u, 1)
        assert d.qpos[0] == pytest.approx(x, abs=1e-15) and d.qvel[0] == pytest.approx(v, abs=1e-13)

def _inline(tmp_path, **axis):
    path = tmp_path / "slide.xml"
    path.write_text(XML.format(noslip='noslip_iterations="20"'))
    return from_dict({"model": str(path), "duration": 3.0, "control_period": 0.002,
                      "axes": {"x": {"reference": [[0.0, 0.5], [1.5, -0.3]], **axis}}})

def test_cap_on_a_frictionless_copy_arrives_exactly_at_2ms(tmp_path):
    path = tmp_path / "slide.xml"
    path.write_text(XML.format(noslip="").replace(' frictionloss="1.5"', ""))
    sc = from_dict({"model": str(path), "duration": 3.0, "control_period": 0.002,
                    "axes": {"x": {"reference": [[0.0, 0.5], [1.5, -0.3]], "v_max": 0.8}}})
    res = run(sc, mode="batched")
    for mm in run_metrics(res)["x"]:
        assert mm.arrival_time is not None and mm.arrival_time <= mm.analytic_time + 2 * 0.002
        assert abs(mm.final_error[0]) <= 1e-9 and mm.switches <= 3 and mm.switches_after == 0
    assert np.max(np.abs(res.axes["x"].velocity)) <= 0.8 * (1 + 1e-12)

def test_friction_run_at_2ms_slides_on_plan_and_stops_without_creep(tmp_path):
    """What holds on MuJoCo's friction today: the move follows the plan while sliding and ends at rest near the
    target, held by the friction (noslip: no creep). Not exact: see the xfail below."""
    res = run(_inline(tmp_path, v_max=0.8), mode="batched")
    ax = res.axes["x"]
    for mm in run_metrics(res)["x"]:
        assert abs(mm.final_error[0]) <= 5e-5 and mm.final_error[1] == pytest.approx(0.0, abs=1e-12)
    assert np.max(np.abs(ax.velocity)) <= 0.8 * (1 + 1e-12)

@pytest.mark.xfail(strict=True, reason=(
    "MuJoCo's frictionloss is Coulomb's law only while the constraint saturates: below |v| ~ (|b*u| + F)*timeconst "
    "(~0.05 m/s here: solreffriction 0.02 s, solimp dmax 0.95, b_ref = 105/s) the noslip solver tracks the "
    "reference acceleration -b_ref*v (input-independent decay), and below (|b*u| - F)/b_ref it pushes against the "
    "brake; the last ~5 ticks of every move run there, so the landing misses by ~1e-6..1e-5 m (measured 6e-6 m, "
    "7 sign changes, 2 kg / 1.5 N / 2 ms). Exact landing needs that regularized law in the tick map."))
def test_friction_run_at_2ms_is_exact(tmp_path):
    res = run(_inline(tmp_path), mode="batched")
    for mm in run_metrics(res)["x"]:
        assert mm.arrival_time is not None and mm.arrival_time <= mm.analytic_time + 2 * 0.002
        assert abs(mm.final_error[0]) <= 1e-9 and mm.switches <= 3

def test_bundled_gantry_cruises_at_its_caps_and_arrives():
    sc = load(resolve("gantry"))
    assert sc.axes["x"].v_max == 0.25 and sc.axes["y"].v_max == 0.3 and sc.axes["z"].v_max == float("inf")
    res = run(sc, mode="batched")
    for name, mms in run_metrics(res).items():
        cap = sc.axes[name].v_max
        assert np.max(np.abs(res.axes[name].velocity)) <= cap * (1 + 1e-12)
        for mm in mms:
            assert mm.arrival_time is not None and mm.arrival_time <= mm.analytic_time + 2 * sc.control_period
            assert abs(mm.final_error[0]) <= 1e-9 and mm.switches <= 3 and mm.switches_after == 0
