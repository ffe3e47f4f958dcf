"""refit_tick_map: the fitted map and load against the plant the ticks were made from, and the acceptance of a fit at
its boundary.

The ticks are made here from a known plant, the exact hold of another axis (drift, gain, load and friction chosen), plus
a residual orthogonal to the fit's regressors: least squares then recovers the plant exactly and leaves that residual,
so its size relative to ``tol * max|delta*u|`` is known in advance, and a residual 0.1 % inside the tolerance is
accepted while one 0.1 % outside is refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from soft_friction_ref import SLIDE, brute_step, soft_map

from tmc_mujoco.control.refit import refit_tick_map
from tmc_mujoco.core.discrete import TickMap

H = 0.01
TOL = 1e-3


def _orthogonal(rows: np.ndarray, seed: int) -> np.ndarray:
    """A vector orthogonal to the columns of ``rows``, scaled to max |w| = 1."""
    w = np.random.default_rng(seed).standard_normal(rows.shape[0])
    q, _ = np.linalg.qr(rows)
    w -= q @ (q.T @ w)
    return w / np.abs(w).max()


def _ticks(plant: TickMap, load: float, size: float, friction: bool, seed: int = 1, coulomb: float | None = None,
           both_signs: bool = False):
    """Twelve ticks (v, u, v+) of ``plant`` under ``load`` [units of u], with a residual of max size ``size`` times
    the fit's tolerance, orthogonal to the regressors (v, u, 1) or, with friction, (v, u + load, -sgn v);
    ``coulomb`` [units of u] overrides the plant's friction (a negative one: a fit that comes out below zero);
    ``both_signs`` alternates the velocity's sign."""
    offset = plant.friction_offset if coulomb is None else coulomb * math.copysign(1.0, plant.delta)
    v = np.linspace(0.05, 0.6, 12)  # one velocity sign, clear of zero
    if both_signs:
        v = v * np.resize([1.0, -1.0], v.size)
    u = np.array([1.5, -0.5, 0.8, 1.5, -1.0, 0.3, 1.2, -0.7, 0.9, 1.4, -0.2, 0.6])
    sigma = np.sign(v)
    v_next = plant.beta * v + plant.delta * (u + load) - sigma * plant.delta * offset + plant.c2
    third = -sigma if friction else np.ones_like(v)
    rows = np.column_stack([v, u + load if friction else u, third])
    v_next = v_next + size * TOL * float(np.abs(plant.delta * u).max()) * _orthogonal(rows, seed)
    return list(zip(v.tolist(), u.tolist(), v_next.tolist(), strict=True))


@pytest.mark.parametrize(("a_ratio", "b_ratio", "load"), [(1.0, 1.2, 0.3), (1.3, 0.8, -0.2), (0.7, 1.0, 0.0)])
@pytest.mark.parametrize("a", [-2.0, 0.0, 1.5])
def test_fit_recovers_the_plant_just_inside_the_tolerance(a, a_ratio, b_ratio, load):
    model_map = TickMap.zero_order_hold(a, 2.0, H)
    plant = TickMap.zero_order_hold(a * a_ratio, 2.0 * b_ratio, H)
    got = refit_tick_map(model_map, _ticks(plant, load, 0.999, friction=False), 8, TOL)
    assert got is not None
    fitted, fitted_load = got
    assert fitted.beta == pytest.approx(plant.beta, rel=1e-12)
    assert fitted.delta == pytest.approx(plant.delta, rel=1e-10)
    assert fitted_load == pytest.approx(load, abs=1e-9)
    # alpha follows from beta (the hold's dx+/dv = h*phi1(a*h)); gamma scales with delta where the drift is kept
    assert fitted.alpha == pytest.approx(plant.alpha, rel=1e-10)
    if a_ratio == 1.0:
        assert fitted.gamma == pytest.approx(plant.gamma, rel=1e-10)


