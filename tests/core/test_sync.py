"""Synchronized plans (tmc_mujoco.core.sync); the MuJoCo runs are in tests/sim/test_sync_run.py, ``tmc-mujoco
move`` in tests/cli/test_move_cli.py.

Independent checks: the scaled bang-bang plans are integrated open loop with scipy ``solve_ivp`` from the axis
equations (not the planner's arc formulas).

The tests below the mutation-run mark were written against that run's survivors (issue #17).

Expected values come from outside the synchronizer: hand-solved band edges and scales, scipy's brentq on the
single-axis planner (T*(lambda) = T_sync), scipy's solve_ivp on the axis equations, and the messages as documented.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from tmc_mujoco import AxisModel, InfeasibleStateError, InvalidParameter, TmcError
from tmc_mujoco.core import sync, sync_scale
from tmc_mujoco.core.sync import REL_TOL, SyncError, SyncPlan, plan_synchronized

PAPER = AxisModel(1.0, 2.0, 3.0)  # a > 0: band |x2| < 6 m/s
X = AxisModel(-20 / 21.05, 1 / 21.05, 60.0)
Z = AxisModel(-4 / 3.02, 1 / 3.02, 20.57, -79.43)  # gravity-loaded: asymmetric


def integrate(plan, t_end):
    """Open-loop ``x1' = x2, x2' = a x2 + b u`` under the plan's two inputs, by DOP853; state at ``t_end``."""
    m = plan.axis
    u1, u2 = plan.controls
    y = np.array(plan.x0, dtype=float)
    peak = np.abs(y).copy()
    for u, t0, t1 in ((u1, 0.0, plan.switch_time), (u2, plan.switch_time, t_end)):
        if t1 <= t0:
            continue
        sol = solve_ivp(lambda _t, s, u=u: [s[1], m.a * s[1] + m.b * u], (t0, t1), y, method="DOP853",
                        rtol=1e-13, atol=1e-15, dense_output=False)
        assert sol.success
        y = sol.y[:, -1]
        peak = np.maximum(peak, np.abs(sol.y).max(axis=1))
    return y, peak


def random_case(rng):
    """Two to four random axes (damped, undamped, unstable; either sign of b; asymmetric bounds) and moves."""
    n = int(rng.integers(2, 5))
    axes, x0s, targets = [], [], []
    for _ in range(n):
        kind = rng.choice(["damped", "zero", "unstable"], p=[0.6, 0.15, 0.25])
        a = {"damped": -rng.uniform(0.05, 3.0), "zero": 0.0, "unstable": rng.uniform(0.05, 1.0)}[kind]
        b = rng.uniform(0.05, 3.0) * rng.choice([-1.0, 1.0])
        u_max = rng.uniform(0.5, 50.0)
        axis = AxisModel(a, b, u_max, -u_max * rng.uniform(0.2, 5.0))
        lo, hi = axis.velocity_bounds
        v = 0.0 if rng.random() < 0.3 else rng.uniform(-1.0, 1.0)
        if a > 0.0:
            v = rng.uniform(0.6 * lo, 0.6 * hi)  # inside the band, not at its edge
        axes.append(axis)
        x0s.append((rng.uniform(-1.0, 1.0), v))
        targets.append(rng.uniform(-1.0, 1.0))
    return axes, x0s, targets


# --- the planner -------------------------------------------------------------------------------------------------
def test_gantry_plan_structure():
    x0s = [(0.0, 0.0), (0.1, 0.0)]
    sp = plan_synchronized([X, Z], x0s, [0.4, 0.25])
    own = (X.plan(x0s[0], 0.4).duration, Z.plan(x0s[1], 0.25).duration)
    assert sp.own_times == own  # exactly the single-axis planner
    assert sp.slowest == 0 and sp.t_sync == own[0] and sp.scales[0] == 1.0
    assert sp.plans[0] == X.plan(x0s[0], 0.4)
    assert 0.0 < sp.scales[1] < 1.0
    assert sp.plans[1].axis == Z.scaled(bound_scale=sp.scales[1])
    assert abs(sp.plans[1].duration - sp.t_sync) <= REL_TOL * sp.t_sync
    assert sp.arrival_times == tuple(p.duration for p in sp.plans)


