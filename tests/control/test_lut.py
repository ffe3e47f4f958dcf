"""Tests that bite the mutants of ``control/lut.py`` (issue #17).

References from outside the module: the switching curve solved by hand (``Gamma(v) = v/a - A/a^2 log(1 + a v/A)``,
``v^2/(2A)`` for a = 0), the interpolation error of a parabola (cubic Hermite with exact slopes is exact,
linear is off by ``dv^2/(8|A|)`` at a cell's middle), and the zero-order-hold step from scipy's ``expm``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from tmc_mujoco import AxisModel, InvalidParameter
from tmc_mujoco.control.lut import CurveTable, LutSampled


def gamma(a, acc_pos, acc_neg, v):
    """The switching curve by hand: the position from which the braking bang of v's sign stops at the target."""
    acc = acc_pos if v < 0 else acc_neg
    if a == 0.0:
        return v * v / (2.0 * acc)
    return v / a - acc / a**2 * math.log1p(a * v / acc)


def zoh(a, b, h):
    """Phi, Gamma of x' = [[0, 1], [0, a]] x + [0, b] u over one tick, by the matrix exponential."""
    m = np.zeros((3, 3))
    m[0, 1], m[1, 1], m[1, 2] = 1.0, a, b
    e = expm(m * h)
    return e[:2, :2], e[:2, 2]


# --- CurveTable ----------------------------------------------------------------------------------------------------
def test_arguments_and_defaults():
    with pytest.raises(InvalidParameter, match=r"^lookup table size must be >= 2 points per branch, got 1$"):
        CurveTable(0.0, 1.0, -1.0, size=1)
    CurveTable(0.0, 1.0, -1.0, size=2)  # two points per branch is a table
    for margin in (0.0, 1.0, 1.5):
        with pytest.raises(InvalidParameter, match=rf"^lookup table margin must be in \(0, 1\), got {margin}$"):
            CurveTable(1.0, 1.0, -1.0, margin=margin)
    t = CurveTable(0.0, 2.0, -1.0)
    assert t.size == 257 and t.cubic and t.n_values == 2 * (2 * 257 - 1) and t.nbytes == 8 * t.n_values
    assert (t.v_lo, t.v_hi) == (-10.0, 10.0)  # no band: the default span
    t = CurveTable(-1.0, 2.0, -1.0, size=5, span=3.0)
    assert (t.v_lo, t.v_hi) == (-3.0, 3.0)
    t = CurveTable(1.0, 6.0, -3.0, size=5, margin=0.25)  # band (-6, 3) for a = 1: (1 - margin) of each edge
    assert t.v_lo == pytest.approx(-4.5, rel=1e-15) and t.v_hi == pytest.approx(2.25, rel=1e-15)


@pytest.mark.parametrize("acc_pos, acc_neg", [(2.0, -1.0), (0.5, -3.0)])
def test_parabola_cubic_exact_linear_off_by_dv2_over_8a(acc_pos, acc_neg):
    size, span = 11, 10.0  # nodes at the integers: v = 1 is a node with slope 1/A there
    cub = CurveTable(0.0, acc_pos, acc_neg, size=size, cubic=True, span=span)
    lin = CurveTable(0.0, acc_pos, acc_neg, size=size, cubic=False, span=span)
    dv = 1.0
    for v in np.linspace(-span, span, 161):
        assert cub(float(v)) == pytest.approx(gamma(0.0, acc_pos, acc_neg, float(v)), rel=1e-13, abs=1e-14)
    for k in range(size - 1):  # cell middles, both branches, the last cell included
        for v in (k + 0.5, -(k + 0.5)):
            acc = acc_pos if v < 0 else acc_neg
            expected = gamma(0.0, acc_pos, acc_neg, v) + dv * dv / (8.0 * acc)  # the chord lies outside
            assert lin(v) == pytest.approx(expected, rel=1e-13)
    assert cub.fallbacks == 0 and lin.fallbacks == 0
    # max_error over the whole table, default range: linear's worst cell middle on the flatter branch
    err, where = lin.max_error()
    worst = dv * dv / (8.0 * min(acc_pos, -acc_neg))
    assert 0.99 * worst <= err <= worst * (1 + 1e-12)
    assert (where < 0) == (acc_pos < -acc_neg)
    err_c, _ = cub.max_error()
    assert err_c <= 1e-13


def test_unstable_curve_and_fallbacks():
    a, ap, an = 1.0, 6.0, -6.0
    t = CurveTable(a, ap, an, size=129, cubic=True)  # grid (-5.88, 5.88)
    for v in (-4.5, -1.3, 0.7, 4.5):
        assert t(v) == pytest.approx(gamma(a, ap, an, v), abs=1e-8)
    assert t.fallbacks == 0
    assert t(t.v_lo) == pytest.approx(gamma(a, ap, an, t.v_lo), rel=1e-14) and t.fallbacks == 0  # the grid's end
    assert t(t.v_hi) == pytest.approx(gamma(a, ap, an, t.v_hi), rel=1e-14) and t.fallbacks == 0
    for k, v in enumerate((5.95, 5.99, -5.95, -5.999), start=1):  # outside the grid: the curve itself, counted
        assert t(v) == pytest.approx(gamma(a, ap, an, v), rel=1e-14)
        assert t.fallbacks == k
    t2 = CurveTable(0.5, 2.0, -1.0, size=9, cubic=False)  # asymmetric: each branch with its own acceleration
    for v in (-3.95, 1.97):
        assert t2(v) == pytest.approx(gamma(0.5, 2.0, -1.0, v), rel=1e-14)
    assert t2.fallbacks == 2
    err, _ = t2.max_error((-1.0, 1.0))
    assert t2.fallbacks == 2  # max_error leaves the count as it was
    assert err > 0.0


