"""The reproduction's hypotheses (why the paper's T* = 2.5545 s and peak 2.7559 m differ from the exact 2.5065 s),
which the stored report pins only as numbers: each solves its own equation, checked here from outside the study.
An input held at 0 for d seconds moves the paper's axis (a = 1) freely, x = x0 + v0*(e^d - 1), v = v0*e^d; the
optimum from there, integrated by scipy under its own bang-bang inputs, reaches the stated peak, and its time plus d
is the stated T*."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tmc_mujoco.apps.reproduce.paper import PAPER_REPORTED, REFERENCE, U_MAX, X0, A, B
from tmc_mujoco.apps.reproduce.studies import hypotheses
from tmc_mujoco.core.axis import AxisModel


def _peak_by_integration(model, x0, target):
    """The optimum's largest position, by scipy on x'' = a x' + b u with the plan's two inputs and switch time."""
    plan = model.plan(x0, target)
    u1, u2 = plan.controls
    t1 = plan.switch_time

    def rhs(t, y, u):
        return [y[1], model.a * y[1] + model.b * u]

    first = solve_ivp(rhs, (0.0, t1), x0, args=(u1,), rtol=1e-12, atol=1e-12, dense_output=True)
    second = solve_ivp(rhs, (t1, plan.duration), first.y[:, -1], args=(u2,), rtol=1e-12, atol=1e-12,
                       dense_output=True)
    ts = np.linspace(0.0, plan.duration, 20001)
    xs = np.where(ts <= t1, first.sol(np.minimum(ts, t1))[0], second.sol(np.maximum(ts, t1))[0])
    return float(xs.max()), plan.duration


@pytest.fixture(scope="module")
def hyp():
    return hypotheses(AxisModel(A, B, U_MAX).plan(X0, REFERENCE[0][1]))


def test_the_delay_that_matches_the_peak(hyp):
    h = hyp["input_delay_matching_peak"]
    d = h["delay"]
    x0 = (X0[0] + X0[1] * math.expm1(d), X0[1] * math.exp(d))  # a = 1, u = 0
    peak, t_star = _peak_by_integration(AxisModel(A, B, U_MAX), x0, REFERENCE[0][1])
    assert peak == pytest.approx(PAPER_REPORTED["table1"]["proposed"]["peak_output"], abs=1e-6)
    assert h["peak"] == pytest.approx(peak, abs=1e-6) and h["T_star"] == pytest.approx(t_star + d, rel=1e-9)
    assert 0.0 < d < 1e-3  # a fraction of a millisecond: far from the T* gap of 48 ms


def test_the_delay_and_the_bound_that_match_t_star(hyp):
    for key in ("input_delay_matching_T", "u_max_matching_T"):
        assert hyp[key]["T_star"] == pytest.approx(PAPER_REPORTED["T_star"], abs=1e-9), key
    d = hyp["input_delay_matching_T"]["delay"]
    x0 = (X0[0] + X0[1] * math.expm1(d), X0[1] * math.exp(d))
    peak, t_star = _peak_by_integration(AxisModel(A, B, U_MAX), x0, REFERENCE[0][1])
    assert t_star + d == pytest.approx(PAPER_REPORTED["T_star"], abs=1e-9)
    assert hyp["input_delay_matching_T"]["peak"] == pytest.approx(peak, abs=1e-6)
    u = hyp["u_max_matching_T"]["u_max"]
    peak, t_star = _peak_by_integration(AxisModel(A, B, u), X0, REFERENCE[0][1])
    assert t_star == pytest.approx(PAPER_REPORTED["T_star"], abs=1e-9) and u < U_MAX
    assert hyp["u_max_matching_T"]["peak"] == pytest.approx(peak, abs=1e-6)
    # neither matches both: each one's other quantity is off the paper's by more than its printed digits
    assert abs(hyp["input_delay_matching_T"]["peak"] - 2.7559) > 1e-3
    assert abs(hyp["u_max_matching_T"]["peak"] - 2.7559) > 1e-3
