"""The arrival rule does not depend on the run's length (tmc_mujoco.metrics): the paper axis 0 -> 40 m."""

from __future__ import annotations

import math

import pytest

from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.scenario import from_dict
from tmc_mujoco.sim.run import run

A, B, U = 1.0, 2.0, 3.0  # the paper axis: a [1/s], b [(m/s^2)/N], u_max [N]
TARGET = 40.0  # [m]


def _t_star_from_rest(target: float) -> float:
    """T* from (0, 0) to (target, 0) for a = 1, b*u = +-6, by hand.

    With w = a*x1 - x2, dw/dt = -b*u, and a*x2 + b*u grows by e^(a t) along an arc. Accelerating for t1, braking
    for t2: the first invariant gives target = 6 (t2 - t1); the velocities at the switch,
    6 (e^t1 - 1) = 6 (1 - e^-t2), give E^2 - 2E + e^(-target/6) = 0 for E = e^t1, so
    t1 = ln(1 + sqrt(1 - e^(-target/6))) and T* = 2 t1 + target/6.
    """
    acc = B * U
    t1 = math.log1p(math.sqrt(-math.expm1(-target / acc)))
    return 2.0 * t1 + target / acc


def test_hand_t_star_is_the_issue_number():
    assert _t_star_from_rest(TARGET) == pytest.approx(8.052, abs=5e-4)


def test_forty_metres_arrival_is_the_same_at_every_duration():
    t_star = _t_star_from_rest(TARGET)
    arrivals = {}
    for duration in (20.0, 30.0, 60.0):
        sc = from_dict({"model": "paper_axis", "duration": duration, "axes": {"x": {"reference": [[0.0, TARGET]]}}})
        mm = run_metrics(run(sc, mode="batched"))["x"][0]
        assert mm.analytic_time == pytest.approx(t_star, rel=1e-12)
        arrivals[duration] = mm.arrival_time
    assert all(t is not None and 0.0 <= t - t_star <= 2 * 0.001 for t in arrivals.values()), arrivals
    assert len(set(arrivals.values())) == 1, arrivals
