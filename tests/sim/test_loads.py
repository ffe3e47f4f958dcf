"""Moves under a steady load: the exact law measures the load from its map's one-tick miss and plans on the bounds
shifted by it. The reference is the loaded plant's own optimum: the axis with both bounds shifted by the load (it
steps u + load), planned by :meth:`AxisModel.plan` from each move's measured start."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from tmc_mujoco.control import exact
from tmc_mujoco.control.exact import ExactSampled
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.metrics import run_metrics, sign_changes
from tmc_mujoco.resources import bundled_scenarios
from tmc_mujoco.scenario import from_dict, load
from tmc_mujoco.sim.run import run
from tmc_mujoco.summary import summary, table

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")

# A decoupled 3-slide gantry (12 / 6 / 2 kg, damping 10 / 4 / 2 N*s/m, the vertical z against gravity, so its bounds
# above the hold are asymmetric: 40 - 19.62 up, -40 - 19.62 down), gear 1, dry friction 1.5 / 1.0 / 0.8 N with noslip.
XML = """<mujoco><option timestep="0.001" integrator="{integrator}" gravity="0 0 -9.81" noslip_iterations="20"/>
  <default><joint type="slide" range="-2 2"/><geom contype="0" conaffinity="0" size="0.02"/></default>
  <worldbody>
    <body><joint name="x" axis="1 0 0" damping="10" {fx}/><geom mass="12"/>
      <body><joint name="y" axis="0 1 0" damping="4" {fy}/><geom mass="6"/>
        <body><joint name="z" axis="0 0 1" damping="2" {fz}/><geom mass="2"/></body></body></body>
  </worldbody>
  <actuator><motor joint="x" ctrlrange="-50 50"/><motor joint="y" ctrlrange="-30 30"/>
    <motor joint="z" ctrlrange="-40 40"/></actuator>