@pytest.mark.parametrize("seed", range(30))
def test_random_plans_end_at_targets_at_t_sync(seed):
    rng = np.random.default_rng(1000 + seed)
    axes, x0s, targets = random_case(rng)
    sp = plan_synchronized(axes, x0s, targets)
    # T_sync independently: the slowest axis's own minimum time, each planned alone
    assert sp.t_sync == max(axis.plan(x0, target).duration for axis, x0, target in zip(axes, x0s, targets, strict=True))
    assert sp.own_times[sp.slowest] == sp.t_sync and sp.scales[sp.slowest] == 1.0
    for axis, x0, target, own, lam, plan in zip(axes, x0s, targets, sp.own_times, sp.scales, sp.plans, strict=True):
        assert own == axis.plan(x0, target).duration
        assert 0.0 < lam <= 1.0
        assert plan.axis == axis.scaled(bound_scale=lam)
        assert abs(plan.duration - sp.t_sync) <= REL_TOL * sp.t_sync, (plan.duration, sp.t_sync)
        assert plan.switch_time >= 0.0 and plan.final_time >= 0.0  # at most one switch, by construction
        for u in plan.controls:  # inside the scaled bounds, hence inside the true ones
            assert lam * axis.u_min * (1 + 1e-15) <= u <= lam * axis.u_max * (1 + 1e-15)
        end, peak = integrate(plan, sp.t_sync)
        assert abs(end[0] - target) <= 1e-9 * max(peak[0], 1e-3), (end, target)
        assert abs(end[1]) <= 1e-9 * max(peak[1], 1e-3), end


def test_at_target_axis_holds():
    sp = plan_synchronized([X, Z, X], [(0.0, 0.0), (0.1, 0.0), (0.2, 0.0)], [0.4, 0.1, 0.2])
    for i in (1, 2):
        assert sp.scales[i] == 1.0 and sp.own_times[i] == 0.0
        assert sp.plans[i].duration == 0.0 and sp.plans[i].controls == (0.0, 0.0)
    assert sp.arrival_times[1:] == (0.0, 0.0)
    # At the target but moving is an ordinary move.
    sp = plan_synchronized([X, Z], [(0.0, 0.0), (0.1, 0.2)], [0.4, 0.1])
    assert sp.scales[1] < 1.0 and abs(sp.plans[1].duration - sp.t_sync) <= REL_TOL * sp.t_sync


def test_all_at_target_and_single_axis_and_ties():
    sp = plan_synchronized([X, Z], [(0.1, 0.0), (0.2, 0.0)], [0.1, 0.2])
    assert sp.t_sync == 0.0 and sp.scales == (1.0, 1.0)
    sp = plan_synchronized([Z], [(0.0, 0.0)], [-0.2])
    assert sp.scales == (1.0,) and sp.t_sync == Z.plan((0.0, 0.0), -0.2).duration
    sp = plan_synchronized([X, X], [(0.0, 0.0), (0.5, 0.0)], [0.3, 0.8])  # the same move shifted: a tie
    assert sp.own_times[0] == sp.own_times[1] and sp.scales == (1.0, 1.0)


def test_tiny_move_gets_tiny_scale():
    sp = plan_synchronized([X, Z], [(0.0, 0.0), (0.0, 0.0)], [0.4, 1e-8])
    assert 0.0 < sp.scales[1] < 1e-5
    assert abs(sp.plans[1].duration - sp.t_sync) <= REL_TOL * sp.t_sync
    # a move far below the hold fraction of T_sync (1e-15 m: own T* ~ 3e-8 s) holds instead
    sp = plan_synchronized([X, Z], [(0.0, 0.0), (0.0, 0.0)], [0.4, 1e-15])
    assert sp.scales[1] == 1.0 and sp.own_times[1] < sync.HOLD_FRACTION * sp.t_sync


def test_unstable_axis_scale_keeps_start_feasible():
    # v = 3 m/s on the paper axis: the scaled band (-6 lam, 6 lam) contains it only for lam > 0.5.
    slow = AxisModel(0.0, 1.0, 1.0)
    for t_sync in (3.0, 5.0, 20.0):  # the paper axis alone needs 1.63 s; lambda - 0.5 ~ 3e-5 at 20 s
        sp = plan_synchronized([slow, PAPER], [(0.0, 0.0), (0.1, 3.0)], [(t_sync / 2) ** 2, 0.0])
        assert sp.t_sync == pytest.approx(t_sync, rel=1e-14)
        lam = sp.scales[1]
        assert 0.5 < lam < 1.0
        assert PAPER.scaled(bound_scale=lam).is_feasible(3.0)
        assert abs(sp.plans[1].duration - sp.t_sync) <= REL_TOL * sp.t_sync
        if t_sync <= 5.0:  # open loop, an unstable axis amplifies the integrator's own error by e^(a t)
            end, peak = integrate(sp.plans[1], sp.t_sync)
            assert abs(end[0]) <= 1e-9 * peak[0] and abs(end[1]) <= 1e-9 * peak[1]


