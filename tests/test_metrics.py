"""move_metrics beyond the arrival rule (tests/test_metrics_arrival.py), on hand-made traces: the 2 % settling time
(and the band's other widths), the time window the reproduction's rows use, the move's samples (its start tick to
the tick its successor starts, the run's last sample for the last move), the planned and own times, the direction of
the peak, and the helpers' edge cases (an empty or one-sample move, integer inputs). Every expected value is read off
the trace by hand."""

from __future__ import annotations

import numpy as np
import pytest

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.metrics import first_time_within, move_metrics, move_slice, run_metrics, sign_changes
from tmc_mujoco.result import AxisTrace, Move, RunResult

H = 0.125  # a binary fraction: every tick time is exact, so the window's ends are too


def _run(position, control=None, velocity=None, moves=None, x0=(-1.0, 0.0), target=0.0, plan=None, **move_kw):
    n = len(position)
    position = np.asarray(position, dtype=float)
    velocity = np.zeros(n) if velocity is None else np.asarray(velocity, dtype=float)
    control = np.zeros(n) if control is None else np.asarray(control, dtype=float)
    moves = moves or (Move(0, 0.0, (n - 1) * H, x0, target, plan, **move_kw),)
    zeros = np.zeros(n)
    trace = AxisTrace(name="x", joint="x", model=AxisModel(0.0, 1.0, 1.0), u_hold=0.0, position=position,
                      velocity=velocity, control=control, disturbance=zeros, reference=zeros, switching=zeros,
                      moves=tuple(moves))
    return RunResult(scenario="hand", model_path="-", controller="hand", timestep=H, control_period=H,
                     duration=(n - 1) * H, time=np.arange(n) * H, qpos=position[:, None], qvel=velocity[:, None],
                     ctrl=control[:, None], axes={"x": trace})


def _mm(result, k=0, **kw):
    trace = result.axes["x"]
    return move_metrics(result, trace, trace.moves[k], **kw)


# 1 m step from -1 to 0: within 2 % (0.02 m) from tick 5 on, within 10 % from tick 3 on, at the target only at tick 7
STEP = [-1.0, -0.6, -0.2, -0.05, -0.03, 0.015, -0.02, 0.0, 0.0]


def test_settling_is_the_first_time_the_position_stays_in_the_band():
    r = _run(STEP)
    assert _mm(r).settling_time == 5 * H
    assert _mm(r, band=0.1).settling_time == 3 * H
    assert _mm(r, band=0.015).settling_time == 7 * H  # tick 5 (0.015) on the edge is in, tick 6 (0.02) is out
    # the band is relative to the step's length, 2 m here (so 0.04 m), from -1 m to 1 m: from tick 5 on
    r2 = _run([-1.0, -0.2, 0.6, 0.9, 0.94, 1.03, 0.965, 1.0, 1.0], x0=(-1.0, 0.0), target=1.0)
    assert _mm(r2).settling_time == 5 * H
    # a start above the target: the step's length is still 1 m
    r3 = _run([-x for x in STEP], x0=(1.0, 0.0), target=0.0)
    assert _mm(r3).settling_time == 5 * H


def test_a_move_of_zero_length_is_settled_from_its_start():
    r = _run([0.3, 0.31, 0.3], x0=(0.3, 0.0), target=0.3)
    assert _mm(r).settling_time == 0.0
    # a moving start is no step either: the band is of the position's step only
    assert _mm(_run([0.3, 0.5, 0.3], x0=(0.3, 2.0), target=0.3)).settling_time == 0.0


def test_the_window_restricts_the_samples():
    """Ticks 2..6 only (both ends of the window included): arrival and peaks from those."""
    pos = [-1.0, -0.5, -0.2, 0.0, 0.0, 0.3, 0.0, 0.0, 0.7]
    u = [1.0, 1.0, -1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 5.0]
    r = _run(pos, u)
    mm = _mm(r, window=(2 * H, 6 * H))
    assert mm.arrival_time == 6 * H and mm.peak_output == 0.3 and mm.final_error == (0.0, 0.0)
    assert mm.peak_control == 2.0  # the window's last sample (tick 6) is left out like a move's last
    assert _mm(r, window=(2 * H, 5 * H)).arrival_time is None  # ends at 0.3 m off
    assert _mm(r, window=(3 * H, 4 * H)).peak_output == 0.0  # ticks 3, 4
    assert _mm(r, window=(2 * H, 6 * H)).settling_time == 6 * H
    assert _mm(r).arrival_time is None  # the whole move ends 0.7 m off
    # a window on a later move is in absolute times
    moves = (Move(0, 0.0, 2 * H, (-1.0, 0.0), -0.2, None), Move(1, 2 * H, 8 * H, (-0.2, 0.0), 0.0, None))
    later = _mm(_run(pos, u, moves=moves), 1, window=(3 * H, 4 * H))
    assert later.arrival_time == H and later.peak_control == 0.0  # tick 3 is H after the move's start