</mujoco>"""
FRICTION = {"fx": 'frictionloss="1.5"', "fy": 'frictionloss="1.0"', "fz": 'frictionloss="0.8"'}
# The smaller bound magnitude above the hold per axis [N]: z's is 40 - 2 kg * 9.81 m/s^2 (the carriages above it
# hang on their own slides, so z carries 2 kg)
SMALLER_BOUND = {"x": 50.0, "y": 30.0, "z": 40.0 - 2.0 * 9.81}
TARGETS = {"x": 0.3, "y": -0.2, "z": 0.15}
PERIOD = 0.002


def _gantry(tmp_path, integrator, loads, friction=True, move_at=1.0, duration=2.5):
    """The inline gantry at rest at 0, a move of each axis to TARGETS at ``move_at``, and the constant loads
    ``loads`` {axis: (start [s], amplitude [N])} to the end."""
    xml = XML.format(integrator=integrator, **(FRICTION if friction else dict.fromkeys(FRICTION, "")))
    path = tmp_path / f"gantry3_{integrator}_{friction}.xml"
    path.write_text(xml)
    return from_dict({
        "model": str(path), "duration": duration, "control_period": PERIOD, "controller": "exact",
        "axes": {k: {"initial": [0.0, 0.0], "reference": [[0.0, 0.0], [move_at, t]]} for k, t in TARGETS.items()},
        "disturbances": [{"axis": k, "start": t0, "stop": duration, "amplitude": a} for k, (t0, a) in loads.items()],
    })


def loaded_time(model: AxisModel, x0, target, load_u: float) -> float:
    """T* of the loaded plant: the axis steps u + load, so its bounds are shifted by the load."""
    return dataclasses.replace(model, u_max=model.u_max + load_u, u_min=model.u_min + load_u).plan(x0, target).duration


@pytest.mark.parametrize("mode", ["callback", "batched"])
@pytest.mark.parametrize("integrator,fraction,sign", list(itertools.product(INTEGRATORS, (0.1, 0.5), (1.0, -1.0))))
def test_a_move_that_starts_under_a_steady_load_arrives_near_the_loaded_optimum(tmp_path, integrator, fraction,
                                                                                sign, mode):
    loads = {k: (0.4, sign * fraction * b) for k, b in SMALLER_BOUND.items()}  # at rest from 0.4 s, moves at 1 s
    result = run(_gantry(tmp_path, integrator, loads), mode=mode)
    h = result.control_period
    for name, mms in run_metrics(result).items():
        trace = result.axes[name]
        move, mm = trace.moves[1], mms[1]
        t_star = loaded_time(trace.model, move.x0, move.target, loads[name][1])  # gear 1: the load is in units of u
        assert abs(move.x0[0]) <= 1e-6, (name, move.x0)  # the load was caught at rest, before the move
        assert mm.arrival_time is not None, name
        # measured: 0.2 to 1.3 ticks after the loaded plant's T* (at most 1.0096 x), 1-2 sign changes
        assert mm.arrival_time <= 1.15 * t_star + 5 * h, (name, mm.arrival_time, t_star)
        assert mm.switches_after == 0 and not move.final_approach, name
        assert abs(trace.position[-1] - move.target) <= 1e-9, name


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_frictionless_moves_under_a_steady_load_reach_the_loaded_optimum(tmp_path, integrator):
    """Without friction the map is affine: the load is known exactly one tick after it starts."""
    loads = {k: (0.4, -0.5 * b) for k, b in SMALLER_BOUND.items()}
    result = run(_gantry(tmp_path, integrator, loads, friction=False))
    h = result.control_period
    for name, mms in run_metrics(result).items():
        trace = result.axes[name]
        move, mm = trace.moves[1], mms[1]
        t_star = loaded_time(trace.model, move.x0, move.target, loads[name][1])
        assert mm.arrival_time is not None and mm.arrival_time <= t_star + 2 * h, (name, mm.arrival_time, t_star)
        assert mm.switches <= 2 and mm.switches_after == 0, name


@pytest.mark.parametrize("mode", ["callback", "batched"])
@pytest.mark.parametrize("integrator,sign", list(itertools.product(INTEGRATORS, (1.0, -1.0))))
def test_a_load_that_appears_during_a_move_is_absorbed(tmp_path, integrator, sign, mode):
    """The load starts 0.1 s into the move (on the first bang): the move re-plans once on the shifted bounds."""
    loads = {k: (1.1, sign * 0.5 * b) for k, b in SMALLER_BOUND.items()}
    result = run(_gantry(tmp_path, integrator, loads), mode=mode)
    k_load = round(1.1 / result.control_period)
    for name, mms in run_metrics(result).items():
        trace, mm = result.axes[name], mms[1]
        assert mm.arrival_time is not None, name
        k_arrive = round((trace.moves[1].t_start + mm.arrival_time) / result.control_period)
        assert sign_changes(trace.control[k_load:k_arrive]) <= 4, name
        assert mm.switches_after == 0 and not trace.moves[1].final_approach, name


def _bundled_gantry_with_loads(tmp_path, integrator="RK4"):
    """The bundled demo with the issue's loads: 10 % of each bound (x +6 N from 4 s, y -4 N from 3 s, z +2 N from
    5 s), to the end."""
    src = bundled_scenarios()["gantry"]
    sc = load(src)
    text = src.read_text().replace('model = "cartesian3"', f'model = "{tmp_path / "g.xml"}"')
    (tmp_path / "g.xml").write_text(sc.model.read_text().replace('integrator="RK4"', f'integrator="{integrator}"'))
    for axis, start, amplitude in (("x", 4.0, 6.0), ("y", 3.0, -4.0), ("z", 5.0, 2.0)):
        text += f'\n[[disturbances]]\naxis = "{axis}"\nstart = {start}\nstop = 12.0\namplitude = {amplitude}\n'
    path = tmp_path / "gantry_loads.toml"
    path.write_text(text)
    return load(path), {"x": (4.0, 6.0), "y": (3.0, -4.0), "z": (5.0, 2.0)}


@pytest.mark.parametrize("mode", ["callback", "batched"])
@pytest.mark.parametrize("integrator", ["RK4", "implicitfast"])
def test_the_bundled_gantry_under_the_issues_loads(tmp_path, integrator, mode):
    """Before the load estimate all six moves that start under these loads never arrived (0.15-0.93 mm off)."""
    sc, loads = _bundled_gantry_with_loads(tmp_path, integrator)
    result = run(sc, mode=mode)
    h = result.control_period
    kinds = []
    for name, mms in run_metrics(result).items():
        trace = result.axes[name]
        start, amplitude = loads[name]
        for move, mm in zip(trace.moves, mms, strict=True):
            assert mm.arrival_time is not None, (name, move.index)
            assert mm.switches_after == 0 and not move.final_approach, (name, move.index)
            if move.t_start > start:  # under the load from its start
                t_star = loaded_time(trace.model, move.x0, move.target, amplitude)
                assert mm.arrival_time <= 1.15 * t_star + 5 * h, (name, move.index, mm.arrival_time, t_star)
                kinds.append("under")
            elif abs(move.t_start - start) < 0.5 * h:  # the load appears with the move
                k0 = round(start / h)
                k1 = round((move.t_start + mm.arrival_time) / h)
                assert sign_changes(trace.control[k0 + 1:k1]) <= 4, (name, move.index)
                kinds.append("with")
    assert sorted(kinds) == ["under"] * 3 + ["with"] * 3


@pytest.mark.parametrize("mode", ["callback", "batched"])
def test_the_trace_holds_the_load_the_law_planned_each_tick_with(tmp_path, mode):
    """``AxisTrace.load_estimate`` beside the disturbance applied: 0 before the load (exactly: the nominal plant
    tells none), the applied load to 1e-12 of it from the second tick after it starts (the first tick at rest under
    the friction tells a load or a gain error alike; the second, under the same input, tells it again) to the end."""
    sc, loads = _bundled_gantry_with_loads(tmp_path)
    result = run(sc, mode=mode)
    h = result.control_period
    for name, trace in result.axes.items():
        start, amplitude = loads[name]
        k0 = round(start / h)
        est, applied = trace.load_estimate, trace.disturbance
        assert est.shape == applied.shape == result.time.shape
        assert np.all(est[:k0 + 1] == 0.0) and np.all(applied[:k0] == 0.0), name
        assert np.all(applied[k0:-1] == amplitude), name  # the run's load: stepped at k0, to the end
        np.testing.assert_allclose(est[k0 + 2:], amplitude, rtol=1e-12, err_msg=name)


@pytest.mark.parametrize("coulomb", [0.0, 0.5])
def test_a_load_beyond_the_bound_is_reported_not_hunted(coulomb):
    """A load of 1.5 x u_max pushing backward on an axis at rest: no input holds it, let alone brings it to a
    target. The law holds the bound that opposes the load and marks the move, this one and the next. With dry
    friction the ticks under the held bound cannot tell the load from a gain error by their input, but they move
    against it, which no gain error does (before, the law took the load for one and never learned it)."""
    axis = AxisModel(-0.5, 1.0, 5.0, coulomb=coulomb)
    plant = TickMap.zero_order_hold(axis.a, axis.b, 1e-3, coulomb=coulomb)
    law = ExactSampled(axis, 1e-3)
    law.set_target(0.0)
    x, v, outputs = 0.0, 0.0, []
    for k in range(300):
        u = law(x, v)
        outputs.append(u)
        x, v = plant.advance(x, v, u - 7.5 * (k >= 5), 1)
    assert law.load_blocked and law.load == pytest.approx(-7.5, rel=1e-12)
    assert outputs[:5] == [0.0] * 5 and all(u == axis.u_max for u in outputs[7:])  # the bound, held: no hunting
    law.set_target(0.1)
    assert not law.load_blocked
    assert law(x, v) == axis.u_max and law.load_blocked


def test_the_summary_reports_the_load_and_the_fitted_axis(tmp_path):
    """Per move, what the law had learned by its end: on the bundled gantry the issue's loads to ~1e-14, and on
    a frictionless gantry with a x 1.25, b x 0.8 inside the controller the refit's a and b (the plant's, to the
    difference between the discrete map's gain and the continuous b) beside the load."""
    sc, loads = _bundled_gantry_with_loads(tmp_path)
    for name, axis in summary(run(sc))["axes"].items():
        start, amplitude = loads[name]
        for move in axis["moves"]:
            expected = amplitude if move["t_start"] >= start else 0.0
            assert move["learned"]["load"] == pytest.approx(expected, rel=1e-12, abs=1e-12), (name, move["t_start"])
            assert move["learned"]["load_blocked"] is False
    sc = dataclasses.replace(_gantry(tmp_path, "RK4", {"x": (0.4, -10.0), "y": (0.4, 6.0), "z": (0.4, 2.0)},
                                     friction=False), mismatch_a=1.25, mismatch_b=0.8)
    for name, axis in summary(run(sc))["axes"].items():
        learned = axis["moves"][-1]["learned"]
        assert learned["load"] == pytest.approx({"x": -10.0, "y": 6.0, "z": 2.0}[name], rel=1e-6), name
        assert learned["fitted"]["a"] == pytest.approx(axis["a"], rel=1e-6), name
        assert learned["fitted"]["b"] == pytest.approx(axis["b"], rel=1e-3), name
        assert axis["moves"][-1]["arrival_time"] is not None, name


