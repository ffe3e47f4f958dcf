"""Tests of tmc_mujoco.control.ptos written against the survivors of a mutation run (issue #17).

Expected values: Workman's closed forms for the double integrator (a = 0: V = sqrt(2*alpha*A*|e|), the linear zone
y_l = 2*alpha*A/k2^2 with k1 = k2^2/2, worked out by hand from f(y) = y*f'(y)), the switching curve in 60 digits
(tests/decimal_ref.py) for a != 0, and the law's formula at the target (u = -(k2 + a)*x2/b, plus the friction of the
velocity's sign).
"""

from __future__ import annotations

import math
from decimal import localcontext

import pytest
from decimal_ref import D
from decimal_ref import curve as decimal_curve

from tmc_mujoco.control import ptos as ptos_module
from tmc_mujoco.control.ptos import PTOS
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.errors import InvalidParameter

# a = 0, b = 1, bounds +2 / -1.5: the branch toward e > 0 brakes with A_neg = -1.5, toward e < 0 with A_pos = 2.
DI = AxisModel(0.0, 1.0, 2.0, -1.5)


def test_defaults_and_parameter_bounds():
    c = PTOS(DI, 0.001)
    assert (c.alpha, c.k2) == (0.9, 20.0)
    with pytest.raises(InvalidParameter, match="alpha"):
        PTOS(DI, 0.001, alpha=0.0)
    unstable = AxisModel(2.0, 1.0, 3.0)
    with pytest.raises(InvalidParameter, match="k2"):
        PTOS(unstable, 0.001, k2=2.0)  # k2 must exceed a strictly
    PTOS(unstable, 0.001, k2=2.5)
    PTOS(DI, 0.001, k2=0.5)  # any k2 > 0 for a <= 0
    with pytest.raises(InvalidParameter) as err:
        PTOS(AxisModel(-1.0, 1.0, 1.0), 0.001, k2=-1.0)
    assert str(err.value) == "PTOS k2 must be > max(a, 0) = 0.0 1/s, got -1.0"


@pytest.mark.parametrize("e", [1.0, 0.5, 3.0, 0.03, 1e-3, -1.0, -0.5, -3.0, -0.03, -1e-3])
def test_double_integrator_curve_and_reference_by_hand(e):
    """e = +-0.03 lies between the two zones' half-widths 0.027 and 0.036: outside on one side, inside on the other."""
    alpha, k2 = 0.9, 10.0
    c = PTOS(DI, 0.001, alpha=alpha, k2=k2)
    acc = 1.5 if e > 0 else 2.0  # |A| of the branch that brakes toward the target
    vel = math.copysign(math.sqrt(2 * alpha * acc * abs(e)), e)
    assert c.velocity_on_curve(e) == pytest.approx(vel, rel=1e-14)
    y_l = 2 * alpha * acc / k2**2
    if abs(e) > y_l:
        assert c.f(e) == pytest.approx(math.copysign(abs(vel) - alpha * acc / k2, e), rel=1e-13)
    else:
        assert c.f(e) == pytest.approx(k2 / 2 * e, rel=1e-13)


def test_double_integrator_linear_zone_by_hand():
    alpha, k2 = 0.9, 10.0
    c = PTOS(DI, 0.001, alpha=alpha, k2=k2)
    z = c.linear_zone
    assert z["y_l_pos"] == pytest.approx(2 * alpha * 1.5 / k2**2, rel=1e-13)
    assert z["y_l_neg"] == pytest.approx(2 * alpha * 2.0 / k2**2, rel=1e-13)
    assert z["k1_pos"] == pytest.approx(k2**2 / 2, rel=1e-12) and z["k1_neg"] == pytest.approx(k2**2 / 2, rel=1e-12)
    assert c.f(0.0) == 0.0
    assert c.velocity_on_curve(0.0) == 0.0
    # e = 1 exactly (and V = 1 exactly for alpha*A = 1/2): nothing special there
    c2 = PTOS(AxisModel(0.0, 1.0, 0.5 / 0.8), 0.001, alpha=0.8, k2=10.0)
    assert c2.velocity_on_curve(1.0) == pytest.approx(1.0, rel=1e-15)
    assert c2.f(1.0) == pytest.approx(1.0 - 0.5 / 10.0, rel=1e-14)


def test_bound_scale_rescales_the_zone():
    alpha, k2 = 0.9, 10.0
    c = PTOS(DI, 0.001, alpha=alpha, k2=k2)
    c.set_target(1.0, bound_scale=0.5)
    assert c.linear_zone["y_l_pos"] == pytest.approx(2 * alpha * 0.75 / k2**2, rel=1e-13)
    c.set_target(2.0)
    assert c.linear_zone["y_l_pos"] == pytest.approx(2 * alpha * 1.5 / k2**2, rel=1e-13)