def test_a_moves_samples_run_to_its_successors_first_tick():
    moves = (Move(0, 0.0, 3 * H, (-1.0, 0.0), 0.0, None), Move(1, 3 * H, 6 * H, (0.0, 0.0), 1.0, None))
    r = _run([-1.0, -0.5, 0.0, 0.0, 0.5, 1.0, 1.0], moves=moves)
    trace = r.axes["x"]
    assert move_slice(r, trace.moves[0]) == slice(0, 4)
    assert move_slice(r, trace.moves[1]) == slice(3, 7)
    # a move's end beyond the recorded run stops at its last sample
    late = Move(1, 3 * H, 50 * H, (0.0, 0.0), 1.0, None)
    assert move_slice(r, late) == slice(3, 7)
    mm = run_metrics(r)["x"]
    assert [m.arrival_time for m in mm] == [2 * H, 2 * H]
    assert [m.final_error[0] for m in mm] == [0.0, 0.0]


def test_planned_and_own_times():
    plan = AxisModel(0.0, 1.0, 1.0).plan((-1.0, 0.0), 0.0)  # T* = 2 s: 1 s each way at 1 m/s^2
    assert plan.duration == pytest.approx(2.0)
    r = _run(STEP, plan=plan)
    assert (_mm(r).own_time, _mm(r).analytic_time) == (plan.duration, plan.duration)
    r = _run(STEP, plan=plan, planned_time=2.5)  # a synchronized run's T_sync
    assert (_mm(r).own_time, _mm(r).analytic_time) == (plan.duration, 2.5)
    r = _run(STEP)
    assert (_mm(r).own_time, _mm(r).analytic_time) == (None, None)


@pytest.mark.parametrize(("x0", "target", "peak"), [((-1.0, 0.0), 0.0, 0.2), ((1.0, 0.0), 0.0, -0.4),
                                                     ((0.0, 1.0), 0.0, 0.2)])
def test_the_peak_is_the_extreme_toward_the_target(x0, target, peak):
    """Up (target above the start, or at it): the largest position; down: the smallest."""
    pos = [x0[0], 0.2, -0.4, 0.0, 0.0]
    assert _mm(_run(pos, x0=x0, target=target)).peak_output == peak


def test_the_final_velocity_is_the_last_samples():
    r = _run([-1.0, 0.0, 0.0], velocity=[0.0, 3.0, 2e-6])
    assert _mm(r).final_error == (0.0, 2e-6)


def test_helpers_on_edge_cases():
    assert sign_changes([1, -2, 0, 3]) == 2 and sign_changes(np.array([1, -1], dtype=np.int64)) == 1
    assert sign_changes([]) == 0 and sign_changes([0, 0]) == 0
    t = np.array([0.0, 0.1, 0.2])
    assert first_time_within(t, [1, 1, 1]) == 0.0  # integers as truth values
    assert first_time_within(t, [0, 1, 1]) == 0.1 and first_time_within(t, [1, 0, 1]) == 0.2
    assert first_time_within(np.array([0.5]), [True]) == 0.5  # one sample, inside
    assert first_time_within(np.array([0.5]), [False]) is None
    assert first_time_within(np.array([]), []) is None
    # a one-sample move: its only input is its own
    r = _run([0.0], control=[0.7], x0=(0.0, 0.0), target=0.0)
    assert _mm(r).peak_control == 0.7 and _mm(r).arrival_time == 0.0
    # two samples: the second input is the successor's
    assert _mm(_run([0.0, 0.0], control=[0.7, 3.0], x0=(0.0, 0.0), target=0.0)).peak_control == 0.7


def test_run_metrics_passes_the_tolerances_on():
    r = _run([-1.0, 0.0, 5e-6, 5e-6])
    assert run_metrics(r)["x"][0].arrival_time is None
    assert run_metrics(r, tol_pos=1e-5)["x"][0].arrival_time == H
    assert run_metrics(r)["x"][0].axis == "x"