def test_unstable_axis_at_its_edge_refuses():
    # a*T_sync = 60 from half the band: lambda would have to lie within rounding of 0.5.
    with pytest.raises(SyncError, match=r"axis 1: .*not T_sync = 60.0 s"):
        plan_synchronized([AxisModel(0.0, 1.0, 1.0), PAPER], [(0.0, 0.0), (0.1, 3.0)], [900.0, 0.0])
    with pytest.raises(InfeasibleStateError, match=r"axis 'p': x0\[1\] = 7.0 m/s is outside"):
        plan_synchronized([X, PAPER], [(0.0, 0.0), (0.0, 7.0)], [0.1, 0.0], names=["x", "p"])


@pytest.mark.parametrize("axis, x0, target", [(X, (0.0, 0.0), 0.3), (Z, (0.1, -0.5), -0.2), (PAPER, (0.2, 2.0), 0.0),
                                              (AxisModel(0.0, -1.0, 2.0, -0.5), (0.0, 0.0), 1.0)])
def test_min_time_decreases_with_bound_scale(axis, x0, target):
    lam = np.geomspace(1e-3, 1.0, 200)
    lam = lam[[axis.scaled(bound_scale=s).is_feasible(x0[1]) for s in lam]]
    t = np.array([axis.scaled(bound_scale=s).plan(x0, target).duration for s in lam])
    assert np.all(np.diff(t) < 0.0)


def test_band_edge_to_rounding_counts_as_infeasible():
    # v is 1 ulp inside velocity_bounds, but 1 + a*v/A_pos <= 0 in floating point, outside the arcs' domain:
    # feasibility follows the arcs, plan() refuses it cleanly, and the root search sees T* = inf.
    m = AxisModel(0.7566665232371353, -1.0925654547292234, 2.8904288594445786, -1.0379708863861152)
    v = -1.4987462754774672
    lo, hi = m.velocity_bounds
    assert lo < v < hi and not 1.0 + m.a * v / m.acc_pos > 0.0
    assert not m.is_feasible(v)
    with pytest.raises(InfeasibleStateError, match="feasible velocity band"):
        m.plan((-0.5304583170765771, v), -0.9725985798297314)
    assert sync_scale.duration(m, (-0.5304583170765771, v), -0.9725985798297314, 1.0) == math.inf


def test_invalid_input():
    with pytest.raises(InvalidParameter, match="one x0 and one target per axis"):
        plan_synchronized([X, Z], [(0.0, 0.0)], [0.1, 0.2])
    with pytest.raises(InvalidParameter, match="at least one axis"):
        plan_synchronized([], [], [])
    with pytest.raises(InvalidParameter, match=r"targets\[1\] must be finite"):
        plan_synchronized([X, Z], [(0.0, 0.0), (0.0, 0.0)], [0.1, math.nan])
    with pytest.raises(InvalidParameter, match=r"x0s\[0\] must be a pair"):
        plan_synchronized([X], [0.0], [0.1])


def test_move_errors_are_tmc_errors():
    assert issubclass(SyncError, TmcError)


def test_axis_at_rest_to_rounding_holds_with_full_bounds():
    """A velocity of 1e-18 m/s left by the integrator is not a move to stretch: the axis keeps scale 1, so it can
    still resist a load while the others move (by hand: its own T* is ~1e-9 s, far below T_sync)."""
    sp = plan_synchronized([X, Z], [(0.0, 0.0), (0.0, 1e-18)], [0.3, 0.0])
    assert sp.scales[1] == 1.0 and sp.own_times[1] < 1e-6 * sp.t_sync
    assert sp.arrival_times[1] == sp.own_times[1]


# --- the survivors of a mutation run (issue #17) ----------------------------------------------------------------------

EPS = np.finfo(float).eps


