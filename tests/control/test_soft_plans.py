"""Tick plans on maps with dry friction near standstill (control/soft_plans.py), without MuJoCo.

Expected values: hand-solved inputs on affine maps with small exact entries; on the simulator's regularized friction
law, the end state stepped here substep by substep from the law itself (tests/soft_friction_ref.py) and a plan built
forward from inputs chosen here (its start is where that plan must begin to end at rest on the target).
"""

from __future__ import annotations

import numpy as np
import pytest
from soft_friction_ref import brute_step, soft_map

from tmc_mujoco.control.soft_plans import Sliding, free_pair, refine_pair, stop_input
from tmc_mujoco.core.discrete import TickMap

H = 1e-3
U = 8.0  # the bounds (the law's friction is 1.5 N over a gear of 2: 0.75 in units of u)


def _brute(x, v, blocks, rk4=True, n_sub=2):
    """The state after ``blocks`` of (input, ticks), stepped substep by substep from the law."""
    _, k = soft_map(H, n_sub, rk4)
    for u, n in blocks:
        for _ in range(n * n_sub):
            x, v = brute_step(x, v, u, H, rk4, k)
    return x, v


def _stop_by_bisection(x, v, blocks, lo, hi, rk4=True):
    """The last tick's input that ends at rest after ``blocks``, by bisection on the stepped law."""
    def v_end(u):
        return _brute(x, v, [*blocks, (u, 1)], rk4)[1]
    f_lo = v_end(lo)
    for _ in range(64):  # 2^-64 of the bounds' width: below an ulp of any input
        mid = 0.5 * (lo + hi)
        if (v_end(mid) > 0.0) == (f_lo > 0.0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_stop_input_on_an_affine_map_by_hand():
    tm = TickMap(1.0, 1.0, 0.5, 0.25, 2.0)  # v+ = 0.5*v + 2*u: at rest after u = -v/4
    assert stop_input(tm, 0.3, 1.2, -1.0, 1.0) == pytest.approx(-0.3, rel=1e-15)
    assert stop_input(tm, 0.3, -2.0, -1.0, 1.0) == pytest.approx(0.5, rel=1e-15)
    tm_neg = TickMap(1.0, 1.0, 0.5, -0.25, -2.0)  # the input pushes backwards
    assert stop_input(tm_neg, 0.0, 1.2, -1.0, 1.0) == pytest.approx(0.3, rel=1e-15)
    assert stop_input(tm_neg, 0.0, -2.5, -1.0, 1.0) == pytest.approx(-0.625, rel=1e-15)  # 0 < v+(lo) = 0.75 < 1


def test_stop_input_out_of_reach_is_the_nearer_bound():
    tm = TickMap(1.0, 1.0, 0.5, 0.25, 2.0)
    # -v/4 = -1.5 is below the bounds: the lower bound leaves 0.5*6 - 2 = 1, the upper 5
    assert stop_input(tm, 0.0, 6.0, -1.0, 1.0) == -1.0
    assert stop_input(tm, 0.0, -6.0, -1.0, 1.0) == 1.0
    # the bound that stops exactly is returned as it is (no search): u = -v/4 = 1 with v = -4
    assert stop_input(tm, 0.0, -4.0, -1.0, 1.0) == 1.0
    assert stop_input(tm, 0.0, 4.0, -1.0, 1.0) == -1.0


@pytest.mark.parametrize("rk4", [True, False])
@pytest.mark.parametrize("v", [0.006, 0.001, -0.004, 0.0002])
def test_stop_input_through_the_soft_band_ends_at_rest(rk4, v):
    # velocities a tick's reach (|u| <= 8: ~8 mm/s) from rest, inside the unsaturated band (~0.05 m/s wide)
    tm, _ = soft_map(H, 2, rk4)
    u = stop_input(tm, 0.0, v, -U, U)
    assert -U <= u <= U
    assert u == pytest.approx(_stop_by_bisection(0.0, v, [], -U, U, rk4), abs=1e-9)
    assert abs(_brute(0.0, v, [(u, 1)], rk4)[1]) <= 1e-13


@pytest.mark.parametrize("rk4", [True, False])
def test_stop_input_beyond_a_ticks_reach_on_the_soft_map_is_the_brake(rk4):
    tm, _ = soft_map(H, 2, rk4)
    assert stop_input(tm, 0.0, 0.08, -U, U) == -U and stop_input(tm, 0.0, -0.03, -U, U) == U


def _affine_step(tm, x, v, u):
    return x + tm.alpha * v + tm.gamma * u, tm.beta * v + tm.delta * u


@pytest.mark.parametrize(("n1", "n2"), [(0, 0), (2, 1), (1, 3)])
def test_free_pair_lands_an_affine_map_on_the_target(n1, n2):
    tm = TickMap(1.0, 1.0, 0.5, 0.25, 2.0)
    xi, v, first, second = -3.0, 0.5, 1.0, -0.5
    got = free_pair(tm, tm.gamma, tm.delta, xi, v, first, n1, second, n2)

    def end(ua, ub):
        x, w = xi, v
        for u in [first] * n1 + [ua] + [second] * n2 + [ub]:
            x, w = _affine_step(tm, x, w, u)
        return np.array([x, w])

    # the end is affine in (u_a, u_b): solved here from its columns
    f0 = end(0.0, 0.0)
    jac = np.column_stack([end(1.0, 0.0) - f0, end(0.0, 1.0) - f0])
    assert got == pytest.approx(tuple(np.linalg.solve(jac, -f0)), rel=1e-13)
    assert end(*got) == pytest.approx([0.0, 0.0], abs=1e-13)


def test_free_pair_of_an_input_with_no_effect_is_none():
    tm = TickMap(1.0, 1.0, 0.5, 0.25, 2.0)
    assert free_pair(tm, 0.0, 0.0, -1.0, 0.0, 1.0, 1, -1.0, 1) is None


def test_sliding_is_the_map_with_the_friction_of_its_sign():
    tm = TickMap(1.0, 1.0, 0.5, 0.25, 2.0, coulomb=0.2)
    for sigma in (1.0, -1.0):
        sl = Sliding(tm, sigma)
        # friction as an input offset sigma*c*sgn(delta), even against the velocity's actual sign
        x, v = 0.0, -0.1 * sigma
        for _ in range(3):
            x, v = _affine_step(tm, x, v, 0.6 - sigma * 0.2)
        assert sl.advance(0.0, -0.1 * sigma, 0.6, 3) == pytest.approx((x, v), rel=1e-14, abs=1e-16)
        assert sl.advance(0.4, -0.1, 0.6, 0) == (0.4, -0.1)
        assert sl.propagate(0.0, 1.0, 2) == pytest.approx((1.5, 0.25), rel=1e-14)


@pytest.mark.parametrize("rk4", [True, False])
@pytest.mark.parametrize(("v0", "blocks", "ua"), [
    (0.0, ((U, 30), (-U, 25)), 3.2),  # a rest-to-rest move: push, u_a, brake, u_b stops it in the band
    (0.25, ((-U, 12), (-U, 3)), -2.5),  # braking from a slide
    (-0.1, ((U, 20), (-0.6 * U, 18)), 1.0),  # away from the target first, then back
    (0.0, ((U, 30), (-U, 25)), U),  # the free tick on its bound: the solution is there
])
def test_refine_pair_lands_on_the_target_through_the_band(rk4, v0, blocks, ua):
    (first, n1), (second, n2) = blocks
    # built forward: u_b stops the axis after the plan's ticks, and the start is where that plan ends on the target
    ub = _stop_by_bisection(0.0, v0, [(first, n1), (ua, 1), (second, n2)], -U, U, rk4)
    x_end, v_end = _brute(0.0, v0, [(first, n1), (ua, 1), (second, n2), (ub, 1)], rk4)
    assert abs(v_end) <= 1e-12 and -U < ub < U
    xi = -x_end
    tm, _ = soft_map(H, 2, rk4)
    sliding = free_pair(Sliding(tm, 1.0), tm.gamma, tm.delta, xi, v0, first, n1, second, n2)  # the guess
    tol = (1e-12, 1e-11)
    got = refine_pair(tm, xi, v0, (first, n1), (second, n2), [sliding], -U, U, tol, (-U, U))
    assert got is not None
    x, w = _brute(xi, v0, [(first, n1), (got[0], 1), (second, n2), (got[1], 1)], rk4)
    assert abs(x) <= 2e-12 and abs(w) <= 2e-11
    assert got == pytest.approx((ua, ub), abs=1e-6) and -U <= min(got) and max(got) <= U


@pytest.mark.parametrize(("v0", "blocks", "ua"), [
    (0.0, ((U, 30), (-U, 25)), 3.2),
    (-0.1, ((U, 20), (-0.6 * U, 18)), 1.0),
])
def test_refine_pair_without_a_guess_starts_from_the_blocks(v0, blocks, ua):
    # no sliding solution: either block's input for u_a, with the input that then stops the axis for u_b
    (first, n1), (second, n2) = blocks
    ub = _stop_by_bisection(0.0, v0, [(first, n1), (ua, 1), (second, n2)], -U, U)
    xi = -_brute(0.0, v0, [(first, n1), (ua, 1), (second, n2), (ub, 1)])[0]
    tm, _ = soft_map(H, 2, True)
    got = refine_pair(tm, xi, v0, (first, n1), (second, n2), [None], -U, U, (1e-12, 1e-11), (-U, U))
    assert got == pytest.approx((ua, ub), abs=1e-6)


def test_refine_pair_with_no_solution_within_the_bounds_is_none():
    tm, _ = soft_map(H, 2, True)
    # ten ticks of the bound cannot stop a 3 m/s slide: no pair of inputs lands it
    got = refine_pair(tm, -0.05, 3.0, (-U, 4), (-U, 4), [(-U, -U)], -U, U, (1e-12, 1e-11), (-U, U))
    assert got is None