@pytest.mark.parametrize("a", [-2.0, 0.0, 1.5])
def test_fit_is_refused_just_outside_the_tolerance(a):
    model_map = TickMap.zero_order_hold(a, 2.0, H)
    plant = TickMap.zero_order_hold(a, 2.4, H)
    assert refit_tick_map(model_map, _ticks(plant, 0.3, 1.001, friction=False), 8, TOL) is None
    assert refit_tick_map(model_map, _ticks(plant, 0.3, 0.999, friction=False), 8, TOL) is not None


@pytest.mark.parametrize(("coulomb", "size", "accepted"), [(0.25, 0.999, True), (0.25, 1.001, False),
                                                          (0.0, 0.999, True)])
def test_friction_fit_boundary_and_values(coulomb, size, accepted):
    """With dry friction and no load seen: (v, u, -sgn v) are the regressors, the friction a third unknown; the
    plant's friction (0.25 or none, against the model's 0.4) is recovered in input units."""
    model_map = TickMap.zero_order_hold(-1.0, 2.0, H, coulomb=0.4)
    plant = TickMap.zero_order_hold(-1.3, 2.4, H, coulomb=coulomb)
    got = refit_tick_map(model_map, _ticks(plant, 0.0, size, friction=True), 8, TOL)
    assert (got is not None) == accepted
    if accepted:
        fitted, load = got
        assert (fitted.beta, fitted.delta) == pytest.approx((plant.beta, plant.delta), rel=1e-10)
        assert fitted.coulomb == pytest.approx(coulomb, abs=1e-9) and load == 0.0


@pytest.mark.parametrize("size", [0.999, 1.001])
def test_friction_fit_under_a_known_load_keeps_the_frictions_deceleration(size):
    """A load seen, one velocity sign: a load and a friction error look the same, so the model's friction
    deceleration (delta0*c0) is kept and the constant is the load: by hand L - c_p + delta0*c0/delta_p for v > 0."""
    model_map = _with_constants(TickMap.zero_order_hold(-1.0, 2.0, H, coulomb=0.4), 0.0, 2e-4)
    plant = _with_constants(TickMap.zero_order_hold(-1.3, 2.4, H, coulomb=0.25), 0.0, 2e-4)
    got = refit_tick_map(model_map, _ticks(plant, 0.1, size, friction=True), 8, TOL, load=0.1)
    assert (got is not None) == (size < 1.0)
    if got is not None:
        fitted, load = got
        assert (fitted.beta, fitted.delta) == pytest.approx((plant.beta, plant.delta), rel=1e-10)
        assert fitted.coulomb * fitted.delta == pytest.approx(0.4 * model_map.delta, rel=1e-12)
        assert load == pytest.approx(0.1 - 0.25 + model_map.delta * 0.4 / plant.delta, abs=1e-9)


@pytest.mark.parametrize(("k", "updated"), [(1.001, True), (0.999, False)])
def test_the_known_load_is_kept_within_the_fits_resolution(k, updated):
    """Frictionless, a load of 0.3 known: the plant's differs by k times the fit's resolution (tol*max|delta*u| in
    velocity): beyond it the fitted load is returned, within it the known one."""
    for c2 in (0.0, 2e-4):  # the map's own constant is not part of the load
        model_map = _with_constants(TickMap.zero_order_hold(-1.0, 2.0, H), 0.0, c2)
        plant = _with_constants(TickMap.zero_order_hold(-1.0, 2.4, H), 0.0, c2)
        u_max = 1.5  # the largest |u| of the ticks
        true_load = 0.3 + k * TOL * u_max
        fitted, load = refit_tick_map(model_map, _ticks(plant, true_load, 0.0, friction=False), 8, TOL, load=0.3)
        assert load == pytest.approx(true_load if updated else 0.3, abs=1e-12)


