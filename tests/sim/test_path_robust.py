"""Path moves on the bundled gantry (dry friction on every guide) under model error (+-20 % on a or b inside the
controller), under a load pulse, and nominal: the tool's distance from the line (from every physics step, measured
here from the waypoints), the arrival against the exact line time of the true plant, and the goal."""

from __future__ import annotations

import numpy as np
import pytest

import tmc_mujoco as tmc
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.line import plan_line
from tmc_mujoco.resources import models_dir
from tmc_mujoco.scenario import from_dict
from tmc_mujoco.summary import summary

LINE = [[0.0, 0.0, 0.0], [0.1, 0.4, -0.05]]  # y-bound
DIAGONAL = [[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]]  # x-bound
H = 0.001


def _run(waypoints, duration=2.0, models=None, **extra):
    data = {"name": "robust", "model": "cartesian3.xml", "duration": duration, "control_period": H,
            "axes": {n: {"joint": n} for n in "xyz"}, "path": {"waypoints": waypoints}} | extra
    return tmc.run(from_dict(data, models or models_dir(), source="test"))


def _distance_from_segment(points, p, q):
    """Distance [m] of each point (rows) from the segment p-q, past its ends to the end point."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    lam = np.clip((points - p) @ (q - p) / ((q - p) @ (q - p)), 0.0, 1.0)
    return np.linalg.norm(points - p - lam[:, None] * (q - p), axis=1)


def _arrival_ticks(r, goal, tol=1e-6):
    """Ticks from the start after which every axis stays within ``tol`` [m] of the goal (None: never)."""
    err = np.max([np.abs(r.axes[n].position - g) for n, g in zip("xyz", goal, strict=True)], axis=0)
    out = np.nonzero(err > tol)[0]
    return None if len(out) and out[-1] == len(err) - 1 else (out[-1] + 1 if len(out) else 0)


POLYLINE = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, 0.1, 0.0], [0.3, 0.2, 0.1]]

# (waypoints, scenario extra, deviation bound [m], lateness bound [ticks]); measured on the bundled gantry with its
# dry friction in the comments, and in brackets before the observer and the re-plans (frictionless: the input
# clipped, the plan kept)
CASES = {
    "b x 0.8": (LINE, {"mismatch": {"b": 0.8}}, 1e-6, 100),  # 0.47 um, 82 ticks (0.11 um, 98: the plan believes a
    # weaker axis)
    "b x 1.2": (LINE, {"mismatch": {"b": 1.2}}, 4e-6, 20),  # 1.75 um, 10 ticks (11 mm, 414 ticks)
    "a x 0.8": (LINE, {"mismatch": {"a": 0.8}}, 1e-8, 25),  # 3.4 nm, 15 ticks (7.8 mm, 396 ticks)
    "a x 1.2": (LINE, {"mismatch": {"a": 1.2}}, 2e-7, 5),  # 95 nm, 2.4 ticks (1.3 mm, 192 ticks)
    "load on y": (LINE, {"disturbances": [{"axis": "y", "start": 0.1, "stop": 0.3, "amplitude": -4.0}]}, 3e-7,
                  45),  # 0.11 um, 34 ticks (10 mm, 430 ticks)
    "b x 1.2 diagonal": (DIAGONAL, {"mismatch": {"b": 1.2}}, 6e-6, 20),  # 2.9 um, 12 ticks (134 mm, never)
    "load on x diagonal": (DIAGONAL, {"disturbances": [{"axis": "x", "start": 0.1, "stop": 0.3, "amplitude": -6.0}]},
                           3e-7, 50),  # 0.15 um, 38 ticks (69 mm, never)
}


def _polyline_distance(points, waypoints):
    segments = zip(waypoints, waypoints[1:], strict=False)
    return np.min([_distance_from_segment(points, p, q) for p, q in segments], axis=0)


def _true_line_time(r, waypoints):
    """The exact line time [s] through ``waypoints`` of the true plant (its identified axes), at rest at each."""
    axes = [r.axes[n].model for n in "xyz"]
    return sum(plan_line(axes, p, q).duration for p, q in zip(waypoints, waypoints[1:], strict=False))


# the README's test command runs one case of each kind (a gain error, a load on each line); the rest are slow
SLOW_CASES = {"a x 0.8", "a x 1.2", "b x 1.2 diagonal"}


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c in SLOW_CASES else c for c in CASES])
def test_on_the_line_and_at_the_goal_under_model_error_and_load(case):
    wps, extra, dev_bound, late_bound = CASES[case]
    r = _run(wps, **extra)
    assert _polyline_distance(r.path.step_pos, wps).max() <= dev_bound
    arrival = _arrival_ticks(r, wps[-1])
    assert arrival is not None and 0.0 <= arrival - _true_line_time(r, wps) / H <= late_bound
    for n, g in zip("xyz", wps[-1], strict=True):
        assert abs(r.axes[n].position[-1] - g) <= 1e-9
    if case.startswith(("b x 1.2", "load")):
        assert r.path.replans >= 1  # the saturated axis was re-planned on, not left to lag


@pytest.mark.parametrize("extra", [{"mismatch": {"b": 1.2}},
                                   pytest.param({"mismatch": {"a": 1.2}}, marks=pytest.mark.slow)])
def test_polyline_under_model_error(extra):
    r = _run(POLYLINE, duration=3.0, **extra)
    assert _polyline_distance(r.path.step_pos, POLYLINE).max() <= 1e-5  # measured 4.6 um (b), 95 nm (a)
    arrival = _arrival_ticks(r, POLYLINE[-1])
    assert arrival is not None and arrival - _true_line_time(r, POLYLINE) / H <= 160  # measured 123 ticks, 75
    for n, g in zip("xyz", POLYLINE[-1], strict=True):
        assert abs(r.axes[n].position[-1] - g) <= 1e-9


def test_a_load_that_pushes_while_braking_overshoots_but_lands():
    # x pushed on by 10 % of its bound while it brakes on its bound: it cannot stop by the goal (a known limit,
    # measured 8.2 mm past it); past the plan it goes bang-bang back and lands, 174 ticks late (it rang for
    # seconds with the saturated deadbeat alone)
    r = _run(DIAGONAL, disturbances=[{"axis": "x", "start": 0.4, "stop": 0.6, "amplitude": 6.0}])
    assert 1e-3 < _polyline_distance(r.path.step_pos, DIAGONAL).max() < 1e-2
    arrival = _arrival_ticks(r, DIAGONAL[-1])
    assert arrival is not None and arrival - _true_line_time(r, DIAGONAL) / H <= 220
    for n, g in zip("xyz", DIAGONAL[-1], strict=True):
        assert abs(r.axes[n].position[-1] - g) <= 1e-9


def test_dry_friction_on_the_line_and_at_the_goal():
    r = _run(LINE)  # the bundled gantry has dry friction on every guide
    assert all(r.axes[n].model.coulomb > 0.0 for n in "xyz")
    # y, the binding axis, brakes on its bound for its last 209 ticks to land on its planned tick through the
    # friction's band, and leaves the line meanwhile (measured 3.2 um)
    assert _polyline_distance(r.path.step_pos, LINE).max() <= 5e-6
    # the true line time: each axis's friction, which opposes its motion along the line, taken off its bounds
    direction = np.sign(np.subtract(LINE[1], LINE[0]))
    sliding = [AxisModel(m.a, m.b, m.u_max - c, m.u_min - c) for m, c in
               ((r.axes[n].model, r.axes[n].model.coulomb * np.sign(r.axes[n].model.b) * di)
                for n, di in zip("xyz", direction, strict=True))]
    t_true = plan_line(sliding, *LINE).duration
    arrival = _arrival_ticks(r, LINE[1])
    assert arrival is not None and 0.0 <= arrival - t_true / H <= 3.0  # measured 0.56 ticks
    for n, g in zip("xyz", LINE[1], strict=True):
        assert abs(r.axes[n].position[-1] - g) <= 1e-9


def test_a_path_run_reports_the_input_each_axis_lost():
    """A steady load of -4 N on y from 0.05 s to the end of a line: the summary says, per axis, what the path law
    measured (before, a path run reported nothing): y lost +4 N of its input per tick (the load, as the physics
    applies it), the others nothing."""
    r = _run(LINE, disturbances=[{"axis": "y", "start": 0.05, "stop": 2.0, "amplitude": -4.0}])
    axes = summary(r)["axes"]
    for n in "xyz":
        (move,) = axes[n]["moves"]
        learned = move["learned"]
        assert set(learned) == {"lost_input", "authority", "drift"}
        assert learned["lost_input"] == pytest.approx(4.0 if n == "y" else 0.0, rel=1e-9, abs=1e-9), n
