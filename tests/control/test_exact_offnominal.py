"""The exact sampled law from off-nominal states, where its tick planner finds no landing sequence.

Unstable axes (a > 0) next to the edge of their feasible velocity band: the exact optimum hovers for seconds within
e^(-a*T) of the edge velocity, closer than double precision resolves, so no sequence of ticks lands within a few
ticks of T* and the law takes its fallback (``ExactSampled._onto_curve``: the constant input whose tick ends on the
switching curve). The plant is written here: the exact zero-order-hold map of ``x1' = x2, x2' = a x2 + b u`` from
``scipy.linalg.expm`` of the augmented matrix, not the package's arcs.

Kills the mutation "the fallback returns 0": with u = 0 the drift ``a*x2`` pushes the velocity out of the band in one
tick and the target is lost.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from tmc_mujoco import AxisModel
from tmc_mujoco.control import ExactSampled, make_controller


def zoh(a: float, b: float, h: float):
    """(Phi, Gamma) with x(k+1) = Phi x(k) + Gamma u(k), exact for a constant u over the tick."""
    m = np.zeros((3, 3))
    m[0, 1], m[1, 1], m[1, 2] = 1.0, a, b
    e = expm(m * h)
    return e[:2, :2], e[:2, 2]


def in_band(axis: AxisModel, v: float) -> bool:
    """The target is reachable only from -A_pos/a < v < -A_neg/a (a > 0): the drift beats any input outside."""
    lo, hi = -axis.acc_pos / axis.a, -axis.acc_neg / axis.a
    return lo < v < hi


def closed_loop(axis, h, x0, max_ticks, tol=1e-9):
    """Run the exact law on the expm plant; returns (ticks to arrival or None, inputs, reason)."""
    phi, gam = zoh(axis.a, axis.b, h)
    ctl = make_controller("exact", axis, h)
    ctl.set_target(0.0)
    x = np.array(x0, dtype=float)
    inputs = []
    for k in range(max_ticks):
        if abs(x[0]) <= tol and abs(x[1]) <= tol:
            return k, inputs, "arrived"
        u = ctl(float(x[0]), float(x[1]))
        assert axis.u_min <= u <= axis.u_max
        inputs.append(u)
        x = phi @ x + gam * u
        if not in_band(axis, float(x[1])):
            return None, inputs, "left the feasible band"
    return None, inputs, "did not arrive"


@pytest.fixture
def fallback_calls(monkeypatch):
    """Record the calls of the fallback (so each case is known to exercise it), without changing it."""
    calls = []
    original = ExactSampled._onto_curve

    def spy(self, xi, v, u1, u2):
        u = original(self, xi, v, u1, u2)
        calls.append((xi, v, u1, u2, u))
        return u

    monkeypatch.setattr(ExactSampled, "_onto_curve", spy)
    return calls


FAST = AxisModel(5.0, 1.0, 1.0)  # band (-0.2, 0.2) m/s
ASYM = AxisModel(2.0, -1.0, 1.0, -3.0)  # b < 0, asymmetric: band (-1.5, 0.5) m/s
CASES = {"fast": (FAST, 0.01, (1.0, 1.5, 2.0, 3.0, 4.0)), "asym": (ASYM, 0.005, (6.0, 7.0, 8.0, 8.5, 9.0, 9.5, 10.0))}


def _fallback_states(axis, h, distances):
    """Grid states moving toward the target just inside either band edge whose first tick takes the fallback
    (which ones do depends on rounding inside the planner, so they are found, not listed)."""
    lo, hi = axis.velocity_bounds
    found = []
    original = ExactSampled._onto_curve
    for x in distances:
        # of the band's width; from 3e-3 of it (6 mm/s at a = 2) the fallback's first input may push along the
        # motion, which the tests below do not expect: the edge is then beyond a tick's reach, nothing to hold off
        for d in (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6, 1e-7, 1e-8):
            for v in (lo + d * (hi - lo), hi - d * (hi - lo)):
                ctl = ExactSampled(axis, h)
                ctl.set_target(0.0)
                seen = []
                ctl._onto_curve = lambda *args, seen=seen, ctl=ctl: seen.append(1) or original(ctl, *args)
                ctl(-math.copysign(x, v), v)
                if seen:
                    found.append((-math.copysign(x, v), v))
    return found


@pytest.mark.parametrize("name", CASES)
def test_fallback_input_keeps_the_state_in_the_band(name):
    """Moving toward the target just inside the band edge: the input must point the acceleration away from the
    edge (b*u of the sign of -v, opposing most of the drift a*v), and the state after the tick (expm plant) must
    still be feasible and closer to the target."""
    axis, h, distances = CASES[name]
    states = _fallback_states(axis, h, distances)
    assert len(states) >= 10, "the grid must exercise the fallback"
    phi, gam = zoh(axis.a, axis.b, h)
    for xi, v in states:
        ctl = ExactSampled(axis, h)
        ctl.set_target(0.0)
        u = ctl(xi, v)
        assert u != 0.0 and math.copysign(1.0, axis.b * u) == -math.copysign(1.0, v), (xi, v, u)
        assert abs(axis.b * u) >= 0.5 * axis.a * abs(v), (xi, v, u)  # it opposes most of the drift
        x1 = phi @ np.array([xi, v]) + gam * u
        assert in_band(axis, float(x1[1])), (xi, v, u, x1)
        assert abs(x1[0]) < abs(xi)


@pytest.mark.slow
@pytest.mark.parametrize("name", CASES)
def test_fallback_then_landing_on_an_independent_plant(name):
    """From states whose first tick takes the fallback, the closed loop on the expm plant arrives within two ticks
    of T* (T* from the planner; the arrival from the plant)."""
    axis, h, distances = CASES[name]
    states = _fallback_states(axis, h, distances)
    assert len(states) >= 10
    for x0 in states:
        t_star = axis.plan(x0).duration
        ticks, inputs, why = closed_loop(axis, h, x0, int(t_star / h) + 50)
        assert ticks is not None, (x0, t_star, why)
        assert t_star - 1e-9 <= ticks * h <= t_star + 2 * h + 1e-9, (x0, t_star, ticks * h)
        # the first input decelerates: it holds the velocity inside the edge the state moves along
        assert math.copysign(1.0, axis.b * inputs[0]) == -math.copysign(1.0, x0[1])


def test_outside_the_band_pushes_toward_it():
    """Beyond the band of an unstable axis nothing reaches the target; the law applies the full bound that
    decelerates (u = the bound whose acceleration has the sign of -v), never the one that speeds it up. A new
    controller per state: consecutive calls are consecutive ticks to the law (their velocity steps tell it loads)."""
    for axis in (FAST, ASYM, AxisModel(1.0, 2.0, 3.0)):
        lo, hi = axis.velocity_bounds
        for v in (hi * 1.01, hi + 1.0, lo * 1.01, lo - 1.0):
            for x in (-1.0, 0.0, 1.0):
                ctl = make_controller("exact", axis, 0.01)
                ctl.set_target(0.0)
                u = ctl(x, v)
                assert axis.b * u == pytest.approx(axis.acc_neg if v > 0 else axis.acc_pos, rel=1e-15), (axis, x, v, u)


@pytest.mark.parametrize("axis,h,x0", [(FAST, 0.01, (2.0, -0.19999)), (FAST, 0.01, (-3.0, 0.19999)),
                                       (ASYM, 0.005, (-9.5, 0.494)), (ASYM, 0.005, (-10.0, 0.494))])
def test_fallback_states_near_the_edge_arrive(axis, h, x0):
    """a > 0, moving toward the target just inside the band edge (1e-4 of it at a = 5, T* 10-15 s; 6 mm/s of it at
    a = 2, T* 20 s): the optimum's final arc starts within e^(-a t2) of the edge, below double precision, and a
    final arc from the edge itself (to rounding) stays on it and drives past the target. The law keeps the velocity
    1e-12 of the band inside the edge (the drift then takes it off by itself) and brakes from there: measured 1-2
    ticks after T*, one sign change."""
    t_star = axis.plan(x0).duration
    ticks, inputs, why = closed_loop(axis, h, x0, int((t_star + 1.0) / h))
    assert ticks is not None, why
    assert ticks * h <= t_star + 2 * h + 1e-9, (ticks * h, t_star)
    assert sum(1 for p, q in zip(inputs, inputs[1:], strict=False) if p * q < 0.0) <= 2
