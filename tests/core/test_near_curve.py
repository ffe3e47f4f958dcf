"""T* next to the switching curve, beyond the terminal velocity and in large unstable batches, against a 60-digit
reference written in the tests (``tests/decimal_ref.py``: the first arc followed in time by its explicit solution,
bisection for the instant it meets the curve; the double integrator's closed form at a = 0).

Off the curve on the side that must overshoot, T* grows like the square root of the distance: no floating-point
method can do better than the spread of T* under a few-ulp change of its inputs. The tolerance of each state is
that spread, computed with the reference itself (inputs moved by 64 ulps), plus 1e-14 relative: it is what any
correct double-precision answer meets, and far below what treating an off-curve state as on-curve costs.

Mutations these tests kill (checked in a copy of the repository): an on-curve tolerance of 1e5 or 1e8 ulps in the
planner (it has none now; states 1..1e6 ulps off the curve are tested in ``test_edges.py``); the symmetric
beyond-terminal closed form with ``c2`` scaled by (1 + 1e-6).
"""

from __future__ import annotations

import math
from decimal import Decimal

import numpy as np
import pytest
from decimal_ref import D, min_time, min_time_double_integrator, on_curve_state

from tmc_mujoco import AxisModel

EPS = 2.0**-52


def _ref(axis: AxisModel, xi: float, v: float) -> Decimal:
    if axis.a == 0.0:
        return min_time_double_integrator(axis.acc_pos, axis.acc_neg, xi, v)
    return min_time(axis.a, axis.acc_pos, axis.acc_neg, xi, v, digits=40)


def _tolerance(axis: AxisModel, xi: float, v: float, ref: Decimal, ulps: float = 64.0) -> float:
    """Spread of the reference T* when xi and v move by ``ulps`` ulps, plus 1e-14 relative."""
    spread = 0.0
    for dx, dv in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        x2 = float(D(xi) * (1 + D(dx * ulps * EPS)))
        v2 = float(D(v) * (1 + D(dv * ulps * EPS)))
        if axis.a > 0.0 and not axis.is_feasible(v2):
            continue
        spread = max(spread, float(abs(_ref(axis, x2, v2) - ref)))
    return spread + 1e-14 * float(ref)


AXES = [
    AxisModel(0.0, 1.0, 1.0),  # double integrator
    AxisModel(0.0, 2.0, 1.0, -3.0),  # double integrator, asymmetric
    AxisModel(-1.0, 1.0, 2.0),
    AxisModel(1.0, 2.0, 3.0),  # the paper's axis (a > 0)
    AxisModel(0.7, 1.0, 2.0, -0.5),  # unstable, asymmetric
    AxisModel(-2.0, -1.5, 1.0, -4.0),  # b < 0, asymmetric
    AxisModel(1e-7, 1.0, 1.0),  # a next to 0
]
OFFSETS = [1e-12, -1e-12, 3e-12, -3e-12, 1e-11, -1e-11, 1e-10, -1e-10, 1e-9, -1e-9, 1e-8, -1e-8]


@pytest.mark.parametrize("axis", AXES, ids=lambda ax: f"a={ax.a},b={ax.b},u=[{ax.u_min},{ax.u_max}]")
def test_states_just_off_the_curve_are_not_snapped_onto_it(axis):
    """States 1e-12..1e-8 (relative) off the curve: plan() and min_time() against the 60-digit reference."""
    checked = 0
    for v in (-1.3, 0.4, 2.1):
        if not axis.is_feasible(v):
            continue
        xs, vs, refs, tols = [], [], [], []
        for off in OFFSETS:
            xi, vv = on_curve_state(axis.a, axis.acc_pos, axis.acc_neg, v, off)
            ref = _ref(axis, xi, vv)
            tol = _tolerance(axis, xi, vv, ref)
            # The tolerance is far below the error of ignoring the offset (T* along the curve from v).
            on_curve = _ref(axis, float(D(xi) / (1 + D(off))), vv)
            assert abs(on_curve - ref) > 20 * D(tol), (off, v, float(on_curve), float(ref), tol)
            t_plan = axis.plan((xi, vv)).duration
            assert abs(D(t_plan) - ref) <= D(tol), (v, off, t_plan, float(ref), tol)
            xs.append(xi)
            vs.append(vv)
            refs.append(ref)
            tols.append(tol)
            checked += 1
        t_vec = axis.min_time(np.array(xs), np.array(vs))
        for t, ref, tol, off in zip(t_vec, refs, tols, OFFSETS, strict=True):
            assert abs(D(float(t)) - ref) <= D(tol), (v, off, float(t), float(ref), tol)
    assert checked >= 2 * len(OFFSETS)


def test_reference_closed_form_and_bisection_agree_at_a_zero():
    """The two references of the double integrator (closed form, bisection in t1) agree to 1e-28."""
    for ap, an in ((1.0, -1.0), (2.0, -6.0)):
        for xi, v in ((1.0, 0.0), (-0.3, 2.0), (2.5, -1.0), (1e-3, 0.7)):
            r1 = min_time_double_integrator(ap, an, xi, v)
            r2 = min_time(0.0, ap, an, xi, v)
            assert abs(r1 - r2) <= Decimal("1e-28") * r1