def ref_scale(axis, x0, target, t_sync):
    """lambda with T*(lambda) = t_sync by brentq on log T* of the planner (not the synchronizer)."""

    def f(s):
        try:
            m = axis.scaled(bound_scale=math.exp(s))
        except InvalidParameter:  # the scaled bounds no longer exceed the friction: the axis does not move
            return 1.0
        if not m.is_feasible(x0[1]):
            return 1.0
        try:
            t = m.plan(x0, target).duration
        except (ValueError, ArithmeticError):
            return 1.0
        return math.log(t) - math.log(t_sync)

    lo = -1.0
    while f(lo) < 0.0:
        lo *= 2.0
    return math.exp(brentq(f, lo, 0.0, xtol=1e-15, rtol=4 * EPS))


def end_state(axis, lam, x0, t1, t_end, up):
    """x1' = x2, x2' = a x2 + b u by DOP853: the bang toward the target for t1, then the other bang."""
    u_hi, u_lo = lam * axis.u_max, lam * axis.u_min
    # the input that accelerates toward +x is the one with b*u > 0
    u_plus, u_minus = (u_hi, u_lo) if axis.b > 0 else (u_lo, u_hi)
    u1, u2 = (u_plus, u_minus) if up else (u_minus, u_plus)
    y = np.array(x0, dtype=float)
    for u, ta, tb in ((u1, 0.0, t1), (u2, t1, t_end)):
        sol = solve_ivp(lambda _t, s, u=u: [s[1], axis.a * s[1] + axis.b * u], (ta, tb), y, method="DOP853",
                        rtol=1e-13, atol=1e-15)
        y = sol.y[:, -1]
    return y


# --- messages and argument checks ----------------------------------------------------------------------------------
def test_syncplan_checks_each_length_and_the_index():
    plan = AxisModel(0.0, 1.0, 1.0).plan((0.0, 0.0), 1.0)
    msg = ("SyncPlan: own_times, scales and plans must have one entry per axis and slowest an index, got "
           "1, 1, 1 entries and slowest = 1")
    with pytest.raises(InvalidParameter, match=f"^{msg}$".replace("(", r"\(").replace(")", r"\)")):
        SyncPlan(2.0, (2.0,), (1.0,), (plan,), 1)  # slowest == n: not an index
    with pytest.raises(InvalidParameter, match="got 1, 2, 1 entries and slowest = 0"):
        SyncPlan(2.0, (2.0,), (1.0, 1.0), (plan,), 0)  # lengths differ, the index is fine


def test_argument_messages():
    x = AxisModel(0.0, 1.0, 1.0)
    with pytest.raises(InvalidParameter, match=r"^x0s\[0\] must be finite, got \(0\.0, nan\)$"):
        plan_synchronized([x], [(0.0, math.nan)], [1.0])  # one non-finite component is enough
    with pytest.raises(InvalidParameter, match=r"^x0s\[0\] must be finite, got \(inf, 0\.0\)$"):
        plan_synchronized([x], [(math.inf, 0.0)], [1.0])
    with pytest.raises(InvalidParameter, match=r"^names must have one entry per axis \(2\), got 1$"):
        plan_synchronized([x, x], [(0, 0), (0, 0)], [1, 2], names=["a"])
    with pytest.raises(InvalidParameter, match=r"^targets\[1\] must be a number, got 'far'$"):
        plan_synchronized([x, x], [(0, 0), (0, 0)], [1, "far"])
    with pytest.raises(InvalidParameter, match=r"^axes\[1\] must be an AxisModel, got str$"):
        plan_synchronized([x, "y"], [(0, 0), (0, 0)], [1, 2])


def test_refusal_at_the_band_edge_names_a_times_t_sync():
    paper = AxisModel(1.0, 2.0, 3.0)
    with pytest.raises(SyncError) as exc:
        plan_synchronized([AxisModel(0.0, 1.0, 1.0), paper], [(0.0, 0.0), (0.1, 3.0)], [900.0, 0.0])
    assert str(exc.value).endswith("hovering at its feasibility edge for a*T_sync = 60)")
    assert str(exc.value).startswith("axis 1: the closest bound scale ")


