"""Path moves on the bundled gantry in MuJoCo: on the line, on time, at the goal; under a load and model error."""

from __future__ import annotations

import numpy as np
import pytest

import tmc_mujoco as tmc
from tmc_mujoco.resources import models_dir
from tmc_mujoco.scenario import from_dict


def _scenario(waypoints, duration=1.2, **extra):
    data = {"name": "line", "model": "cartesian3.xml", "duration": duration, "control_period": 0.001,
            "axes": {n: {"joint": n} for n in "xyz"}, "path": {"waypoints": waypoints}} | extra
    return from_dict(data, models_dir(), source="test")


def test_line_on_time_on_the_line_and_at_the_goal():
    r = tmc.run(_scenario([[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]]))
    p, h = r.path, r.control_period
    # the goal is 10 um. With dry friction the held-input bound (0.08 nm) no longer bounds every physics step: to
    # land on its planned tick through the friction's band, x brakes on its bound for its last 24 ticks and leaves
    # the line (measured 0.56 um)
    assert p.held_bound < 1e-9 and p.max_deviation < 1e-6
    metrics = tmc.run_metrics(r)
    for i, name in enumerate("xyz"):
        arrival = metrics[name][0].arrival_time
        assert arrival is not None and abs(arrival - p.plan.duration) <= 3.0 * h  # measured 1.39 ticks
        assert abs(r.axes[name].position[-1] - [0.3, 0.2, 0.1][i]) <= 1e-9


def test_polyline_every_axis_on_time_at_each_corner():
    wps = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, 0.1, 0.0], [0.3, 0.2, 0.1]]
    r = tmc.run(_scenario(wps, duration=1.8))
    p, h = r.path, r.control_period
    assert p.max_deviation < 2e-6  # measured 1.37 um
    metrics = tmc.run_metrics(r)
    # every axis at rest at its last corner on the tick the controller's plan ends that segment at
    ctl = p.controller_plan
    ends = np.cumsum([round(s.duration / h) for s in ctl.segments])
    for name in "yz":  # the axes that move on the last segment (x reached its goal at the second corner)
        assert metrics[name][0].arrival_time == pytest.approx(ends[-1] * h, abs=1e-9)
        # Each segment's plan has its switch and its end on ticks (a zero-order hold cannot switch the binding axis
        # inside a tick), up to ~1.5 ticks longer than the true line's: 1.45 + 0.63 + 1.52 ticks here, so the goal
        # is reached 3.59 ticks (measured) after the true polyline time though no corner is late.
        assert 0.0 <= metrics[name][0].arrival_time - p.plan.duration <= 4.0 * h
    # x arrives at the end of the second segment: within 3 ticks of the two segments' planned times
    t_x = p.plan.starts[2]
    assert metrics["x"][0].arrival_time == pytest.approx(ends[1] * h, abs=1e-9)
    assert abs(metrics["x"][0].arrival_time - t_x) <= 3.0 * h  # measured 2.07 ticks
    for i, name in enumerate("xyz"):
        assert abs(r.axes[name].position[-1] - wps[-1][i]) <= 1e-9


def test_disturbance_and_model_error_keep_it_on_the_line():
    extra = {"mismatch": {"a": 1.2, "b": 0.8},
             "disturbances": [{"axis": "y", "start": 0.1, "stop": 0.3, "amplitude": 3.0}]}
    r = tmc.run(_scenario([[0.0, 0.0, 0.0], [0.1, 0.4, -0.05]], **extra))
    assert r.path.max_deviation < 2e-6  # measured 0.54 um (tests/sim/test_path_robust.py: each effect alone)
    for i, name in enumerate("xyz"):
        assert abs(r.axes[name].position[-1] - [0.1, 0.4, -0.05][i]) <= 1e-9


def test_batched_path_run_is_bitwise_the_callback_run():
    sc = _scenario([[0.0, 0.0, 0.0], [0.2, 0.1, 0.0], [0.3, 0.2, 0.1]], duration=1.0)
    a, b = tmc.run(sc, mode="callback"), tmc.run(sc, mode="batched")
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)
    np.testing.assert_array_equal(a.path.step_pos, b.path.step_pos)
    assert a.path.max_deviation == b.path.max_deviation
    with pytest.raises(tmc.ScenarioError, match="unknown simulation mode 'rollout'"):
        tmc.run(sc, mode="rollout")
