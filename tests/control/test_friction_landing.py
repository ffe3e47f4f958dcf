"""exact_pair, landing_ticks and lost_input (control/friction_landing.py) against friction arcs solved by hand and,
in the simulator's friction band, against the per-substep law stepped by brute force (tests/core/test_soft_friction.py:
the friction is whatever keeps the acceleration nearest the constraint's reference, up to its size).

Hand-solved sliding cases: on the exact hold of the double integrator at h = 1 (alpha = 1, beta = 1, gamma = 1/2,
delta = 1) with Coulomb friction c in input units, a tick sliding with velocity sign sigma is the frictionless tick of
``u - sigma*c``; so the pair onto a target solves ``1.5*e0 + 0.5*e1 = rx``, ``e0 + e1 = rv`` in the effective inputs.
"""

from __future__ import annotations

import math

import pytest
from soft_friction_ref import brute_step, soft_map

from tmc_mujoco.control.friction_landing import exact_pair, landing_ticks, lost_input
from tmc_mujoco.core.discrete import TickMap

C = 0.25


def di_map(delta_sign: float = 1.0) -> TickMap:
    """The double integrator's hold at h = 1 (b = +-1) with Coulomb friction C."""
    s = delta_sign
    return TickMap(1.0, 1.0, 1.0, 0.5 * s, s, coulomb=C)


@pytest.mark.parametrize(("x", "v", "target", "middle", "sigma", "pair"), [
    # 4 m free, 1 m asked: 1.5*e0 + 0.5*e1 = -1, e0 + e1 = -1 -> e = (-1/2, -1/2); u = e + C
    (0.0, 2.0, (3.0, 1.0), (0.0, 0), 1.0, (-0.25, -0.25)),
    # the mirror image: u = e - C
    (0.0, -2.0, (-3.0, -1.0), (0.0, 0), -1.0, (0.25, 0.25)),
    # two ticks coasting between (input C cancels the friction): 3.5*e0 + 0.5*e1 = -1, e0 + e1 = -1
    (0.0, 2.0, (7.0, 1.0), (C, 2), 1.0, (-1.0 / 6.0 + C, -5.0 / 6.0 + C)),
])
def test_exact_pair_clear_of_the_band_is_the_hand_solved_sliding_pair(x, v, target, middle, sigma, pair):
    got, affine = exact_pair(di_map(), x, v, target, -2.0, 2.0, middle=middle, sigma=sigma)
    assert got == pytest.approx(pair, abs=1e-12)
    assert affine == pytest.approx(pair, abs=1e-12)


def test_exact_pair_with_a_negative_gain():
    """delta = -1: the input pushes backwards and the friction offset has delta's sign, so sliding forward the tick
    is the frictionless one of ``u + C``: -1.5*e0 - 0.5*e1 = -1, -(e0 + e1) = -1 -> e = (1/2, 1/2), u = e - C."""
    got, affine = exact_pair(di_map(-1.0), 0.0, 2.0, (3.0, 1.0), -2.0, 2.0, sigma=1.0)
    assert got == pytest.approx((0.25, 0.25), abs=1e-12) and affine == pytest.approx((0.25, 0.25), abs=1e-12)


def test_exact_pair_out_of_bounds_is_none_with_the_sliding_pair_unclipped():
    got, affine = exact_pair(di_map(), 0.0, 2.0, (3.0, 1.0), -0.2, 2.0, sigma=1.0)
    assert got is None and affine == pytest.approx((-0.25, -0.25), abs=1e-12)


@pytest.mark.parametrize(("delta_sign", "v_prev", "u", "believed", "lost_true"), [
    (1.0, 0.5, 1.0, 0.0, 0.3),  # sliding forward, a load of 0.3 unknown
    (1.0, -0.5, -1.0, 0.1, -0.2),  # backward, 0.1 believed, -0.2 true
    (-1.0, 0.5, -1.0, 0.0, 0.15),  # delta < 0: the offset has delta's sign
    (-1.0, -0.5, 1.0, 0.05, 0.05),  # the belief right: nothing more lost
])
def test_lost_input_while_sliding(delta_sign, v_prev, u, believed, lost_true):
    """The plant's tick: v = v_prev + delta*(u - lost_true - sigma*delta_sign*C) (double integrator, h = 1). Both
    returned values by hand: the input lost, and the input the frictionless part saw, u - sigma*delta_sign*C."""
    tm = di_map(delta_sign)
    sigma = 1.0 if v_prev > 0.0 else -1.0
    v = v_prev + delta_sign * (u - lost_true - sigma * delta_sign * C)
    assert v * sigma > 0.0  # still sliding the same way: the hand-solved case holds
    lost, u_slide = lost_input(tm, v_prev, u, v, believed)
    assert lost == pytest.approx(lost_true, abs=1e-9)
    assert u_slide == pytest.approx(u - sigma * delta_sign * C, abs=1e-15)


