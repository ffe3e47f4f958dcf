"""The synchronized controller mode in MuJoCo: the axes of the bundled gantry arrive together at T_sync.

Independent checks: T_sync as the max of the axes' own T* (each planned alone), the metrics module's arrival test on
the measured trajectories, the input's first sign change against the executed plan's switch.
"""
from __future__ import annotations

import numpy as np
import pytest

from tmc_mujoco.apps import gantry
from tmc_mujoco.apps import move as move_app
from tmc_mujoco.core.sync import plan_synchronized
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.resources import models_dir
from tmc_mujoco.sim.model import identify_axes, load_model
from tmc_mujoco.sim.run import run


# --- MuJoCo: the synchronized controller mode --------------------------------------------------------------------
@pytest.fixture(scope="module")
def gantry_ids():
    return identify_axes(load_model(models_dir() / "cartesian3.xml"), {n: n for n in gantry.GANTRY_AXES})


@pytest.mark.parametrize(
    "start, targets, slowest",
    [
        ((0.0, 0.0, 0.0), (0.4, -0.1, 0.25), "x"),  # z up, scaled
        ((0.1, 0.0, 0.25), (-0.3, 0.1, -0.28), "x"),  # z down, scaled
        ((0.0, 0.0, -0.28), (0.03, -0.05, 0.28), "z"),  # z up, slowest
        ((0.0, 0.1, 0.28), (0.02, 0.1, -0.28), "z"),  # z down, slowest; y holds at its target
    ],
)
def test_mujoco_axes_arrive_together(gantry_ids, start, targets, slowest):
    models = [gantry_ids[n].model for n in gantry.GANTRY_AXES]
    sp = plan_synchronized(models, [(s, 0.0) for s in start], targets)
    assert gantry.GANTRY_AXES[sp.slowest] == slowest
    # T_sync independently of plan_synchronized: the max of the axes' own T*, each planned alone
    t_sync = max(m.plan((s, 0.0), t).duration for m, s, t in zip(models, start, targets, strict=True))
    assert sp.t_sync == t_sync
    result = run(move_app.move_scenario(start, targets, sp.t_sync))
    metrics = run_metrics(result)
    h = result.control_period
    for i, name in enumerate(gantry.GANTRY_AXES):
        mm = metrics[name][0]
        trace = result.axes[name]
        u = trace.control[:-1]
        assert mm.arrival_time is not None, name
        assert mm.final_error[0] == pytest.approx(0.0, abs=1e-9)
        if sp.plans[i].duration == 0.0:  # holds at its target
            assert mm.arrival_time == 0.0 and np.all(u == 0.0)
            continue
        assert abs(mm.arrival_time - t_sync) <= 2 * h, (name, mm.arrival_time, t_sync)
        if name == slowest:
            assert abs(mm.arrival_time - trace.moves[0].plan.duration) <= 2 * h  # its own T*
        else:
            lam = sp.scales[i]
            m = models[i]
            assert lam < 1.0
            assert u.max() <= lam * m.u_max * (1 + 1e-9) and u.min() >= lam * m.u_min * (1 + 1e-9), (name, lam)
            assert u.max() < m.u_max and u.min() > m.u_min


def test_synchronized_scenario_every_step_synchronized():
    from tmc_mujoco import scenario as scen

    s = scen.load(scen.resolve("sync_demo"))
    assert s.synchronized
    result = run(s)
    metrics = run_metrics(result)
    h = result.control_period
    n_moves = len(next(iter(s.axes.values())).reference)
    for k in range(n_moves):
        mms = {name: metrics[name][k] for name in s.axes}
        # An axis whose step is 0 holds: its measured start differs from rest only by rounding (~1e-18 m/s here),
        # so the planner sees a minute move, and the controller's rest band holds it at its target.
        moving = {n: mm for n, mm in mms.items() if abs(mm.target - mm.x0[0]) > 1e-9 or abs(mm.x0[1]) > 1e-9}
        assert moving
        t_sync = max(mm.analytic_time for mm in moving.values())
        for name, mm in mms.items():
            assert mm.arrival_time is not None
            expected = t_sync if name in moving else 0.0
            assert abs(mm.arrival_time - expected) <= 2 * h, (k, name, mm.arrival_time, expected)


def test_synchronized_hold_rejects_a_load(tmp_path):
    """sync_demo with a 20 N push while x holds: x returns to its set-point with its full force."""
    from dataclasses import replace

    from tmc_mujoco import scenario as scen
    from tmc_mujoco.resources import scenarios_dir

    base = scen.load(scenarios_dir() / "sync_demo.toml")
    ref = base.axes["x"].reference
    hold_steps = [i for i in range(1, len(ref)) if ref[i][1] == ref[i - 1][1]]
    assert hold_steps, "sync_demo has a step where x keeps its set-point"
    t0 = base.axes["x"].reference[hold_steps[0]][0]
    sc = replace(base, disturbances=(scen.Disturbance("x", t0 + 0.5, t0 + 0.55, 20.0),))
    r = run(sc)
    x = r.axes["x"]
    mm = run_metrics(r)["x"][hold_steps[0]]
    assert mm.arrival_time is not None and abs(mm.final_error[0]) <= 1e-6
    k = int(round((t0 + 0.55) / r.control_period))
    assert np.abs(x.control[k : k + 100]).max() > 1.0  # it pushes back with real force


def test_a_synchronized_moves_executed_plan_is_the_one_the_axes_ran():
    """What the recording and the figures draw (switch point, switch time, curve) for a synchronized move is its
    executed plan (scaled bounds, after any wait): its switch falls within a tick of the measured input's first sign
    change, which the own full-bound plan's does not for a scaled axis."""
    from tmc_mujoco.apps.move import move_scenario
    from tmc_mujoco.sim.run import run

    for goal in ((0.3, -0.2, 0.15), (0.1, 0.4, -0.05)):
        res = run(move_scenario((0.0, 0.0, 0.0), goal, 0.7))
        h = res.control_period
        scaled_or_delayed = 0
        for name, trace in res.axes.items():
            mv = trace.moves[0]
            u = np.asarray(trace.control)
            first = int(np.flatnonzero(u[1:] * u[:-1] < 0.0)[0]) + 1  # the tick the input changes sign
            t_switch = mv.t_start + mv.delay + mv.executed.switch_time
            assert abs(res.time[first] - t_switch) <= 1.5 * h, (goal, name)
            if mv.sync_plan is not None or mv.delay:
                scaled_or_delayed += 1
                assert abs(res.time[first] - (mv.t_start + mv.plan.switch_time)) > 5 * h, (goal, name)
        assert scaled_or_delayed >= 1