# --- LutSampled ----------------------------------------------------------------------------------------------------
PAPER = AxisModel(1.0, 2.0, 3.0)


def test_defaults_and_rest():
    ctl = LutSampled(PAPER, 0.01)
    assert ctl.table.size == 257 and ctl.table.cubic and ctl.table.margin == 0.02
    ctl.set_target(0.5)
    assert ctl(0.5, 0.0) == 0.0
    assert ctl(0.5 + 1e-12, -1e-12) == 0.0  # inside the rest band (1e-9 of the 1 m / 1 m/s scales)


@pytest.mark.parametrize("axis", [PAPER, AxisModel(0.0, -2.0, 1.5, -0.5), AxisModel(-0.7, 1.0, 2.0, -1.0)])
def test_dead_beat_pair_from_the_zoh(axis):
    h = 0.05
    phi, gam = zoh(axis.a, axis.b, h)
    ctl = LutSampled(axis, h)
    ctl.set_target(0.2)
    m = np.column_stack([phi @ gam, gam])
    for xi, v in ((1e-4, -2e-3), (-2e-4, 1e-3), (3e-4, 0.0)):
        u0, u1 = np.linalg.solve(m, -(phi @ phi) @ np.array([xi, v]))
        assert axis.u_min <= min(u0, u1) and max(u0, u1) <= axis.u_max
        assert ctl(0.2 + xi, v) == pytest.approx(u0, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("axis", [PAPER, AxisModel(0.0, -2.0, 1.5, -0.5)])
def test_bang_toward_the_curve_and_the_crossing_tick(axis):
    h = 0.01
    phi, gam = zoh(axis.a, axis.b, h)
    ctl = LutSampled(axis, h)
    ctl.set_target(0.0)
    u_acc_pos, u_acc_neg = axis.acc_pos / axis.b, axis.acc_neg / axis.b
    assert ctl(2.0, 0.0) == u_acc_neg  # above the curve: the negative bang
    assert ctl(-2.0, 0.0) == u_acc_pos
    ap, an = axis.acc_pos, axis.acc_neg
    # a state half a tick's drift above the curve on the v < 0 branch: this tick ends on the curve
    for v in (-0.5, -1.0):
        x = gamma(axis.a, ap, an, v) + 0.3 * h * abs(v)
        u = ctl(x, v)
        assert min(axis.u_min, axis.u_max) <= u <= max(axis.u_min, axis.u_max)
        xe, ve = phi @ np.array([x, v]) + gam * u
        assert xe == pytest.approx(gamma(axis.a, ap, an, float(ve)), abs=1e-9)
        assert u not in (u_acc_pos, u_acc_neg)


def test_side_of_the_curve_off_v_zero():
    # Gamma(2) = 2 + 6 ln(2/3) = -0.433 on the paper axis (v > 0 brakes with -6 m/s^2)
    ctl = LutSampled(PAPER, 0.01)
    assert ctl(-0.2, 2.0) == -3.0  # above the curve (s = 0.233): brake
    assert ctl(-0.6, 2.0) == 3.0  # below it (s = -0.167), moving toward the target: keep accelerating
    # outside the band (|v| < 6) no curve is reached: the strongest braking input, away from the motion
    assert ctl(0.0, 7.0) == -3.0 and ctl(0.0, -7.0) == 3.0


def test_rest_band_follows_the_largest_state_seen():
    ctl = LutSampled(AxisModel(0.0, 1.0, 1.0), 0.01)
    assert ctl(0.0, 0.0) == 0.0  # before any set_target: target 0, at rest
    assert ctl(1.5e-9, 0.0) != 0.0  # outside 1e-9 of the initial 1 m scale
    ctl(100.0, 0.0)
    assert ctl(5e-8, 0.0) == 0.0  # within 1e-9 of 100 m
    ctl(0.0, 100.0)
    assert ctl(0.0, 5e-8) == 0.0  # within 1e-9 of 100 m/s
    ctl.set_target(0.0)  # a new move: the scales start again from 1
    assert ctl(1.5e-9, 0.0) != 0.0


def test_table_of_the_scaled_model_and_its_options():
    ctl = LutSampled(PAPER, 0.01, table_size=33, cubic=False, margin=0.1)
    assert ctl.table.size == 33 and not ctl.table.cubic and ctl.table.margin == 0.1
    assert ctl.table.v_hi == pytest.approx(6.0 * 0.9, rel=1e-15)
    ctl.set_target(1.0, bound_scale=0.5)  # accelerations +-3: band (-3, 3), Gamma of the halved bounds
    assert ctl.table.v_hi == pytest.approx(3.0 * 0.9, rel=1e-15)
    assert ctl.table(1.0) == pytest.approx(gamma(1.0, 3.0, -3.0, 1.0), abs=1e-3)
    assert ctl(1.0, 2.9) == -1.5  # the scaled bang



def test_call_cost_reports_ns_per_call():
    from tmc_mujoco.control.lut import call_cost

    c = call_cost(CurveTable(1.0, 6.0, -6.0, 33, True), n=2000)
    assert set(c) == {"n_calls", "scalar_table_ns", "scalar_direct_ns", "vectorized_linear_table_ns",
                      "vectorized_direct_ns"}
    assert c["n_calls"] == 2000
    # a Python call costs tens of ns, a numpy element well under a microsecond but more than 0.2 ns
    assert 10.0 < c["scalar_table_ns"] < 1e5 and 10.0 < c["scalar_direct_ns"] < 1e5
    assert 0.2 < c["vectorized_linear_table_ns"] < 1e4 and 0.2 < c["vectorized_direct_ns"] < 1e4