def test_lost_input_in_the_band_is_none():
    """From rest with an input within the friction the soft law holds the axis: the input has no effect there."""
    tm, _ = soft_map(1e-3, 2, True)
    assert lost_input(tm, 0.0, 0.1 * tm.coulomb, 0.0) is None
    # sliding fast, clear of the band, the same map has the input's full effect
    got = lost_input(tm, 0.2, 2.0, tm.advance(0.0, 0.2, 2.0, 1)[1])
    assert got is not None and got[0] == pytest.approx(0.0, abs=1e-9)


def _brute(x, v, u, h, n_sub, k):
    for _ in range(n_sub):
        x, v = brute_step(x, v, u, h, True, k)
    return x, v


@pytest.mark.parametrize(("x", "v", "target"), [(0.0, 0.005, (1.0e-5, 0.0)), (0.0, -0.004, (-0.9e-5, 0.0)),
                                                (0.0, 0.0, (1e-6, 0.0)), (0.0, 0.003, (0.5e-5, 0.0))])
def test_exact_pair_into_the_band_lands_by_brute_force(x, v, target):
    """Stops and starts whose ticks cross the friction's band: the pair, stepped substep by substep on the law
    itself (not on the tick map), ends on the target."""
    h, n_sub = 1e-3, 2
    tm, k = soft_map(h, n_sub, True)
    sigma = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
    pair, _ = exact_pair(tm, x, v, target, -5.0, 5.0, sigma=sigma)
    assert pair is not None
    x1, v1 = _brute(x, v, pair[0], h, n_sub, k)
    x2, v2 = _brute(x1, v1, pair[1], h, n_sub, k)
    assert x2 == pytest.approx(target[0], abs=1e-12) and v2 == pytest.approx(target[1], abs=1e-10)


def test_landing_ticks_is_two_where_the_plain_pair_lands_and_two_where_none_does():
    """From 2 ticks before the stop the hand-solved pair lands within the bounds: 2. With bounds too narrow for every
    start given, none lands: 2 as well (the plan is followed to its last two ticks)."""
    tm = di_map()
    # the states 0, 1, 2 ticks before a stop at 0 of the braking plan u = -1 + C (net -1): v = n, x = -n^2/2
    states = [(-0.5 * n * n, float(n)) for n in range(5)]
    assert landing_ticks(tm, states, 0.0, -2.0, -2.0, 2.0, 1.0) == 2
    assert landing_ticks(tm, states, 0.0, -0.1, -0.1, 0.1, 1.0) == 2


# A damped map with a gain far from 1: the exact hold of a = -2, b = 3 at h = 0.1 with Coulomb friction 0.2
def damped_map() -> TickMap:
    return TickMap.zero_order_hold(-2.0, 3.0, 0.1, coulomb=0.2)


def test_exact_pair_on_a_damped_map_is_the_hand_solved_2x2():
    """From (0, 1) sliding forward to (0.3, 0.5): with beta = e^(-0.2), delta = 1.5*(1 - beta), gamma =
    1.5*(0.1 - (1 - beta)/2) and alpha = (1 - beta)/2 (the hold's closed forms), the effective inputs solve
    [[gamma + alpha*delta, gamma], [beta*delta, delta]] e = residual, and u = e + 0.2."""
    beta = math.exp(-0.2)
    alpha, delta = (1.0 - beta) / 2.0, 1.5 * (1.0 - beta)
    gamma = 1.5 * (0.1 - (1.0 - beta) / 2.0)
    rx = 0.3 - (0.0 + alpha * 1.0 + alpha * beta * 1.0)
    rv = 0.5 - beta * beta * 1.0
    m00, m01, m10, m11 = gamma + alpha * delta, gamma, beta * delta, delta
    det = m00 * m11 - m01 * m10
    e0, e1 = (rx * m11 - m01 * rv) / det, (m00 * rv - m10 * rx) / det
    got, affine = exact_pair(damped_map(), 0.0, 1.0, (0.3, 0.5), -10.0, 10.0, sigma=1.0)
    assert got == pytest.approx((e0 + 0.2, e1 + 0.2), rel=1e-9)
    assert affine == pytest.approx((e0 + 0.2, e1 + 0.2), rel=1e-9)


@pytest.mark.parametrize(("v_prev", "u"), [(0.5, -1.0), (0.2, 0.5), (-0.3, 0.5), (-0.2, -0.4)])
def test_lost_input_on_a_damped_map_braking_and_slow(v_prev, u):
    """Braking (the velocity falls toward 0, still sliding) and slow (|v| < 1 m/s) ticks, a load of 0.1 unknown:
    the lost input 0.1 and the sliding input u - sgn(v)*0.2 (delta > 0), whatever the size of delta."""
    tm = damped_map()
    sigma = math.copysign(1.0, v_prev)
    v = tm.beta * v_prev + tm.delta * (u - 0.1 - sigma * 0.2)
    assert v * sigma > 0.0
    lost, u_slide = lost_input(tm, v_prev, u, v)
    assert lost == pytest.approx(0.1, abs=1e-9) and u_slide == pytest.approx(u - sigma * 0.2, abs=1e-15)