def test_check_monotone_by_hand():
    sync_scale.check_monotone([(-2.0, 3.0), (-1.0, 1.0), (0.0, 1.0 * (1.0 + 1e-9))], "x")  # within the slack: fine
    sync_scale.check_monotone([(-1.0, math.inf), (0.0, 5.0)], "x")  # from an infeasible scale: fine
    with pytest.raises(SyncError) as exc:  # only the neighbours (-1, 1) and (0, 2) rise
        sync_scale.check_monotone([(-2.0, 3.0), (0.0, 2.0), (-1.0, 1.0)], "'x'")
    assert str(exc.value) == (f"axis 'x': T*(lambda) is not monotone: T*({math.exp(-1.0)!r}) = 1.0 s < "
                              f"T*(1.0) = 2.0 s")
    with pytest.raises(SyncError):  # a 50 % rise is not rounding
        sync_scale.check_monotone([(-1.0, 1.0), (0.0, 1.5)], "x")


# --- _lambda_min: band edges and friction, solved by hand ----------------------------------------------------------
def test_lambda_min_by_hand():
    # friction only: the scaled bounds must exceed the friction force, lam > coulomb/min(u_max, -u_min)
    f = AxisModel(0.0, 1.0, 2.0, -1.0, coulomb=0.5)
    assert sync_scale.lambda_min(f, 0.0) == 0.5 * (1.0 + 2.0**-20)
    assert sync_scale.lambda_min(f, 1.5) == 0.5 * (1.0 + 2.0**-20)  # a = 0: no band
    assert sync_scale.lambda_min(AxisModel(-1.0, 1.0, 2.0, -1.0), 1.0) == 0.0  # damped, frictionless
    assert sync_scale.lambda_min(AxisModel(0.5, 1.0, 2.0, -1.0), 0.0) == 0.0  # at rest: no band constraint
    # unstable, frictionless: the band edge -lam*A/a reaches v, lam = -a*v/A with A the braking branch of v
    u = AxisModel(0.5, 1.0, 2.0, -1.0)  # A_pos = 2, A_neg = -1
    assert sync_scale.lambda_min(u, 2.0) == 1.0  # v > 0 brakes with A_neg: 0.5*2/1
    assert sync_scale.lambda_min(u, 0.5) == 0.25
    assert sync_scale.lambda_min(u, -2.0) == 0.5  # v < 0 brakes with A_pos: 0.5*2/2
    # unstable with friction F = |b|*coulomb = 0.2: a*v + lam*A_neg - F = 0 -> lam = (F - a*v)/A_neg
    uf = AxisModel(0.5, 1.0, 2.0, -2.0, coulomb=0.2)
    assert sync_scale.lambda_min(uf, 2.0) == pytest.approx((0.2 - 1.0) / -2.0, rel=1e-15)  # 0.4
    assert sync_scale.lambda_min(uf, -2.0) == pytest.approx((1.0 - 0.2) / 2.0, rel=1e-15)  # 0.4
    assert sync_scale.lambda_min(uf, 0.1) == 0.1 * (1.0 + 2.0**-20)  # friction dominates: 0.2/2
    assert sync_scale.lambda_min(uf, -0.1) == 0.1 * (1.0 + 2.0**-20)


def test_duration_on_the_scaled_model():
    f = AxisModel(0.0, 1.0, 2.0, -2.0, coulomb=0.2)  # moves only for lam > 0.1
    lam_min = sync_scale.lambda_min(f, 0.0)
    assert sync_scale.duration(f, (0.0, 0.0), 0.7, lam_min) == math.inf  # exclusive
    assert sync_scale.duration(f, (0.0, 0.0), 0.7, 0.09) == math.inf
    for lam in (0.3, 0.8):  # the planner on the scaled model, target not 0
        assert sync_scale.duration(f, (0.0, 0.0), 0.7, lam) == f.scaled(bound_scale=lam).plan((0.0, 0.0), 0.7).duration
    uf = AxisModel(0.5, 1.0, 2.0, -2.0, coulomb=0.2)  # at v = 0 only the friction end (0.1) counts, not v = 1's 0.15
    t = sync_scale.duration(uf, (0.0, 0.0), 0.3, 0.12)
    assert math.isfinite(t) and t == uf.scaled(bound_scale=0.12).plan((0.0, 0.0), 0.3).duration
    # at the target at rest: T* = 0; a short move: T* < 1 s (both are durations, not infeasible)
    assert sync_scale.duration(f, (0.3, 0.0), 0.3, 0.5) == 0.0
    # by hand: +0.8 m/s^2 (1 - 0.2) up to v_p, -1.2 (-1 - 0.2) down:
    # 0.01 = v_p^2 (1/1.6 + 1/2.4), T = v_p (1/0.8 + 1/1.2)
    v_p = math.sqrt(0.01 / (1 / 1.6 + 1 / 2.4))
    assert sync_scale.duration(f, (0.0, 0.0), 0.01, 0.5) == pytest.approx(v_p * (1 / 0.8 + 1 / 1.2), rel=1e-12)
    # frictionless unstable: v outside the scaled band (|v| < 6*lam for the paper axis) is infeasible
    paper = AxisModel(1.0, 2.0, 3.0)
    assert sync_scale.duration(paper, (0.0, 3.0), 0.0, 0.49) == math.inf
    assert math.isfinite(sync_scale.duration(paper, (0.0, 3.0), 0.0, 0.51))


