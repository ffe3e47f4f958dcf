"""The summary's numbers and the table's rows (tmc_mujoco.summary) on a hand-made run, without a simulation: every
field the stored golden outputs hold, each against the value read off the traces by hand (peaks, sign changes
before and after the arrival, the last sample's error, the move's last input left to the next move), the status
and the list of the moves that did not arrive, the caps (None when infinite), and a row per move with the lateness
in ticks and the switches after arrival.
"""

from __future__ import annotations

import dataclasses
import math
import types

import numpy as np
import pytest

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.result import AxisTrace, Move, RunResult
from tmc_mujoco.summary import LEGEND, summary, table

H = 0.01
# x: move 0 from -0.2 to 0 (ticks 0..6), move 1 from 0 to 0.1 (ticks 6..12); y: one move that never arrives
X_POS = [-0.2, -0.15, -0.05, 0.01, 0.0, 0.0, 0.0, 0.04, 0.12, 0.1, 0.1, 0.1, 0.1]
X_VEL = [0.0, 5.0, 8.0, 1.0, 0.0, 0.0, 0.0, 4.0, 3.0, 0.0, 0.0, 0.0, 0.0]
#       u per tick; the input at tick 6 is move 1's first, not move 0's
X_U = [2.0, 2.0, -1.5, -1.5, 0.5, 0.0, 3.0, -2.0, -2.0, 1.0, 0.0, 0.0, 0.0]
Y_POS = [0.0, 0.05, 0.1, 0.18, 0.22, 0.21, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2 + 2e-6]
Y_U = [1.0, 1.0, -1.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def _trace(name, model, position, velocity, control, moves, u_hold=0.0):
    zeros = np.zeros(len(position))
    return AxisTrace(name=name, joint=f"j{name}", model=model, u_hold=u_hold, position=np.asarray(position),
                     velocity=np.asarray(velocity), control=np.asarray(control), disturbance=zeros, reference=zeros,
                     switching=zeros, moves=tuple(moves))


@pytest.fixture(scope="module")
def run():
    n = len(X_POS)
    x_model = AxisModel(-0.5, 2.0, 3.0, -2.0, v_max=0.4, coulomb=0.1)
    y_model = AxisModel(0.0, 1.0, 1.0)
    x_moves = (Move(0, 0.0, 6 * H, (-0.2, 0.0), 0.0, None, planned_time=0.035, min_ticks=4),
               Move(1, 6 * H, 12 * H, (0.0, 0.0), 0.1, None, planned_time=0.02, final_approach=True,
                    learned={"load": 0.25, "load_blocked": False, "fitted": None}))
    y_moves = (Move(0, 0.0, 12 * H, (0.0, 0.0), 0.2, None, planned_time=0.05),)
    axes = {"x": _trace("x", x_model, X_POS, X_VEL, X_U, x_moves),
            "y": _trace("y", y_model, Y_POS, np.zeros(n), Y_U, y_moves, u_hold=0.3)}
    time = np.arange(n) * H
    return RunResult(scenario="hand", model_path="m.xml", controller="exact", timestep=0.001, control_period=H,
                     duration=(n - 1) * H, time=time, qpos=np.zeros((n, 2)), qvel=np.zeros((n, 2)),
                     ctrl=np.zeros((n, 2)), axes=axes)


def test_the_summary_of_every_move(run):
    s = summary(run)
    assert (s["scenario"], s["model"], s["controller"], s["timestep"], s["control_period"], s["duration"]) == (
        "hand", "m.xml", "exact", 0.001, H, pytest.approx(0.12))
    x, y = s["axes"]["x"], s["axes"]["y"]
    assert (x["joint"], x["a"], x["b"], x["u_min"], x["u_max"], x["u_hold"], x["coulomb"], x["v_max"]) == (
        "jx", -0.5, 2.0, -2.0, 3.0, 0.0, 0.1, 0.4)
    assert y["v_max"] is None and y["u_hold"] == 0.3 and y["u_min"] == -1.0
    m0, m1 = x["moves"]
    # move 0: inside from tick 4 (0.04 s after its start); peak the furthest x toward the target: 0.01
    assert m0["arrival_time"] == pytest.approx(0.04) and m0["analytic_time"] == 0.035
    assert m0["own_time"] is None  # no plan: nothing to plan the axis alone on
    assert m0["peak_output"] == 0.01 and m0["peak_control"] == 2.0  # u[6] = 3.0 is the next move's
    # u over ticks 0..5: + + - - + 0: two changes up to and including the arrival tick 4, none after it
    assert (m0["switches"], m0["switches_after_arrival"]) == (2, 0)
    assert m0["final_error"] == [0.0, 0.0] and m0["min_ticks"] == 4 and m0["final_approach"] is False
    assert (m0["t_start"], m0["x0"], m0["target"], m0["learned"]) == (0.0, [-0.2, 0.0], 0.0, None)
    # move 1 (ticks 6..12): inside from tick 9 (0.03 s); peak 0.12 (an overshoot); |u| up to 3.0 on ticks 6..11
    assert m1["arrival_time"] == pytest.approx(0.03) and m1["peak_output"] == 0.12 and m1["peak_control"] == 3.0
    assert (m1["switches"], m1["switches_after_arrival"]) == (2, 0)
    assert m1["final_approach"] is True and m1["learned"]["load"] == 0.25
    # y never stays inside: its last sample is 2e-6 off
    (ym,) = y["moves"]
    assert ym["arrival_time"] is None and ym["final_error"][0] == pytest.approx(2e-6, rel=1e-9)
    assert ym["peak_output"] == 0.22 and ym["switches"] == 2 and ym["switches_after_arrival"] == 0
    assert s["status"] == "not_arrived" and s["not_arrived"] == [{"axis": "y", "move": 0}]


def test_an_ok_summary_has_no_list_of_misses(run):
    n = len(Y_POS)
    axes = dict(run.axes)
    y = axes["y"]
    axes["y"] = _trace("y", y.model, [*Y_POS[:-1], 0.2], np.zeros(n), Y_U, y.moves, u_hold=0.3)
    s = summary(dataclasses.replace(run, axes=axes))
    assert s["status"] == "ok" and "not_arrived" not in s
    assert s["axes"]["y"]["moves"][0]["arrival_time"] == pytest.approx(0.06)


def test_the_table_has_a_row_per_move(run):
    lines = table(run).split("\n")
    assert lines[0] == "scenario hand  controller exact  control period 10 ms"
    rows = [line.split() for line in lines[2:5]]
    # axis, move, t_start, target, planned, arrival, (arrival - planned)/h, final error, switches(+after)
    assert rows[0] == ["x", "0", "0.000", "0.0000", "0.035000", "0.040000", "+0.500", "0.00e+00", "2"]
    assert rows[1] == ["x", "1", "0.060", "0.1000", "0.020000", "0.030000", "+1.000", "0.00e+00", "2"]
    assert rows[2][:6] == ["y", "0", "0.000", "0.2000", "0.050000", "never"] and rows[2][6:] == ["2.00e-06", "2"]
    assert "\n".join(lines[5:]) == LEGEND


def test_switches_after_arrival_are_shown_after_a_plus():
    """One move, inside from tick 2, its input changing sign twice after that: '1+2'."""
    pos, u = [-0.1, -0.05, 0.0, 0.0, 0.0, 0.0, 0.0], [1.0, -1.0, 0.0, 0.2, -0.2, 0.2, 0.0]
    n = len(pos)
    tr = _trace("x", AxisModel(0.0, 1.0, 1.0), pos, np.zeros(n), u, (Move(0, 0.0, (n - 1) * H, (-0.1, 0.0), 0.0,
                                                                             None, planned_time=0.02),))
    r = RunResult(scenario="s", model_path="m", controller="c", timestep=H, control_period=H, duration=(n - 1) * H,
                  time=np.arange(n) * H, qpos=np.zeros((n, 1)), qvel=np.zeros((n, 1)), ctrl=np.zeros((n, 1)),
                  axes={"x": tr})
    mm = run_metrics(r)["x"][0]
    assert (mm.arrival_time, mm.switches, mm.switches_after) == (pytest.approx(0.02), 1, 2)
    assert table(r).split("\n")[2].split()[-1] == "1+2"
    assert math.isclose(summary(r)["axes"]["x"]["moves"][0]["peak_control"], 1.0)


def test_the_tables_header_names_its_columns(run):
    head = table(run).split("\n")[1]
    assert head.split() == ["axis", "move", "t_start", "[s]", "target", "[m]", "planned", "[s]", "arrival", "[s]",
                            "arr-plan", "[ticks]", "final", "error", "[m]", "switches"]
    assert len(head) == len(table(run).split("\n")[2])  # the columns line up with the rows


def test_own_time_is_the_axis_plan_alone():
    """With a plan the move's own time is its T* (here 2 s: 1 s each way at 1 m/s^2), the planned time T_sync."""
    model = AxisModel(0.0, 1.0, 1.0)
    plan = model.plan((-1.0, 0.0), 0.0)
    n = 3
    tr = _trace("x", model, [-1.0, 0.0, 0.0], np.zeros(n), np.zeros(n),
                (Move(0, 0.0, 2 * H, (-1.0, 0.0), 0.0, plan, planned_time=2.5),))
    r = RunResult(scenario="s", model_path="m", controller="c", timestep=H, control_period=H, duration=2 * H,
                  time=np.arange(n) * H, qpos=np.zeros((n, 1)), qvel=np.zeros((n, 1)), ctrl=np.zeros((n, 1)),
                  axes={"x": tr})
    mv = summary(r)["axes"]["x"]["moves"][0]
    assert mv["own_time"] == pytest.approx(2.0, rel=1e-15) and mv["analytic_time"] == 2.5


def test_a_path_runs_fields_join_the_summary(run):
    """What a path run adds: the plan's duration as t_line, the deviation, its bound, the waypoints as lists, the
    re-plans; every other field stays."""
    plan = types.SimpleNamespace(duration=1.25, waypoints=((0.0, 0.0), (0.3, 0.1)))
    trace = types.SimpleNamespace(plan=plan, max_deviation=3e-7, held_bound=5e-7, replans=2)
    s = summary(dataclasses.replace(run, path=trace))
    assert (s["t_line"], s["max_path_deviation"], s["held_deviation_bound"], s["waypoints"], s["replans"]) == (
        1.25, 3e-7, 5e-7, [[0.0, 0.0], [0.3, 0.1]], 2)
    assert s["status"] == "not_arrived" and set(summary(run)) < set(s)


def test_a_move_without_a_planned_time_is_infeasible_in_the_table():
    """No T* (an infeasible start): 'infeasible' in the planned column, no lateness, the arrival as measured."""
    n = 3
    tr = _trace("x", AxisModel(1.0, 1.0, 1.0), [5.0, 0.0, 0.0], np.zeros(n), np.zeros(n),
                (Move(0, 0.0, 2 * H, (5.0, 9.0), 0.0, None),))
    r = RunResult(scenario="s", model_path="m", controller="c", timestep=H, control_period=H, duration=2 * H,
                  time=np.arange(n) * H, qpos=np.zeros((n, 1)), qvel=np.zeros((n, 1)), ctrl=np.zeros((n, 1)),
                  axes={"x": tr})
    assert table(r).split("\n")[2].split() == ["x", "0", "0.000", "0.0000", "infeasible", "0.010000", "0.00e+00", "0"]
    assert summary(r)["axes"]["x"]["moves"][0]["analytic_time"] is None
