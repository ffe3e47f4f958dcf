"""Rate-limited moves in MuJoCo: the bundled gantry (its dry friction switched off: rate-limited plans are
frictionless) with ``u_rate`` on every axis, on every integrator and in both stepping modes, and an inline model with
a of both signs and zero, b < 0 and a gravity-loaded axis.

Expected values: T* from the continuous third-order planner (tested on its own against Ruckig, the plant's exact
integration and an LP, tests/core/test_jerk.py), from the state and the input recorded at each move's start; the
rate, the landing and the rest are read off the recorded MuJoCo trajectory."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tmc_mujoco.errors import ScenarioError
from tmc_mujoco.resources import models_dir
from tmc_mujoco.scenario import from_dict, read_toml
from tmc_mujoco.sim.run import run

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
RATES = {"x": 400.0, "y": 300.0, "z": 400.0}  # [N/s]: ramps of 0.1 to 0.2 s at the gantry's bounds
RATE_TOL = 1e-12  # |du| beyond R*h, relative to the larger bound: the rounding of the samples
LAND = 1e-9  # [m], [m/s]


def _gantry(tmp_path, integrator: str):
    """The bundled gantry scenario on its model with friction disabled and the integrator given, without the
    velocity caps (a cap with a rate limit is refused), u_rate on every axis."""
    xml = (models_dir() / "cartesian3.xml").read_text()
    option = '<option timestep="0.001" integrator="RK4" noslip_iterations="20"/>'
    assert option in xml
    xml = xml.replace(option, f'<option timestep="0.001" integrator="{integrator}" noslip_iterations="20">'
                              '<flag frictionloss="disable"/></option>')
    model = tmp_path / f"gantry_{integrator}.xml"
    model.write_text(xml)
    data = read_toml(models_dir().parent / "scenarios" / "gantry.toml")
    data["model"] = str(model)
    for name, axis in data["axes"].items():
        axis.pop("v_max", None)
        axis["u_rate"] = RATES[name]
    return from_dict(data, tmp_path, strict_duration=True)


def check_moves(result, rates):
    """Per axis and move: the recorded inputs keep the rate (into the first tick from the hold input, too), the
    move lands within 3 periods of the third-order T* and stays at rest on the target to its end (a move whose
    target changes before its T* only keeps the rate). Returns (ticks late, largest miss after landing) per move."""
    h = result.control_period
    figures = []
    for name, ax in result.axes.items():
        rate = rates[name]
        du = np.abs(np.diff(np.r_[0.0, ax.control]))
        assert du.max() <= rate * h + RATE_TOL * max(ax.model.u_max, -ax.model.u_min), name
        assert ax.control.min() >= ax.model.u_min and ax.control.max() <= ax.model.u_max
        for mv in ax.moves:
            k0, k1 = round(mv.t_start / h), round(mv.t_end / h)
            held = ax.control[k0 - 1] if k0 > 0 else 0.0
            model = dataclasses.replace(ax.model, u_rate=rate)
            t_star = model.plan(mv.x0, mv.target, held).duration
            assert mv.planned_time == pytest.approx(t_star, rel=1e-12)  # what the summary reports
            if mv.t_end - mv.t_start < t_star:  # the target changes first: the next move starts from here
                continue
            x, v = ax.position[k0 : k1 + 1] - mv.target, ax.velocity[k0 : k1 + 1]
            inside = (np.abs(x) <= LAND) & (np.abs(v) <= LAND)
            assert inside[-1], f"{name} move {mv.index}: {x[-1]!r} m, {v[-1]!r} m/s off at its end"
            out = np.flatnonzero(~inside)
            n = 0 if out.size == 0 else int(out[-1]) + 1
            late = n - t_star / h
            assert abs(late) <= 3.0, f"{name} move {mv.index}: {n} ticks, T*/h = {t_star / h}"
            figures.append((late, float(np.max(np.abs(x[n:])))))
    return figures


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_gantry_every_integrator(tmp_path, integrator):
    check_moves(run(_gantry(tmp_path, integrator)), RATES)


@pytest.mark.parametrize("integrator", ["RK4", "implicitfast"])
def test_gantry_batched_is_the_callback_run(tmp_path, integrator):
    sc = _gantry(tmp_path, integrator)
    a, b = run(sc, mode="callback"), run(sc, mode="batched")
    check_moves(b, RATES)
    for name in a.axes:
        assert np.array_equal(a.axes[name].control, b.axes[name].control)
        assert np.array_equal(a.axes[name].position, b.axes[name].position)


XML = """<mujoco><option timestep="0.001" integrator="{integrator}" gravity="0 0 -9.81"/>
  <default><joint type="slide" range="-3 3"/><geom contype="0" conaffinity="0" size="0.02"/></default>
  <worldbody>
    <body><joint name="p" axis="1 0 0" damping="-1.5"/><geom mass="2"/>
      <body><joint name="q" axis="0 1 0"/><geom mass="1"/>
        <body><joint name="z" axis="0 0 1" damping="4"/><geom mass="1.5"/></body></body></body>
  </worldbody>
  <actuator><motor joint="p" gear="-1" ctrlrange="-20 20"/><motor joint="q" ctrlrange="-6 6"/>
    <motor joint="z" ctrlrange="-30 40"/></actuator>
