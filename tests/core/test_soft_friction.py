"""The regularized dry friction law and the tick map that steps it, against integrations written here."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from soft_friction_ref import FA, REF, P, Q, brute_step, law, soft_map

from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.core.soft_friction import SoftFriction
from tmc_mujoco.errors import InvalidParameter


def test_regime_edges_are_where_the_clip_changes_sides():
    soft = SoftFriction(1e-3, 1, True, P, Q, 0.0, FA, REF)
    for u in (-5.0, -0.2, 0.0, 0.5, 4.0):
        v_bwd, v_fwd = soft.edges(u)
        # hand-solved: -REF*v = a0 -+ FA at the edges
        assert -REF * v_fwd == pytest.approx(P * v_fwd + Q * u - FA, rel=1e-12, abs=1e-12)
        assert -REF * v_bwd == pytest.approx(P * v_bwd + Q * u + FA, rel=1e-12, abs=1e-12)
        for v in (v_fwd + 1e-6, v_bwd - 1e-6, 0.5 * (v_fwd + v_bwd)):
            assert soft.acceleration(v, u) == pytest.approx(law(v, u), rel=1e-14, abs=1e-14)
        # the friction holds the axis at rest exactly when the input is within the friction
        assert (v_bwd <= 0.0 <= v_fwd) == (abs(Q * u) <= FA)


def test_fine_substeps_follow_the_clipped_ode():
    soft = SoftFriction(1e-5, 1, True, P, Q, 0.0, FA, REF)
    for v0, u in ((0.2, -4.0), (0.03, -1.0), (-0.05, 0.3), (0.0, 3.0)):
        sol = solve_ivp(lambda t, y, u=u: [y[1], law(y[1], u)], (0.0, 0.05), [0.0, v0], method="LSODA",
                        rtol=1e-12, atol=1e-14)
        x, v = 0.0, v0
        for _ in range(5000):
            x, v = soft.substep(x, v, u)
        assert x == pytest.approx(sol.y[0, -1], abs=1e-8) and v == pytest.approx(sol.y[1, -1], abs=1e-8)


@pytest.mark.parametrize("rk4, n_sub", [(True, 1), (True, 2), (False, 1), (False, 2)])
def test_tick_map_follows_the_law_through_the_band(rk4, n_sub):
    h = 1e-3
    tm, k = soft_map(h, n_sub, rk4)
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(150):
        v0 = rng.uniform(-0.4, 0.4) * rng.choice([1.0, 0.1, 0.01])
        u = rng.uniform(-5.0, 5.0)
        n = int(rng.integers(1, 120))
        x, v = 0.0, v0
        for _ in range(n * n_sub):
            x, v = brute_step(x, v, u, h, rk4, k)
        got = tm.advance(0.0, v0, u, n)
        worst = max(worst, abs(got[0] - x), abs(got[1] - v))
    assert worst <= 1e-13


def test_a_stop_under_a_brake_is_weaker_than_coulombs_near_standstill():
    # the physics behind the exact controller's extra ticks: below v_bwd the friction opposes the brake
    tm, _ = soft_map(1e-3, 1, True)
    coulomb = TickMap(tm.period, tm.alpha, tm.beta, tm.gamma, tm.delta, coulomb=tm.coulomb)
    x_soft, v_soft = tm.advance(0.0, 0.3, -5.0, 100)
    x_coul, v_coul = coulomb.advance(0.0, 0.3, -5.0, 100)
    assert v_coul < 0.0 and v_soft < 0.0  # both reversed: |u| beyond the friction
    assert x_soft > x_coul


def test_at_rest_within_the_friction_it_stays():
    tm, _ = soft_map(1e-3, 2, True)
    assert tm.advance(0.25, 0.0, 0.5, 1000) == (0.25, 0.0)


@pytest.mark.parametrize("kwargs, match", [
    ({"friction": 0.0}, r"^soft friction needs step > 0"),
    ({"ref": 0.2}, r"^soft friction reference damping 0.2 1/s must exceed"),
    ({"q": float("nan")}, r"^soft friction q must be a finite number"),
])
def test_bad_parameters_are_refused(kwargs, match):
    args = {"step": 1e-3, "n_sub": 1, "rk4": True, "p": -0.5, "q": 1.0, "s": 0.0, "friction": 0.7, "ref": 100.0}
    args.update(kwargs)
    with pytest.raises(InvalidParameter, match=match):
        SoftFriction(**args)


def test_soft_law_needs_friction_and_the_period():
    soft = SoftFriction(1e-3, 2, True, P, Q, 0.0, FA, REF)
    with pytest.raises(InvalidParameter, match=r"^tick map soft friction needs coulomb > 0"):
        TickMap(1e-3, 1e-3, 1.0, 1e-6, 1e-3, coulomb=0.75, soft=soft)


@pytest.mark.parametrize("kwargs, match", [
    ({"step": 0.0}, r"^soft friction needs step > 0"),
    ({"k": 0.0}, r"^soft friction needs step > 0"),
    ({"p": -0.5, "ref": 0.5}, r"^soft friction reference damping 0.5 1/s must exceed the axis's own drift -0.5"),
])
def test_the_boundaries_of_the_parameters_are_refused(kwargs, match):
    args = {"step": 1e-3, "n_sub": 1, "rk4": True, "p": -0.5, "q": 1.0, "s": 0.0, "friction": 0.7, "ref": 100.0}
    args.update(kwargs)
    with pytest.raises(InvalidParameter, match=match):
        SoftFriction(**args)


def test_a_reference_just_above_the_drift_is_accepted():
    soft = SoftFriction(1e-3, 1, True, -0.5, 1.0, 0.0, 0.7, 0.75)  # r + p = 0.25
    # the band's edges are then 4x the friction's reach: (-F' - q*u)/(r + p), (F' - q*u)/(r + p)
    assert soft.edges(0.2) == pytest.approx((-3.6, 2.0), rel=1e-15)


def _law_with_offset(soft, v, u):
    """The friction is whatever keeps the acceleration nearest -r*v, up to F', around a0 = p*v + q*u + s."""
    a0 = soft.p * v + soft.q * u + soft.s
    return float(np.median([a0 - soft.friction, -soft.ref * v, a0 + soft.friction]))


