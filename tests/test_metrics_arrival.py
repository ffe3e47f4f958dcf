"""The arrival rule at its tolerance, on hand-made traces (no simulation): a state exactly at 1e-6 m (or m/s) of
the target is inside, one ulp-scale step beyond it is outside; a late excursion moves the arrival past it; the last
sample decides whether there is an arrival at all. These pin the rule the summaries' `arrival_time` follows, which
the stored golden outputs alone (compared with a tolerance) no longer do to the last digit."""

import math

import numpy as np
import pytest

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.metrics import move_metrics, not_arrived, run_metrics
from tmc_mujoco.result import AxisTrace, Move, RunResult

PERIOD = 0.01
TARGET = 0.0  # so that a position of +-1e-6 is an error of exactly +-1e-6


def _result(position, velocity=None):
    n = len(position)
    position = np.asarray(position, dtype=float)
    velocity = np.zeros(n) if velocity is None else np.asarray(velocity, dtype=float)
    time = np.arange(n) * PERIOD
    move = Move(index=0, t_start=0.0, t_end=(n - 1) * PERIOD, x0=(-0.2, 0.0), target=TARGET, plan=None)
    zeros = np.zeros(n)
    trace = AxisTrace(name="x", joint="x", model=AxisModel(a=0.0, b=1.0, u_max=1.0), u_hold=0.0,
                      position=position, velocity=velocity, control=zeros, disturbance=zeros, reference=zeros,
                      switching=zeros, moves=(move,))
    result = RunResult(scenario="hand", model_path="-", controller="hand", timestep=PERIOD, control_period=PERIOD,
                       duration=(n - 1) * PERIOD, time=time, qpos=position[:, None], qvel=velocity[:, None],
                       ctrl=zeros[:, None], axes={"x": trace})
    return result, trace, move


def _arrival(position, velocity=None):
    result, trace, move = _result(position, velocity)
    return move_metrics(result, trace, move).arrival_time


def _approach(last):
    """-0.2 -> TARGET in 5 ticks, then ``last``."""
    return [-0.2, -0.15, -0.1, -0.05, -0.01] + list(last)


def test_exactly_at_the_tolerance_is_inside():
    at = TARGET + 1e-6
    assert _arrival(_approach([at] * 5)) == pytest.approx(5 * PERIOD)
    assert _arrival(_approach([TARGET - 1e-6] * 5)) == pytest.approx(5 * PERIOD)


@pytest.mark.parametrize("offset", [1.0000001e-6, 1.5e-6, 1e-5])
def test_just_beyond_the_tolerance_never_arrives(offset):
    assert _arrival(_approach([TARGET + offset] * 5)) is None
    assert _arrival(_approach([TARGET - offset] * 5)) is None


def test_velocity_has_its_own_tolerance():
    pos = _approach([TARGET] * 5)
    vel = [0.0] * 5 + [1e-6] * 5
    assert _arrival(pos, vel) == pytest.approx(5 * PERIOD)
    vel = [0.0] * 5 + [1e-6, 1e-6, 1.01e-6, 0.0, 0.0]
    assert _arrival(pos, vel) == pytest.approx(8 * PERIOD)


def test_a_late_excursion_moves_the_arrival_past_it():
    assert _arrival(_approach([TARGET, TARGET, TARGET + 2e-6, TARGET, TARGET])) == pytest.approx(8 * PERIOD)


def test_the_last_sample_decides():
    result, trace, move = _result(_approach([TARGET] * 4 + [TARGET + 2e-6]))
    metrics = run_metrics(result)
    assert metrics["x"][0].arrival_time is None
    assert not_arrived(metrics) == [("x", 0)]
    assert math.isclose(metrics["x"][0].final_error[0], 2e-6, rel_tol=1e-9)
    result, trace, move = _result(_approach([TARGET + 5e-6] * 4 + [TARGET]))
    assert move_metrics(result, trace, move).arrival_time == pytest.approx(9 * PERIOD)
    assert not_arrived(run_metrics(result)) == []


def test_one_ulp_beyond_the_tolerance_is_outside():
    """The tolerance is an inclusive bound on |error| and |velocity|: the next float above 1e-6 is outside, for each
    of the two, on either side of the target."""
    above = math.nextafter(1e-6, math.inf)
    assert _arrival(_approach([TARGET + above] * 5)) is None
    assert _arrival(_approach([TARGET - above] * 5)) is None
    pos = _approach([TARGET] * 5)
    assert _arrival(pos, [0.0] * 5 + [above] * 5) is None
    assert _arrival(pos, [0.0] * 5 + [-above] * 5) is None
    assert _arrival(pos, [0.0] * 5 + [-1e-6] * 5) == pytest.approx(5 * PERIOD)


def test_an_excursion_on_the_last_tick_but_one():
    """Inside from tick 5, out by 1e-6 + 1 ulp on tick 8 only: the arrival is tick 9, the last sample."""
    above = math.nextafter(1e-6, math.inf)
    assert _arrival(_approach([TARGET, TARGET, TARGET, TARGET + above, TARGET])) == pytest.approx(9 * PERIOD)