# --- _rest_scale / _rest_plan: the closed form from rest -----------------------------------------------------------
REST_CASES = [
    (AxisModel(0.0, 1.0, 2.0, -1.0), (0.5, 0.0), 0.8, 3.0),  # a = 0, up, asymmetric
    (AxisModel(0.0, -2.0, 1.0, -3.0), (0.5, 0.0), 0.2, 2.5),  # a = 0, down (target > 0), b < 0
    (AxisModel(-1.5, 1.0, 4.0, -2.0), (-0.3, 0.0), 0.4, 1.5),  # damped, t2 < 1 s
    (AxisModel(0.9, 1.0, 3.0, -2.0), (2.0, 0.0), 1.4, 1.0),  # unstable, a*T = 0.9, down
    (AxisModel(-0.5, 0.5, 2.0, -2.0), (10.0, 0.0), -300.0, 300.0),  # a long move: scale 300 m
]


@pytest.mark.parametrize("axis, x0, target, t_sync", REST_CASES)
def test_rest_scale_against_brentq_and_the_equations(axis, x0, target, t_sync):
    assert axis.plan(x0, target).duration < t_sync
    lam, t2 = sync._rest_scale(axis, x0, target, t_sync)
    ref = ref_scale(axis, x0, target, t_sync)
    assert lam == pytest.approx(ref, rel=1e-12)
    # the final arc of the scaled optimal plan (planner), and the end state by integration
    assert t2 == pytest.approx(axis.scaled(bound_scale=ref).plan(x0, target).final_time, rel=1e-10)
    end = end_state(axis, lam, x0, t_sync - t2, t_sync, target > x0[0])
    scale = abs(target - x0[0])
    assert abs(end[0] - target) <= 1e-9 * scale and abs(end[1]) <= 1e-9 * scale / t_sync
    if axis.a == 0.0:  # by hand: t2 = A1*T/(A1 - A2), delta = lam*(A1*T^2 - (A1 - A2)*t2^2)/2
        up = target > x0[0]
        a1, a2 = (axis.acc_pos, axis.acc_neg) if up else (axis.acc_neg, axis.acc_pos)
        t2_hand = a1 * t_sync / (a1 - a2)
        assert t2 == pytest.approx(t2_hand, rel=1e-14)
        lam_hand = 2 * (target - x0[0]) / (a1 * t_sync**2 - (a1 - a2) * t2_hand**2)
        assert lam == pytest.approx(lam_hand, rel=1e-14)
    # _rest_plan (a*T <= 1): the closed form passes its own check, gives the same scale and a plan ending at T
    if axis.a * t_sync <= 1.0:
        got = sync._rest_plan(axis, x0, target, t_sync)
        assert got is not None
        lam_p, plan = got
        assert lam_p == lam and plan.axis == axis.scaled(bound_scale=lam)
        assert plan.duration == pytest.approx(t_sync, rel=1e-15)
        assert plan.final_time == t2


def test_rest_scale_outside_0_1_is_none():
    axis = AxisModel(0.0, 1.0, 2.0, -1.0)
    own = axis.plan((0.0, 0.0), 1.0).duration
    for t in (0.9 * own, 0.5 * own):  # faster than T*: lambda > 1
        lam, t2 = sync._rest_scale(axis, (0.0, 0.0), 1.0, t)
        assert lam is None and math.isnan(t2)
    lam, t2 = sync._rest_scale(axis, (0.3, 0.0), 0.3, 2.0)  # no move: lambda = 0
    assert lam is None and math.isnan(t2)