MODEL_ERRORS = [(0.8, 1.0), (1.25, 1.0), (1.0, 0.8), (1.0, 1.25), (0.8, 0.8), (1.25, 1.25), (0.8, 1.25), (1.25, 0.8)]


def _check_loads_and_model_error(tmp_path, integrator, mismatch, mode, worst_ratio):
    sc, loads = _bundled_gantry_with_loads(tmp_path, integrator)
    result = run(dataclasses.replace(sc, mismatch_a=mismatch[0], mismatch_b=mismatch[1]), mode=mode)
    for name, mms in run_metrics(result).items():
        trace = result.axes[name]
        start, amplitude = loads[name]
        for move, mm in zip(trace.moves, mms, strict=True):
            assert mm.arrival_time is not None, (name, move.index)  # inside 1e-6 m and 1e-6 m/s, to the move's end
            assert mm.switches_after == 0, (name, move.index)
            if move.plan is not None and move.plan.duration > 0.0:
                t_star = loaded_time(trace.model, move.x0, move.target, amplitude if move.t_start >= start else 0.0)
                assert mm.arrival_time <= worst_ratio * t_star, (name, move.index)


@pytest.mark.parametrize("mismatch", MODEL_ERRORS)
def test_the_bundled_gantry_under_loads_and_model_error_arrives_and_stays(tmp_path, mismatch):
    """The issue's loads with a, b x 0.8 / 1.25 inside the controller (implicitfast): before the load estimate every
    move under the load parked 3e-6 to 1e-5 m off the target with u = -load. Measured worst 1.18 x the loaded T* (z,
    a and b x 1.25; 1.92 before the final approach's friction rules, docs/robustness.md)."""
    _check_loads_and_model_error(tmp_path, "implicitfast", mismatch, "callback", 1.25)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["callback", "batched"])
