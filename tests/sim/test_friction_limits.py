"""MuJoCo with dry friction and velocity caps: identification, the friction law near standstill, runs at 2 ms."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from tmc_mujoco.control.exact import ExactSampled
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

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")


def _model_with(integrator="RK4", solref=None):
    xml = XML.format(noslip='noslip_iterations="20"').replace('integrator="RK4"', f'integrator="{integrator}"')
    if solref:
        xml = xml.replace('frictionloss="1.5"', f'frictionloss="1.5" solreffriction="{solref}"')
    return mujoco.MjModel.from_xml_string(xml)


def test_identification_reads_the_friction_reference():
    m = _model_with()
    tm = identify_tick_map(m, identify_axes(m, ["x"])["x"], 2e-3, m.qpos0)
    # MuJoCo's reference damping for solref (timeconst 0.02 s, dampratio 1) and solimp dmax 0.95: 2/(dmax*timeconst)
    assert tm.soft.ref == pytest.approx(2.0 / (0.95 * 0.02), rel=1e-12)
    assert tm.soft.friction == pytest.approx(1.5 / 2.0, rel=1e-12) and tm.soft.n_sub == 2 and tm.soft.rk4
    m = _model_with("Euler", "0.002 1")
    tm = identify_tick_map(m, identify_axes(m, ["x"])["x"], 1e-3, m.qpos0)
    assert tm.soft.ref == pytest.approx(2.0 / (0.95 * 0.002), rel=1e-12)
    assert tm.soft.k == pytest.approx(2.0 / (2.0 + 1e-3 * 1.0), rel=1e-12) and not tm.soft.rk4  # implicit damping


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_tick_map_is_mujocos_friction_through_standstill(integrator):
    m = _model_with(integrator)
    ident = identify_axes(m, ["x"])["x"]
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    for period in (1e-3, 2e-3):
        tm = identify_tick_map(m, ident, period, m.qpos0)
        for _ in range(60):
            v0 = rng.uniform(-0.3, 0.3) * rng.choice([1.0, 0.1, 0.01])
            u, n = rng.uniform(-5.0, 5.0), int(rng.integers(1, 200))
            mujoco.mj_resetData(m, d)
            d.qvel[0], d.ctrl[0] = v0, u
            mujoco.mj_step(m, d, n * round(period / m.opt.timestep))
            x, v = tm.advance(0.0, v0, u, n)
            assert abs(d.qpos[0] - x) <= 1e-13 and abs(d.qvel[0] - v) <= 1e-12


def _move(m, ident, period, x0, v0, target, v_max=float("inf")):
    """One move with the exact law from the control loop written here, MuJoCo as the plant: (ticks to arrive or
    None, sign changes of u, final error, highest |velocity|)."""
    tm = identify_tick_map(m, ident, period, m.qpos0)
    model = dataclasses.replace(ident.model, v_max=v_max)
    c = ExactSampled(model, period, tick_map=tm)
    c.set_target(target)
    d = mujoco.MjData(m)
    d.qpos[0], d.qvel[0] = x0, v0
    n_sub, us, arrived, top = round(period / m.opt.timestep), [], None, 0.0
    for k in range(int(model.plan((x0 - target, v0)).duration / period) + 100):
        d.ctrl[0] = u = c(float(d.qpos[0]), float(d.qvel[0]))
        us.append(u)
        mujoco.mj_step(m, d, n_sub)
        top = max(top, abs(float(d.qvel[0])))
        at = abs(d.qpos[0] - target) <= 1e-9 and abs(d.qvel[0]) <= 1e-9
        arrived = (k + 1 if arrived is None else arrived) if at else None
    changes = sum(1 for a, b in zip(us, us[1:], strict=False) if a * b < 0.0)
    return arrived, changes, abs(float(d.qpos[0]) - target), top, c.approach_engaged


MOVES = [(0.0, 0.0, 0.5, float("inf")), (0.5, 0.0, -0.3, float("inf")), (0.0, 0.0, 0.5, 0.8),
         (0.5, 0.0, -0.3, 0.8), (0.1, 0.4, -0.2, float("inf")), (0.0, -0.3, 0.4, float("inf")),
         (0.0, 0.0, 0.01, float("inf"))]


@pytest.mark.parametrize("integrator", ["RK4", "implicitfast"])
@pytest.mark.parametrize("solref, late", [("0.002 1", 2), (None, 4)])
def test_frictional_moves_land_exactly_at_2ms(integrator, solref, late):
    """Exact landing on MuJoCo's own friction, with at most 3 input sign changes and nothing after arrival.
    Stiff friction (solreffriction at 2 timesteps) arrives within 2 periods of the Coulomb T*; MuJoCo's default
    (0.02 s) weakens every stop near standstill, which costs up to ~4 periods here (see the optimum test below)."""
    m = _model_with(integrator, solref)
    ident = identify_axes(m, ["x"])["x"]
    for x0, v0, target, v_max in MOVES:
        t_star = dataclasses.replace(ident.model, v_max=v_max).plan((x0 - target, v0)).duration
        arrived, changes, err, top, approach = _move(m, ident, 2e-3, x0, v0, target, v_max)
        assert arrived is not None and arrived * 2e-3 <= t_star + late * 2e-3, (x0, v0, target, v_max)
        assert err <= 1e-12 and changes <= 3 and not approach
        assert top <= v_max * (1 + 1e-12)


@pytest.mark.parametrize("mode", ["callback", "batched"])
def test_frictional_scenario_runs_land_exactly(tmp_path, mode):
    res = run(_inline(tmp_path, v_max=0.8), mode=mode)
    for mm in run_metrics(res)["x"]:
        assert mm.arrival_time is not None and mm.arrival_time <= mm.analytic_time + 4 * 0.002
        assert abs(mm.final_error[0]) <= 1e-9 and abs(mm.final_error[1]) <= 1e-12
        assert mm.switches <= 3 and mm.switches_after == 0
    assert np.max(np.abs(res.axes["x"].velocity)) <= 0.8 * (1 + 1e-12)


@pytest.mark.slow
def test_arrival_on_default_friction_is_the_discrete_optimum():
    """No bang / free / bang / free sequence one period shorter lands on MuJoCo (default friction, 2 ms): the
    extra periods against the Coulomb T* are the plant's, not the controller's. Searched next to the controller's
    switch with scipy's bounded least squares on mj_step."""
    from scipy.optimize import least_squares

    m = _model_with()
    ident = identify_axes(m, ["x"])["x"]
    arrived, *_ = _move(m, ident, 2e-3, 0.0, 0.0, 0.5)
    plan = ident.model.plan((-0.5, 0.0))
    d = mujoco.MjData(m)
    n = arrived - 1
    best = np.inf
    for n1 in range(int(plan.switch_time / 2e-3) - 4, int(plan.switch_time / 2e-3) + 3):
        mujoco.mj_resetData(m, d)
        d.ctrl[0] = 5.0
        mujoco.mj_step(m, d, 2 * n1)
        qpos, qvel = d.qpos.copy(), d.qvel.copy()

        def end(u, qpos=qpos, qvel=qvel, n1=n1):
            d.qpos[:], d.qvel[:], d.time = qpos, qvel, 0.0
            for ctrl, ticks in ((u[0], 1), (-5.0, n - n1 - 2), (u[1], 1)):
                d.ctrl[0] = ctrl
                mujoco.mj_step(m, d, 2 * ticks)
            return [(d.qpos[0] - 0.5) * 1e3, d.qvel[0] * 1e3]

        sol = least_squares(end, [0.0, 0.0], bounds=([-5.0, -5.0], [5.0, 5.0]), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        best = min(best, float(np.max(np.abs(sol.fun))) * 1e-3)
    assert best > 1e-7  # nothing lands in one period fewer (the controller lands to 1e-12)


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