@pytest.mark.parametrize(("k", "accepted"), [(0.999, True), (1.001, False)])
def test_a_friction_fit_below_zero_is_clamped_within_the_tolerance(k, accepted):
    """A fitted friction of -k*tol*max|u| (the plant pushed along its motion) from ticks of both velocity signs:
    within the tolerance it is rounding and comes back as 0, beyond it the fit is refused."""
    model_map = TickMap.zero_order_hold(-1.0, 2.0, H, coulomb=0.4)
    plant = TickMap.zero_order_hold(-1.0, 2.4, H)
    got = refit_tick_map(model_map, _ticks(plant, 0.0, 0.0, friction=True, coulomb=-k * TOL * 1.5, both_signs=True),
                         8, TOL)
    assert (got is not None) == accepted
    if accepted:
        assert got[0].coulomb == 0.0 and got[0].delta == pytest.approx(plant.delta, rel=1e-10)


@pytest.mark.parametrize("push", [1.001 * TOL * 1.5, 0.5])
def test_under_one_velocity_sign_a_negative_friction_is_a_load(push):
    """Under one velocity sign a constant cannot be told from a friction error; one that a friction cannot explain
    (the plant pushed along its motion) is a load, with the friction's deceleration kept as modelled. Hand-solved:
    the plant steps v+ = beta*v + delta_p*(u + push) (sigma = +1, no friction), the map's friction F = 0.4 decelerates
    by delta_m*F, so the load is push + F*delta_m/delta_p and the friction in the fitted gain F*delta_m/delta_p."""
    model_map = TickMap.zero_order_hold(-1.0, 2.0, H, coulomb=0.4)
    plant = TickMap.zero_order_hold(-1.0, 2.4, H)
    fitted, load = refit_tick_map(model_map, _ticks(plant, 0.0, 0.0, friction=True, coulomb=-push), 8, TOL)
    ratio = model_map.delta / plant.delta
    assert fitted.delta == pytest.approx(plant.delta, rel=1e-10)
    assert fitted.beta == pytest.approx(plant.beta, rel=1e-12)
    assert fitted.coulomb == pytest.approx(0.4 * ratio, rel=1e-10)
    assert load == pytest.approx(push + 0.4 * ratio, rel=1e-9)


def test_too_few_ticks_or_one_input_determine_no_map():
    model_map = TickMap.zero_order_hold(-1.0, 2.0, H)
    plant = TickMap.zero_order_hold(-1.0, 2.4, H)
    seen = _ticks(plant, 0.0, 0.0, friction=False)
    assert refit_tick_map(model_map, seen[:7], 8, TOL) is None and refit_tick_map(model_map, seen[:8], 8, TOL)
    one_input = [(v, 1.0, plant.beta * v + plant.delta * 1.0) for v, _, _ in seen]
    assert refit_tick_map(model_map, one_input, 8, TOL) is None  # a gain error and a load look the same


@pytest.mark.parametrize("rk4", [True, False])
def test_the_simulators_friction_law_is_carried_over_to_the_fitted_axis(rk4):
    """A plant with 1.4 x the damping, 1.2 x the gear and 0.8 x the friction of the model, its sliding ticks stepped
    on the friction law itself (tests/soft_friction_ref.py): the fitted map's law near standstill is the plant's.
    Its drift comes out exact on RK4 and to first order in h*a on Euler (log(beta)/h of Euler's map is
    -log(1 - h*a)/h), Euler's implicit damping factor m/(m + h*c) to second; its gain is the model's times the fitted
    delta's ratio, the plant's only to first order in the drift's change times the period (delta also carries
    phi1(a*h)), and the friction's size with it."""
    h, n_sub = 1e-3, 2
    model_map, _ = soft_map(h, n_sub, rk4)
    mass, damp, gear, fric = SLIDE
    plant = (mass, 1.4 * damp, 1.2 * gear, 0.8 * fric)
    seen = []
    for v, u in zip(np.linspace(0.2, 0.6, 12), [3.0, -1.0, 2.0, 3.0, -2.0, 1.0, 2.5, -1.5, 2.0, 3.0, -0.5, 1.5],
                    strict=True):
        x1, v1 = 0.0, v
        for _ in range(n_sub):
            x1, v1 = brute_step(x1, v1, u, h, rk4, 1.0 if rk4 else mass / (mass + h * plant[1]), plant)
        seen.append((float(v), u, v1))
    fitted, load = refit_tick_map(model_map, seen, 8, 1e-7)
    soft, p_plant, q_plant = fitted.soft, -plant[1] / mass, plant[2] / mass
    first_order = abs(p_plant - model_map.soft.p) * h * n_sub
    assert load == 0.0 and fitted.coulomb == pytest.approx(plant[3] / plant[2], rel=1e-9)
    assert soft.p == pytest.approx(p_plant, rel=1e-9 if rk4 else 2 * h * abs(p_plant))
    assert soft.q == pytest.approx(q_plant, rel=first_order)
    assert soft.friction == pytest.approx(plant[3] / mass, rel=first_order)
    assert soft.k == (1.0 if rk4 else pytest.approx(mass / (mass + h * plant[1]), rel=(h * p_plant) ** 2))
    assert (soft.ref, soft.step, soft.n_sub, soft.rk4) == (model_map.soft.ref, h, n_sub, rk4)