@pytest.mark.parametrize("mismatch", MODEL_ERRORS)
def test_the_bundled_gantry_under_loads_and_model_error_on_rk4(tmp_path, mismatch, mode):
    """The same on the bundled model's own integrator, both stepping modes. Measured worst 1.47 x the loaded T*."""
    _check_loads_and_model_error(tmp_path, "RK4", mismatch, mode, 1.6)


def test_the_bundled_gantry_under_loads_and_model_error_batched(tmp_path):
    """Batched stepping under loads and a gain error (its held stretches end where a tick tells a load)."""
    _check_loads_and_model_error(tmp_path, "implicitfast", (1.0, 0.8), "batched", 1.25)


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["RK4", "implicitfast"])
def test_the_inline_gantry_under_loads_and_model_error(tmp_path, integrator):
    """With friction at 2 ms, loads of 10 % and 50 % and a or b x 0.8 / 1.25 inside the controller (48 axis-moves
    per integrator). Measured: all 48 arrive with implicitfast (worst miss 1.4e-8 m) and with RK4 (8.7e-8 m). Before
    the final approach's in-position window (``_settles``) y with b x 0.8 under the 10 % load ended in a relay cycle
    of the approach's friction compensation on RK4, +-2e-4 m/s within 8e-7 m of the target, to the end (45 of 48);
    before the final approach's friction rules (docs/robustness.md): 46 and 42."""
    arrived, worst = 0, 0.0
    for mismatch, fraction in itertools.product(MODEL_ERRORS, (0.1, 0.5)):
        loads = {k: (0.4, -fraction * b) for k, b in SMALLER_BOUND.items()}
        sc = _gantry(tmp_path, integrator, loads, duration=3.0)
        result = run(dataclasses.replace(sc, mismatch_a=mismatch[0], mismatch_b=mismatch[1]))
        for mms in run_metrics(result).values():
            arrived += mms[1].arrival_time is not None
            assert mms[1].switches_after == 0
            worst = max(worst, abs(mms[1].final_error[0]))
    assert arrived == 48 and worst <= 1e-6, (arrived, worst)