@pytest.mark.parametrize("model", [AxisModel(2.0, 1.0, 3.0, -2.0), AxisModel(0.5, 2.0, 3.0, -2.0),
                                   AxisModel(-1.5, 1.0, 1.0, -2.0)])
def test_curve_of_a_drifting_axis_against_60_digits(model):
    """V_alpha(e) is the velocity of the discounted curve at distance e: its 60-digit position is -e, also next to
    the band edge of an unstable axis; the safeguarded Newton gets there well within its budget."""
    alpha = 0.9
    c = PTOS(model, 0.001, alpha=alpha, k2=20.0)
    ap, an = alpha * model.acc_pos, alpha * model.acc_neg
    calls = []
    real = ptos_module.planner.curve_position_f

    def counted(*args):
        calls.append(args)
        return real(*args)

    es = [1e-3, 0.1, 1.0, 5.0, -1e-3, -0.1, -1.0, -5.0]
    if model.a > 0:
        es += [12.0, -12.0]  # next to the band edge
    for e in es:
        calls.clear()
        ptos_module.planner.curve_position_f = counted
        try:
            v = c.velocity_on_curve(e)
        finally:
            ptos_module.planner.curve_position_f = real
        # a handful of evaluations; next to the band edge of a strongly unstable axis (a*|V| -> alpha*|A|) the
        # Newton points leave the bracket and bisection takes over (the budget is 100)
        limit = 50 if model.a >= 1.0 and abs(e) >= 5.0 else 12
        assert len(calls) <= limit, (e, len(calls))
        assert (v > 0) == (e > 0)
        if model.a > 0:  # below the discounted band edge |A_brake|/a
            assert abs(v) < alpha * abs(model.acc_neg if e > 0 else model.acc_pos) / model.a
        with localcontext() as ctx:
            ctx.prec = 60
            pos = decimal_curve(D(model.a), D(ap), D(an), D(v))
            assert pos is not None
            # as a velocity error (dx/dv = v/(a v + A) grows without bound at the band edge): ~ulps of v
            brake = alpha * (model.acc_neg if e > 0 else model.acc_pos)
            dv = abs(float(pos) + e) * abs(model.a * v + brake) / abs(v)
            assert dv <= 1e-14 * abs(v), (e, v, dv)


@pytest.mark.parametrize("model", [AxisModel(2.0, 1.0, 3.0, -2.0), AxisModel(-1.5, 1.0, 1.0, -2.0)])
def test_linear_zone_is_the_tangent_of_the_outer_reference(model):
    """f is C1 at y_l: the slope of the outer f just outside equals k1/k2 (finite differences of f itself)."""
    c = PTOS(model, 0.001, alpha=0.9, k2=5.0)
    z = c.linear_zone
    for sign, y, k1 in ((1.0, z["y_l_pos"], z["k1_pos"]), (-1.0, z["y_l_neg"], z["k1_neg"])):
        h = 1e-5 * y
        slope = (c.f(sign * (y + 2 * h)) - c.f(sign * (y + h))) / (sign * h)
        assert slope == pytest.approx(k1 / c.k2, rel=1e-4)
        assert c.f(sign * y * (1 + 1e-12)) == pytest.approx(k1 / c.k2 * sign * y, rel=1e-9)


def test_law_at_the_target_compensates_drift_and_friction():
    # At the target f(0) = 0: u = (k2*(0 - x2) - a*x2)/b, within the bounds here.
    m = AxisModel(-0.5, 2.0, 5.0)
    c = PTOS(m, 0.001, alpha=0.9, k2=20.0)
    c.set_target(0.25)
    assert c(0.25, 0.1) == pytest.approx(-(20.0 - 0.5) * 0.1 / 2.0, rel=1e-15)
    # Coulomb feed-forward: the friction of the velocity's sign, even where the loop brakes; none at rest on target.
    mf = AxisModel(0.0, 1.0, 5.0, coulomb=0.2)
    cf = PTOS(mf, 0.001, alpha=0.9, k2=20.0)
    cf.set_target(0.0)
    assert cf(0.0, 0.1) == pytest.approx(-2.0 + 0.2, rel=1e-15)
    assert cf(0.0, -0.1) == pytest.approx(2.0 - 0.2, rel=1e-15)
    assert cf(0.0, 0.0) == 0.0