def _with_constants(tm: TickMap, c1: float, c2: float) -> TickMap:
    """The same map with state-independent terms (a gravity hold's rounding, say)."""
    return TickMap(tm.period, tm.alpha, tm.beta, tm.gamma, tm.delta, c1, c2, coulomb=tm.coulomb, soft=tm.soft)


@pytest.mark.parametrize("coulomb", [0.0, 0.3])
def test_the_maps_own_constants_are_kept_and_are_not_a_load(coulomb):
    """The model map's c1, c2 (1e-4 m, 2e-4 m/s here) belong to the map: the plant that has them too shows no load,
    and the fitted map carries them over unchanged; a frictionless fit has no friction."""
    model_map = _with_constants(TickMap.zero_order_hold(-1.0, 2.0, H, coulomb=coulomb), 1e-4, 2e-4)
    plant = _with_constants(TickMap.zero_order_hold(-1.0, 2.4, H, coulomb=coulomb), 1e-4, 2e-4)
    fitted, load = refit_tick_map(model_map, _ticks(plant, 0.0, 0.5, friction=coulomb != 0.0), 8, TOL)
    assert load == pytest.approx(0.0, abs=1e-9) and (fitted.c1, fitted.c2) == (1e-4, 2e-4)
    assert fitted.delta == pytest.approx(plant.delta, rel=1e-10) and fitted.coulomb == pytest.approx(coulomb, abs=1e-9)
    # a load of 0.2 on top of them is the load, not the constants
    fitted, load = refit_tick_map(model_map, _ticks(plant, 0.2, 0.5, friction=False), 8, TOL)
    if coulomb == 0.0:
        assert load == pytest.approx(0.2, abs=1e-9)


def test_a_fit_whose_gain_has_the_wrong_sign_is_refused():
    """Ticks of a plant whose input pushes the other way (delta < 0 against the model's > 0): no map of this axis,
    with or without friction (the friction branch would read its friction as g/delta with delta's sign wrong)."""
    for model_c, plant_c in ((0.0, 0.0), (0.3, 0.3), (0.3, 0.0)):  # the last: a friction fit of about 0
        model_map = TickMap.zero_order_hold(-1.0, 2.0, H, coulomb=model_c)
        plant = TickMap.zero_order_hold(-1.0, -2.0, H, coulomb=plant_c)
        assert refit_tick_map(model_map, _ticks(plant, 0.0, 0.0, friction=model_c != 0.0), 8, TOL) is None
    # under a known load, one velocity sign (the friction's deceleration kept)
    model_map = TickMap.zero_order_hold(-1.0, 2.0, H, coulomb=0.3)
    plant = TickMap.zero_order_hold(-1.0, -2.0, H, coulomb=0.3)
    assert refit_tick_map(model_map, _ticks(plant, 0.1, 0.0, friction=True), 8, TOL, load=0.1) is None
    # and one that grows faster than a tick can (beta < 0: v+ = -0.5*v + ...)
    model_map = TickMap.zero_order_hold(-1.0, 2.0, H)
    v = np.linspace(0.05, 0.6, 12)
    u = np.array([1.5, -0.5, 0.8, 1.5, -1.0, 0.3, 1.2, -0.7, 0.9, 1.4, -0.2, 0.6])
    seen = list(zip(v.tolist(), u.tolist(), (-0.5 * v + 0.02 * u).tolist(), strict=True))
    assert refit_tick_map(model_map, seen, 8, TOL) is None