</mujoco>"""
# p: a > 0 (negative damping), b < 0 (gear -1); q: a = 0; z: damped and gravity-loaded (bounds -44.7, +25.3 above
# the hold 14.7 N), each from a moving start, and a target that changes mid-move on z
INLINE_AXES = {
    "p": {"initial": [0.0, 0.05], "reference": [[0.0, 0.3], [2.0, -0.2]], "u_rate": 150.0},
    "q": {"initial": [0.1, -0.2], "reference": [[0.0, -0.3], [2.0, 0.2]], "u_rate": 40.0},
    "z": {"initial": [0.0, 0.1], "reference": [[0.0, 0.3], [0.2, -0.1], [2.0, 0.2]], "u_rate": 300.0},
}


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_inline_signs_loads_moving_starts_and_a_changed_target(tmp_path, integrator):
    path = tmp_path / f"signs_{integrator}.xml"
    path.write_text(XML.format(integrator=integrator))
    sc = from_dict({"model": str(path), "duration": 4.0, "control_period": 0.002, "axes": INLINE_AXES})
    result = run(sc)
    ax = result.axes
    assert ax["p"].model.a > 0.0 and ax["p"].model.b < 0.0 and ax["q"].model.a == 0.0
    assert ax["z"].model.u_min < -ax["z"].model.u_max  # gravity: more force down than up above the hold
    assert ax["z"].control[99] != 0.0  # the target changes while the input ramps
    check_moves(result, {n: a["u_rate"] for n, a in INLINE_AXES.items()})


def test_friction_refused_at_the_run():
    sc = from_dict({"model": "cartesian3", "duration": 1.0,
                    "axes": {"x": {"reference": [[0.0, 0.1]], "u_rate": 100.0}}})
    with pytest.raises(ScenarioError, match=r"axes\.x\.u_rate: joint 'x' has dry friction \(coulomb = 2\.0\)"):
        run(sc)


def test_a_rate_that_never_binds_refused(tmp_path):
    sc = _gantry(tmp_path, "RK4")
    axes = {**sc.axes, "y": dataclasses.replace(sc.axes["y"], u_rate=80000.0)}  # 80 N per 1 ms tick: +-40 N
    with pytest.raises(ScenarioError, match=r"axes\.y\.u_rate: 80000\.0 per s .* never binds between ticks"):
        run(dataclasses.replace(sc, axes=axes))


def test_summary_gives_the_rate_and_the_third_order_time(tmp_path):
    from tmc_mujoco.summary import summary

    result = run(_gantry(tmp_path, "RK4"))
    out = summary(result)
    h = result.control_period
    for name, ax in out["axes"].items():
        assert ax["u_rate"] == RATES[name]
        for mv, move in zip(ax["moves"], result.axes[name].moves, strict=True):
            assert mv["rate_time"] == move.rate_plan.duration == mv["analytic_time"]
            assert mv["own_time"] <= mv["rate_time"]  # the second-order T*: a rate limit only slows a move
            assert math.isfinite(mv["arrival_time"]) and abs(mv["arrival_time"] - mv["rate_time"]) <= 3 * h


def test_bundled_paper_rate():
    """The paper's unstable axis (a = +1) from (-3 m, 5 m/s), near the edge of the velocity band it can stop from:
    on the ticks the first move lands 10 periods before the continuous T* (the staircase's first step is an input
    the continuous ramp reaches only after h, and near the band's edge the axis is sensitive to it); never later
    than 3 periods, and the position is kept within 1e-9 m of the target while the unstable axis is held."""
    from tmc_mujoco.resources import bundled_scenarios
    from tmc_mujoco.scenario import load

    result = run(load(bundled_scenarios()["paper_rate"]))
    ax = result.axes["x"]
    h, rate = result.control_period, 30.0
    assert ax.u_rate == rate and ax.model.a == pytest.approx(1.0)
    assert np.abs(np.diff(np.r_[0.0, ax.control])).max() <= rate * h * (1 + RATE_TOL)
    for mv in ax.moves:
        k0, k1 = round(mv.t_start / h), round(mv.t_end / h)
        x, v = ax.position[k0 : k1 + 1] - mv.target, ax.velocity[k0 : k1 + 1]
        # held at rest the unstable axis drifts from the rounding of its landing (6e-12 m, e^t) until the law's
        # tolerance (1e-10 of the move) and a two-tick correction at ~5e-7 m/s puts it back: velocities within 1e-6
        inside = (np.abs(x) <= LAND) & (np.abs(v) <= 1e-6)
        n = int(np.flatnonzero(~inside)[-1]) + 1
        assert inside[n:].all() and n - mv.rate_plan.duration / h <= 3.0
        assert n - mv.rate_plan.duration / h >= -11.0