@pytest.mark.parametrize("s", [0.3, -0.45])
def test_the_input_independent_acceleration_shifts_the_law_and_its_band(s):
    soft = SoftFriction(1e-3, 1, True, P, Q, s, FA, REF)
    for u in (-2.0, -0.1, 0.0, 0.6, 3.0):
        v_bwd, v_fwd = soft.edges(u)
        # hand-solved: -REF*v = P*v + Q*u + s -+ FA at the edges
        assert v_fwd == pytest.approx((FA - Q * u - s) / (REF + P), rel=1e-14, abs=1e-16)
        assert v_bwd == pytest.approx(-(FA + Q * u + s) / (REF + P), rel=1e-14, abs=1e-16)
        for v in (v_fwd + 1e-3, v_bwd - 1e-3, 0.5 * (v_fwd + v_bwd), 0.4, -0.4):
            assert soft.acceleration(v, u) == pytest.approx(_law_with_offset(soft, v, u), rel=1e-14, abs=1e-15)


def _stages(soft, v, u):
    """The velocities one period visits, RK4's stages included, stepped here from the law written above."""
    h, out = soft.step, []
    for _ in range(soft.n_sub):
        if soft.rk4:
            k1 = _law_with_offset(soft, v, u)
            k2 = _law_with_offset(soft, v + h / 2 * k1, u)
            k3 = _law_with_offset(soft, v + h / 2 * k2, u)
            k4 = _law_with_offset(soft, v + h * k3, u)
            out += [v + h / 2 * k1, v + h / 2 * k2, v + h * k3]
            v = v + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        else:
            v = v + h * soft.k * _law_with_offset(soft, v, u)
        out.append(v)
    return out


@pytest.mark.parametrize("rk4, n_sub", [(True, 1), (True, 2), (False, 1), (False, 3)])
def test_the_margin_bounds_every_velocity_a_period_visits(rk4, n_sub):
    # a strongly damped axis with a large offset, far from the band and in it: the velocity moves at most
    # n_sub*h*k*(|p*v| + |q*u + s| + F') per period, to first order in h*|p| (the margin takes twice that)
    h, p, q, s = 1e-3, -5.0, 5.0, 3.0
    soft = SoftFriction(h, n_sub, rk4, p, q, s, 0.7, REF, 1.0 if rk4 else 1.0 / (1.0 - h * p))
    rng = np.random.default_rng(11)
    cases = [(10.0, 0.0), (-10.0, 0.0), (0.0, 10.0), (0.0, -10.0), (0.0, s / q), (3.0, -s / q), (-8.0, 9.0)]
    cases += list(zip(rng.uniform(-10.0, 10.0, 200), rng.uniform(-10.0, 10.0, 200), strict=True))
    tight = 0.0
    for v, u in cases:
        reach = max(abs(w - v) for w in _stages(soft, v, u))
        assert reach <= soft.margin(v, u)
        tight = max(tight, reach / soft.margin(v, u))
    # and no looser than that factor: a wider margin steps more periods substep by substep than it needs
    assert tight > 0.45