def test_reference_reproduces_the_double_integrator_by_hand():
    """From rest at distance 1 with |A| = 1: T* = 2 (accelerate 1 s, brake 1 s)."""
    assert abs(min_time(0.0, 1.0, -1.0, -1.0, 0.0) - 2) < Decimal("1e-40")
    assert abs(min_time_double_integrator(1.0, -1.0, 1.0, 0.0) - 2) < Decimal("1e-40")
    # and with drift, a non-zero a: the reference follows its own ODE solution to the origin
    assert abs(min_time(1e-9, 1.0, -1.0, -1.0, 0.0) - 2) < Decimal("1e-8")


# --- a < 0, symmetric bounds, faster than the first input's terminal velocity ------------------------------------
def _beyond_terminal_states(axis: AxisModel, n: int, seed: int):
    """States with |v| above the terminal velocity |A1/a| of the first input, moving away from or toward the target
    from far enough that c2 >= 0 (the first arc is long)."""
    rng = np.random.default_rng(seed)
    vt = axis.acc_pos / -axis.a  # terminal velocity of A_pos (symmetric: also of A_neg)
    out = []
    while len(out) < n:
        sign = rng.choice([-1.0, 1.0])
        v = sign * vt * rng.uniform(1.05, 12.0)
        xi = -sign * rng.uniform(0.5, 10.0) * vt / -axis.a  # moving toward the target
        if rng.uniform() < 0.3:
            xi = sign * rng.uniform(0.0, 5.0) * vt / -axis.a  # moving away from it
        a1 = axis.acc_neg if xi - float(_curve_f(axis, v)) > 0 else axis.acc_pos
        w1 = axis.a * v / a1
        if w1 >= -1.0:
            continue
        c2 = math.log(-(1.0 + w1)) + axis.a**2 * xi / a1 - w1
        if c2 >= 0.0:
            out.append((xi, v, c2))
    return out


def _curve_f(axis, v):
    from decimal_ref import curve

    g = curve(D(axis.a), D(axis.acc_pos), D(axis.acc_neg), D(v))
    return g if g is not None else (math.inf if v < 0 else -math.inf)


@pytest.mark.parametrize("axis", [AxisModel(-1.0, 1.0, 2.0), AxisModel(-5.0, 10.0, 1.0), AxisModel(-0.3, -2.0, 0.5)],
                         ids=["a=-1", "a=-5", "a=-0.3,b<0"])
def test_symmetric_beyond_terminal_velocity_against_reference(axis):
    states = _beyond_terminal_states(axis, 24, seed=7)
    xi = np.array([s[0] for s in states])
    v = np.array([s[1] for s in states])
    assert max(s[2] for s in states) > 3.0  # some with a large c2, where a relative change of c2 shows
    t_vec = axis.min_time(xi, v)
    for (x, w, c2), t in zip(states, t_vec, strict=True):
        ref = _ref(axis, x, w)
        tol = _tolerance(axis, x, w, ref, ulps=4.0)
        assert abs(D(float(t)) - ref) <= D(tol), (x, w, c2, float(t), float(ref), tol)
        t_plan = axis.plan((x, w)).duration
        assert abs(D(t_plan) - ref) <= D(tol), (x, w, c2, t_plan, float(ref), tol)


# --- a > 0, asymmetric bounds, batches above 64 states (the table-guided Newton start) ----------------------------
@pytest.mark.parametrize("axis", [AxisModel(1.0, 2.0, 3.0, -1.0), AxisModel(0.4, -1.0, 0.5, -2.5),
                                  AxisModel(3.0, 1.0, 4.0, -1.0)], ids=["paper-asym", "b<0", "a=3"])
def test_large_unstable_asymmetric_batches_against_reference(axis):
    rng = np.random.default_rng(11)
    lo, hi = axis.velocity_bounds
    n = 160
    # velocities across the band (up to 1e-3 of its edges, where the final arc hovers), positions at several scales.
    # Closer to an edge the final arc hovers for ln(1/distance)/a seconds and T* depends on the state like
    # e^(a*T*): the reference's 60 digits would not be enough.
    edges = [1e-3, 1 - 1e-3, 1e-2, 1 - 1e-2, 0.5, 0.25, 0.75, 0.1]
    frac = np.concatenate([rng.uniform(1e-3, 1.0 - 1e-3, n - 8), edges])
    v = lo + (hi - lo) * frac
    xi = rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-3, 1, n)
    t_vec = axis.min_time(xi, v)
    assert t_vec.shape == (n,) and np.all(np.isfinite(t_vec))
    sample = list(range(0, n - 8, 10)) + list(range(n - 8, n))
    for i in sample:
        ref = _ref(axis, float(xi[i]), float(v[i]))
        tol = _tolerance(axis, float(xi[i]), float(v[i]), ref, ulps=4.0)
        assert abs(D(float(t_vec[i])) - ref) <= D(tol), (i, xi[i], v[i], float(t_vec[i]), float(ref), tol)
    # the batch equals state-by-state evaluation below the table threshold (which has no table start)
    small = np.concatenate([axis.min_time(xi[j : j + 32], v[j : j + 32]) for j in range(0, n, 32)])
    np.testing.assert_allclose(t_vec, small, rtol=1e-13)