def test_rest_plan_gates():
    axis = AxisModel(0.5, 1.0, 2.0, -1.0)
    assert sync._rest_plan(axis, (0.0, 0.0), 1.0, 4.0) is None  # a*T = 2 > 1
    assert sync._rest_plan(axis, (0.0, 0.0), 1.0, 2.0) is not None  # a*T = 1: still the closed form
    assert sync._rest_plan(axis, (0.0, 0.1), 1.0, 2.0) is None  # moving
    capped = AxisModel(0.0, 1.0, 2.0, -1.0, v_max=0.3)
    assert sync._rest_plan(capped, (0.0, 0.0), 1.0, 8.0) is None  # limited


# --- sync_scale._newton_scale: converges to the planner's root --------------------------------------------------------
NEWTON_CASES = [
    (AxisModel(0.0, 1.0, 2.0, -1.0), (0.0, 0.3), 1.0, 4.0),
    (AxisModel(-1.0, 2.0, 1.0, -2.0), (0.2, -0.4), -0.5, 3.0),
    (AxisModel(0.5, 1.0, 2.0, -1.0), (0.0, 1.0), 0.0, 5.0),  # unstable: lam > 0.5 (v = 1 in the band)
    (AxisModel(0.5, 1.0, 2.0, -1.0), (0.0, 0.0), 1.0, 4.0),  # from rest, a*T = 2
    (AxisModel(0.0, 1.0, 1.0), (0.0, 0.0), 2.0, 3.0),  # lam = (T*/T)^2 = 8/9 from the square law
]


@pytest.mark.parametrize("axis, x0, target, t_sync", NEWTON_CASES)
def test_newton_scale_converges_to_brentq(axis, x0, target, t_sync):
    own = axis.plan(x0, target).duration
    ref = ref_scale(axis, x0, target, t_sync)
    for lam0 in (None, ref * 0.9):
        lam = sync_scale._newton_scale(axis, x0, target, t_sync, own, "x", lam0)
        assert lam is not None and lam == pytest.approx(ref, rel=1e-12)
        assert axis.scaled(bound_scale=lam).plan(x0, target).duration == pytest.approx(t_sync, rel=1e-13)
    if axis.b == 1.0 and axis.u_max == 1.0 and x0 == (0.0, 0.0):
        assert ref == pytest.approx((own / t_sync) ** 2, rel=1e-14)


def test_newton_scale_returns_none_where_it_cannot_reach_t_sync():
    # a*T_sync = 60 from half the paper axis's band: within rounding of lambda_min, T* misses t_sync
    paper = AxisModel(1.0, 2.0, 3.0)
    own = paper.plan((0.1, 3.0), 0.0).duration
    assert sync_scale._newton_scale(paper, (0.1, 3.0), 0.0, 60.0, own, "p") is None


# --- sync_scale.scale_for on limited axes (Newton with the pieces' slope, the bracketed iteration behind it) ----------
LIMITED_CASES = [
    (AxisModel(0.0, 1.0, 2.0, -1.0, v_max=0.4), (0.0, 0.0), 1.0, 6.0),  # the cap binds at lam = 1
    (AxisModel(-0.5, 1.0, 2.0, -2.0, coulomb=0.3), (0.0, 0.2), 0.8, 5.0),
    (AxisModel(0.0, -1.0, 1.0, -3.0, coulomb=0.2, v_max=0.5), (0.5, 0.0), -0.5, 4.0),
    (AxisModel(0.4, 1.0, 2.0, -2.0, coulomb=0.1), (0.0, 0.5), 1.0, 6.0),  # unstable, friction: lam_min > 0
    (AxisModel(0.0, 1.0, 2.0, -1.0, v_max=0.4), (0.0, 0.0), 1.0, 1e4),  # lam ~ 1e-7: a long outward search
]


@pytest.mark.parametrize("axis, x0, target, t_sync", LIMITED_CASES)
def test_scale_for_limited_axes_against_brentq(axis, x0, target, t_sync):
    own = axis.plan(x0, target).duration
    assert own < t_sync
    ref = ref_scale(axis, x0, target, t_sync)
    lam = sync_scale.scale_for(axis, x0, target, t_sync, own, "x")
    assert lam == pytest.approx(ref, rel=1e-11)
    sp = plan_synchronized([AxisModel(0.0, 1.0, 1.0), axis], [(0.0, 0.0), x0], [(t_sync / 2) ** 2, target])
    assert sp.t_sync == pytest.approx(t_sync, rel=1e-14)
    assert sp.scales[1] == pytest.approx(ref, rel=1e-11)
    assert sp.plans[1].axis == axis.scaled(bound_scale=sp.scales[1])
    assert sp.plans[1].duration == pytest.approx(sp.t_sync, rel=1e-10)