def test_one_sign_of_input_is_enough_and_a_spread_below_resolution_is_not():
    """Inputs 1.0 .. 1.5 (all one sign, spread 0.5 < max|u|) determine the map; inputs 1.5 and 1.5 - 1e-6 (spread
    below 1e-6 of the largest) do not: a gain error and a load would look the same."""
    model_map = TickMap.zero_order_hold(-1.0, 2.0, H)
    plant = TickMap.zero_order_hold(-1.0, 2.4, H)
    v = np.linspace(0.05, 0.6, 12)
    one_sign = np.array([1.0, 1.3, 1.1, 1.5, 1.2, 1.4, 1.05, 1.45, 1.25, 1.15, 1.35, 1.5])
    for u, fits in ((one_sign, True), (np.array([1.5, 1.5 - 1e-6] * 6), False)):
        seen = list(zip(v.tolist(), u.tolist(), (plant.beta * v + plant.delta * u).tolist(), strict=True))
        got = refit_tick_map(model_map, seen, 8, TOL)
        assert (got is not None) == fits
        if fits:
            assert got[0].delta == pytest.approx(plant.delta, rel=1e-9)


def test_friction_fit_with_both_signs_and_a_known_load():
    """Both velocity signs: the load (0.1, known) and the friction are told apart, the regressors (v, u + load,
    -sgn v); the load is kept and the plant's friction recovered."""
    model_map = TickMap.zero_order_hold(-1.0, 2.0, H, coulomb=0.4)
    plant = TickMap.zero_order_hold(-1.3, 2.4, H, coulomb=0.25)
    v = np.array([0.05, -0.1, 0.2, -0.3, 0.4, -0.5, 0.15, -0.25, 0.35, -0.45, 0.55, -0.6])
    u = np.array([1.5, -0.5, 0.8, 1.5, -1.0, 0.3, 1.2, -0.7, 0.9, 1.4, -0.2, 0.6])
    v_next = plant.beta * v + plant.delta * (u + 0.1) - np.sign(v) * plant.delta * plant.friction_offset
    seen = list(zip(v.tolist(), u.tolist(), v_next.tolist(), strict=True))
    fitted, load = refit_tick_map(model_map, seen, 8, TOL, load=0.1)
    assert load == 0.1 and fitted.coulomb == pytest.approx(0.25, abs=1e-9)
    assert (fitted.beta, fitted.delta) == pytest.approx((plant.beta, plant.delta), rel=1e-10)