def test_the_final_approach_stops_inside_its_window_under_a_load_and_a_gain_error(tmp_path, monkeypatch):
    """y with b x 0.8 under the 10 % load on RK4, with the refit unable to fit (as before it could take a one-sign
    constant for a load): the move stops short in the friction's band and the final approach learns the load. It
    hunted (+-2e-4 m/s within 8e-7 m of the target, to the end) before it held the axis once the friction stops it
    within its window. Checked on the recorded MuJoCo state: at rest near the target from the arrival to the end."""
    monkeypatch.setattr(exact, "refit_tick_map", lambda *args: None)
    loads = {k: (0.4, -0.1 * b) for k, b in SMALLER_BOUND.items()}
    sc = _gantry(tmp_path, "RK4", loads, duration=3.0)
    result = run(dataclasses.replace(sc, mismatch_a=1.0, mismatch_b=0.8))
    mm = run_metrics(result)["y"][1]
    trace = result.axes["y"]
    assert trace.moves[1].final_approach and mm.arrival_time is not None and mm.switches_after == 0
    k = round((trace.moves[1].t_start + mm.arrival_time) / PERIOD)
    assert np.max(np.abs(trace.position[k:] - TARGETS["y"])) <= 1e-6
    assert np.max(np.abs(trace.velocity[k:])) <= 1e-6
    assert np.ptp(trace.control[k:]) == 0.0  # held: no input moves after the arrival


def test_a_one_sign_constant_the_friction_cannot_explain_is_fitted_as_a_load(tmp_path):
    """The same move with the refit: the constant of the bang's sliding ticks (one velocity sign) would be a negative
    friction, so it is the load, and the move arrives near the loaded optimum, no final approach (before: it stopped
    short in the friction's band and the approach took 2.3 x the loaded T*)."""
    loads = {k: (0.4, -0.1 * b) for k, b in SMALLER_BOUND.items()}
    sc = _gantry(tmp_path, "RK4", loads, duration=3.0)
    result = run(dataclasses.replace(sc, mismatch_a=1.0, mismatch_b=0.8))
    mm = run_metrics(result)["y"][1]
    trace = result.axes["y"]
    move = trace.moves[1]
    assert not move.final_approach and mm.arrival_time is not None and mm.switches_after == 0
    t_star = loaded_time(trace.model, move.x0, move.target, -0.1 * SMALLER_BOUND["y"])
    assert mm.arrival_time <= 1.05 * t_star, (mm.arrival_time, t_star)
    assert move.learned["load"] == pytest.approx(-0.1 * SMALLER_BOUND["y"], rel=1e-3)


def test_a_blocked_load_is_in_the_summary_and_the_table(tmp_path):
    """x under 1.5 x its bound pushing backward from 0.4 s, then asked to move forward: no input moves it there. The
    run says so, per move, in the summary (learned.load_blocked) and the table (arrival "blocked"); the carriage is
    pushed back against the opposing bound, held (one sign of u after the load is learned), not hunted."""
    sc = _gantry(tmp_path, "implicitfast", {"x": (0.4, -75.0)})
    result = run(sc)
    move = summary(result)["axes"]["x"]["moves"][1]
    assert move["learned"]["load_blocked"] is True and move["arrival_time"] is None
    row = next(line for line in table(result).splitlines() if line.startswith("x ") and line.split()[1] == "1")
    assert row.split()[5] == "blocked"
    trace = result.axes["x"]
    k = round(1.1 / PERIOD)
    assert np.all(trace.control[k:] == 50.0)  # the bound that opposes the load
    assert trace.velocity[-1] < 0.0  # the load wins: the axis is pushed back, as the physics says
    others = summary(result)["axes"]["y"]["moves"][1]
    assert others["learned"]["load_blocked"] is False and others["arrival_time"] is not None
