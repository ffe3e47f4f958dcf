"""Steady loads on the axes the other tests do not load: a drive mounted backward (gear -1, b < 0) and an unstable
axis (negative damping, a > 0). The reference T* is the 60-digit one of tests/decimal_ref.py (no part of the
package's planner), on the plant's numbers as the MJCF states them (damping, mass, gear, friction; not as the run
identifies them), with the accelerations the loaded plant has: b * (u + load) at the bounds, less the friction's
deceleration along the move (each move keeps one velocity sign, so the friction is a constant there)."""

from __future__ import annotations

import dataclasses
import itertools
from decimal import Decimal

import pytest
from decimal_ref import min_time

from tmc_mujoco.metrics import run_metrics, sign_changes
from tmc_mujoco.scenario import from_dict
from tmc_mujoco.sim.run import run

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
# Slide r carries both bodies (3 + 1 kg), damping 6 N*s/m, driven backward: a = -6/4, b = -1/4.
# Slide q carries 1 kg with damping -1.5 N*s/m (a = +1.5 1/s, unstable), gear 1: b = 1. No gravity.
XML = """<mujoco><option timestep="0.001" integrator="{integrator}" gravity="0 0 0" {noslip}/>
  <default><joint type="slide" range="-3 3"/><geom contype="0" conaffinity="0" size="0.02"/></default>
  <worldbody>
    <body><joint name="r" axis="1 0 0" damping="6" {fr}/><geom mass="3"/>
      <body><joint name="q" axis="0 1 0" damping="-1.5" {fq}/><geom mass="1"/></body></body>
  </worldbody>
  <actuator><motor joint="r" gear="-1" ctrlrange="-20 20"/><motor joint="q" ctrlrange="-8 8"/></actuator>
</mujoco>"""
# (mass carried [kg], damping [N*s/m], gear, u bounds, dry friction [N], the move's target [m])
AXES = {"r": (4.0, 6.0, -1.0, (-20.0, 20.0), 0.9, -0.3), "q": (1.0, -1.5, 1.0, (-8.0, 8.0), 0.4, 0.2)}
PERIOD = 0.002
LOAD_AT, MOVE_AT = 0.4, 1.0


def _scenario(tmp_path, integrator, loads, friction):
    fr = {f"f{k}": f'frictionloss="{v[4]}"' if friction else "" for k, v in AXES.items()}
    path = tmp_path / f"signs_{integrator}_{friction}.xml"
    path.write_text(XML.format(integrator=integrator, noslip='noslip_iterations="20"' if friction else "", **fr))
    return from_dict({
        "model": str(path), "duration": 2.4, "control_period": PERIOD, "controller": "exact",
        "axes": {k: {"initial": [0.0, 0.0], "reference": [[0.0, 0.0], [MOVE_AT, v[5]]]} for k, v in AXES.items()},
        "disturbances": [{"axis": k, "start": LOAD_AT, "stop": 2.4, "amplitude": a} for k, a in loads.items()],
    })


def reference_time(name, x0, load, friction) -> float:
    """T* of the loaded plant from x0 to the axis's target, from the MJCF's numbers alone (see the module)."""
    mass, damping, gear, (u_min, u_max), coulomb, target = AXES[name]
    a, b = -damping / mass, gear / mass
    accs = sorted((b * (u_min + load), b * (u_max + load)))
    drag = (coulomb / mass if friction else 0.0) * (1.0 if target > x0[0] else -1.0)  # opposes the motion
    return float(min_time(Decimal(a), Decimal(accs[1]) - Decimal(drag), Decimal(accs[0]) - Decimal(drag),
                          Decimal(x0[0]) - Decimal(target), Decimal(x0[1])))


def _check(result, loads, friction):
    h = result.control_period
    for name, mms in run_metrics(result).items():
        trace, mm = result.axes[name], mms[1]
        move = trace.moves[1]
        assert abs(move.x0[0]) <= 1e-6 and abs(move.x0[1]) <= 1e-6, (name, move.x0)  # the load caught at rest
        t_star = reference_time(name, move.x0, loads[name], friction)
        assert mm.arrival_time is not None, name
        assert t_star - 2 * h <= mm.arrival_time <= 1.15 * t_star + 5 * h, (name, mm.arrival_time, t_star)
        if not friction:  # the map is affine: the loaded plant's discrete optimum, within two ticks of T*
            assert mm.arrival_time <= t_star + 2 * h, (name, mm.arrival_time, t_star)
        assert mm.switches_after == 0 and not move.final_approach, name
        assert move.learned["load"] == pytest.approx(loads[name], rel=1e-9), name


@pytest.mark.parametrize("integrator,sign,fraction,friction",
                         list(itertools.product(INTEGRATORS, (1.0, -1.0), (0.1, 0.5), (False, True))))
def test_a_backward_drive_and_an_unstable_axis_under_a_steady_load(tmp_path, integrator, sign, fraction, friction):
    """Loads of 10 % and 50 % of the bound, both signs, from rest before the move. Measured: 0.06-0.93 ticks after
    the reference T* without friction, 0.58-1.73 with it (at most 1.0093 x), 1-2 sign changes, none after."""
    loads = {k: sign * fraction * v[3][1] for k, v in AXES.items()}
    _check(run(_scenario(tmp_path, integrator, loads, friction)), loads, friction)


@pytest.mark.parametrize("integrator", ["RK4", "implicitfast"])
def test_the_same_batched(tmp_path, integrator):
    loads = {"r": -10.0, "q": 4.0}
    _check(run(_scenario(tmp_path, integrator, loads, True), mode="batched"), loads, True)


@pytest.mark.parametrize("mode", ["callback", "batched"])
@pytest.mark.parametrize("integrator,sign,friction", list(itertools.product(INTEGRATORS, (1.0, -1.0), (False, True))))
def test_a_load_that_appears_during_the_move_is_absorbed(tmp_path, integrator, sign, friction, mode):
    """Half the bound, 0.1 s into the move (on the first bang): it arrives, with at most 4 sign changes of u from
    the load's first tick to the arrival and none after (measured: 1-2)."""
    loads = {k: sign * 0.5 * v[3][1] for k, v in AXES.items()}
    sc = _scenario(tmp_path, integrator, loads, friction)
    sc = dataclasses.replace(sc, disturbances=tuple(dataclasses.replace(d, start=MOVE_AT + 0.1)
                                                    for d in sc.disturbances))
    result = run(sc, mode=mode)
    k_load = round((MOVE_AT + 0.1) / PERIOD)
    for name, mms in run_metrics(result).items():
        trace, mm = result.axes[name], mms[1]
        assert mm.arrival_time is not None, name
        k_arrive = round((trace.moves[1].t_start + mm.arrival_time) / PERIOD)
        assert sign_changes(trace.control[k_load:k_arrive]) <= 4, name
        assert mm.switches_after == 0 and not trace.moves[1].final_approach, name