@pytest.mark.parametrize("rk4", [True, False])
def test_ticks_in_or_near_the_friction_band_are_left_out(rk4):
    """On a map with the simulator's friction law: eight ticks sliding clear of the band (between 2.2 and 2.9 band
    edges: the fit keeps ticks beyond twice the largest edge) plus a tick at rest, one that stops into the band and
    one that starts from it, all stepped on the law itself. The fit uses the eight (exactly min_ticks) alone and
    recovers the plant; with any of the other three it would not explain its ticks."""
    h, n_sub = 1e-3, 2
    model_map, _ = soft_map(h, n_sub, rk4)
    mass, damp, gear, fric = SLIDE
    plant = (mass, 1.3 * damp, 1.1 * gear, fric)
    k = 1.0 if rk4 else mass / (mass + h * plant[1])

    def tick(v, u):
        x1, v1 = 0.0, v
        for _ in range(n_sub):
            x1, v1 = brute_step(x1, v1, u, h, rk4, k, plant)
        return float(v), float(u), v1

    us = [2.0, -1.0, 1.5, 2.0, -0.5, 1.0, 1.8, -1.2]
    edge = max(abs(e) for w in (-2.0, 2.0) for e in model_map.soft.edges(w))
    clear = [tick(v, u) for v, u in zip(np.linspace(2.2 * edge, 2.9 * edge, 8), us, strict=True)]
    assert all(s[2] > 2.0 * edge for s in clear)
    extra = [tick(0.0, 0.2), tick(0.3 * edge, -2.0), tick(0.0, 2.0)]
    assert extra[0][2] == 0.0 and abs(extra[1][2]) < 2 * edge and abs(extra[2][2]) < 2 * edge  # in the band
    fitted, _ = refit_tick_map(model_map, clear + extra, 8, 1e-7)
    assert fitted.coulomb == pytest.approx(fric / plant[2], rel=1e-9)
    assert fitted.delta == pytest.approx(model_map.delta * 1.1, rel=1e-3)


def _sliding_ticks(plant, rk4, h, n_sub):
    """Twelve sliding ticks (v, u, v+) of ``plant`` (mass, damping, gear, friction) stepped on the friction law."""
    mass, damp = plant[0], plant[1]
    seen = []
    for v, u in zip(np.linspace(0.2, 0.6, 12), [3.0, -1.0, 2.0, 3.0, -2.0, 1.0, 2.5, -1.5, 2.0, 3.0, -0.5, 1.5],
                    strict=True):
        x1, v1 = 0.0, v
        for _ in range(n_sub):
            x1, v1 = brute_step(x1, v1, u, h, rk4, 1.0 if rk4 else mass / (mass + h * damp), plant)
        seen.append((float(v), u, v1))
    return seen


def test_an_unstable_axis_on_euler_keeps_the_friction_law():
    """Negative damping (a > 0): Euler's implicit factor m/(m + h*c) exceeds 1, and the law carries it over."""
    h, n_sub = 1e-3, 2
    model_map, _ = soft_map(h, n_sub, False)
    mass, damp, gear, fric = SLIDE
    plant = (mass, -0.8 * damp, gear, fric)
    fitted, _ = refit_tick_map(model_map, _sliding_ticks(plant, False, h, n_sub), 8, 1e-7)
    p_plant = -plant[1] / mass
    assert fitted.soft is not None and fitted.soft.p == pytest.approx(p_plant, rel=2 * h * abs(p_plant))
    assert fitted.soft.k > 1.0 and fitted.soft.k == pytest.approx(mass / (mass + h * plant[1]), rel=(h * p_plant) ** 2)


def test_a_fit_no_euler_law_describes_keeps_coulombs_law_to_standstill():
    """A fitted drift beyond 1/step (the velocity x8 per 2 ms tick, an unstable fit): Euler's implicit factor
    1/(1 - h*p) would be negative, no simulator steps such a law, and the fitted map has Coulomb's law down to v = 0."""
    model_map, _ = soft_map(1e-3, 2, False)
    v = np.linspace(0.2, 0.6, 12)
    u = np.array([3.0, -1.0, 2.0, 3.0, -2.0, 1.0, 2.5, -1.5, 2.0, 3.0, -0.5, 1.5])
    coulomb = 0.5
    v_next = 8.0 * v + model_map.delta * (u - coulomb)
    fitted, load = refit_tick_map(model_map, list(zip(v, u, v_next, strict=True)), 8, 1e-9)
    assert fitted.beta == pytest.approx(8.0, rel=1e-12) and fitted.coulomb == pytest.approx(coulomb, rel=1e-9)
    assert fitted.soft is None and load == 0.0