def test_friction_bounds_the_slow_down():
    # v = 1 m/s toward a target 1 m away, friction deceleration 0.5 m/s^2: it coasts there in 2 s at most
    # (1 = v*t - F t^2/2 at t = 2), so T_sync = 10 s cannot be met by scaling the bounds down.
    f = AxisModel(0.0, 1.0, 2.0, -2.0, coulomb=0.5)
    slow = AxisModel(0.0, 1.0, 1.0)
    with pytest.raises(SyncError) as exc:
        plan_synchronized([slow, f], [(0.0, 0.0), (0.0, 1.0)], [25.0, 1.0], names=["s", "f"])
    msg = str(exc.value)
    assert msg.startswith("axis 'f': friction bounds the slow-down: at the lowest bound scale that still moves it (")
    assert msg.endswith("short of T_sync = 10.0 s, and moving (1.0 m/s) it cannot wait; bound scaling cannot "
                        "synchronize this move")
    t_star = float(msg.split(" T* = ")[1].split(" s,")[0])
    assert t_star <= 2.0 + 1e-9


# --- plan_synchronized: the hold fraction is relative to T_sync ----------------------------------------------------
def test_hold_fraction_is_relative():
    slow = AxisModel(0.0, 1.0, 1e-6)  # 1 m in 2000 s
    x = AxisModel(0.0, 1.0, 1.0)
    sp = plan_synchronized([slow, x], [(0.0, 0.0), (0.0, 0.0)], [1.0, 1e-10])  # own T* = 2e-5 s = 1e-8 T_sync
    assert sp.t_sync == pytest.approx(2000.0, rel=1e-14)
    assert sp.own_times[1] == pytest.approx(2e-5, rel=1e-12)
    assert sp.scales[1] == 1.0 and sp.plans[1] == x.plan((0.0, 0.0), 1e-10)
    sp = plan_synchronized([slow, x], [(0.0, 0.0), (0.0, 0.0)], [1.0, 1e-4])  # own T* = 0.02 s = 1e-5 T_sync
    assert sp.scales[1] < 1.0 and sp.plans[1].duration == pytest.approx(2000.0, rel=1e-10)
    assert sp.scales[1] == pytest.approx((0.02 / 2000.0) ** 2, rel=1e-10)  # the square law


def test_delays_default_to_zero():
    plan = AxisModel(0.0, 1.0, 1.0).plan((0.0, 0.0), 1.0)
    assert SyncPlan(2.0, (2.0,), (1.0,), (plan,), 0).delays == (0.0,)
    sp = plan_synchronized([AxisModel(0.0, 1.0, 1.0), AxisModel(0.0, 1.0, 2.0)], [(0, 0), (0, 0)], [1.0, 0.5])
    assert sp.delays == (0.0, 0.0)


@pytest.mark.parametrize("x0, target", [((0.5, 0.0), -0.5), ((1.0, 0.0), 0.0), ((-0.25, 0.0), 0.0)])
def test_rest_plan_check_uses_the_move_length(x0, target):
    # target = -x0 or 0: the move's length |target - x0| is not |target + x0| nor |target|
    axis = AxisModel(-0.7, 1.3, 2.0, -1.5)
    t_sync = 1.5 * axis.plan(x0, target).duration
    got = sync._rest_plan(axis, x0, target, t_sync)
    assert got is not None
    assert got[0] == pytest.approx(ref_scale(axis, x0, target, t_sync), rel=1e-12)


def test_newton_scale_below_one_second():
    axis = AxisModel(0.0, 1.0, 50.0, -50.0)
    x0, target, t_sync = (0.0, 0.3), 0.2, 0.5
    own = axis.plan(x0, target).duration
    lam = sync_scale._newton_scale(axis, x0, target, t_sync, own, "x")
    assert lam is not None and lam == pytest.approx(ref_scale(axis, x0, target, t_sync), rel=1e-12)
