"""PTOS, the boundary-layer laws and the lookup-table law: closed-form cases and short MuJoCo runs."""

import math

import pytest

from tmc_mujoco.control import CONTROLLERS, make_controller
from tmc_mujoco.control.boundary import PaperBandLaw, SaturatedLayerLaw
from tmc_mujoco.control.lut import CurveTable, LutSampled, call_cost
from tmc_mujoco.control.ptos import PTOS
from tmc_mujoco.core import planner
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.errors import InvalidParameter

PAPER = AxisModel(1.0, 2.0, 3.0)


def test_registered():
    for name, cls in (("ptos", PTOS), ("paper-band", PaperBandLaw), ("paper-sat", SaturatedLayerLaw),
                      ("lut", LutSampled)):
        assert CONTROLLERS[name] is cls
        assert isinstance(make_controller(name, PAPER, 0.001), cls)


def test_ptos_double_integrator_matches_workman():
    # a = 0: V_alpha(e) = sqrt(2 alpha A e); with the offset alpha*A/k2 the C1 linear zone is y_l = 2 alpha A/k2^2,
    # k1 = k2^2/2.
    ax = AxisModel(0.0, 1.0, 1.0)
    c = PTOS(ax, 0.001, alpha=0.9, k2=10.0)
    for e in (0.01, 0.5, 3.0):
        assert c.velocity_on_curve(e) == pytest.approx(math.sqrt(2 * 0.9 * e), rel=1e-12)
        assert c.velocity_on_curve(-e) == pytest.approx(-math.sqrt(2 * 0.9 * e), rel=1e-12)
    z = c.linear_zone
    assert z["y_l_pos"] == pytest.approx(2 * 0.9 / 100, rel=1e-9)
    assert z["k1_pos"] == pytest.approx(50.0, rel=1e-9)
    # f is continuous at the zone edge
    y = z["y_l_pos"]
    assert c.f(y * (1 - 1e-9)) == pytest.approx(c.f(y * (1 + 1e-9)), abs=1e-8)


def test_ptos_curve_unstable_axis():
    c = PTOS(PAPER, 0.001, alpha=0.9, k2=20.0)
    for e in (1e-3, 0.1, 1.0, 5.0, 50.0):
        v = c.velocity_on_curve(e)
        assert 0 < v < 0.9 * 6.0
        assert planner.curve_position_f(1.0, 5.4, -5.4, v) == pytest.approx(-e, rel=1e-9)
    assert c.velocity_on_curve(-1.0) == pytest.approx(-c.velocity_on_curve(1.0))
    # inside the linear zone: u = (k2*(k1/k2 e - x2) - a x2)/b
    e = 0.5 * c.linear_zone["y_l_pos"]
    c.set_target(e)
    k1 = c.linear_zone["k1_pos"]
    assert c(0.0, 0.0) == pytest.approx(k1 * e / 2.0)


def test_ptos_rejects_bad_parameters():
    with pytest.raises(InvalidParameter, match="alpha"):
        PTOS(PAPER, 0.001, alpha=1.0)
    with pytest.raises(InvalidParameter, match="k2"):
        PTOS(PAPER, 0.001, k2=0.5)


def test_boundary_laws():
    band = PaperBandLaw(PAPER, 0.001, k=100.0, delta=0.01)
    sat = SaturatedLayerLaw(PAPER, 0.001, delta=0.01)
    band.set_target(0.0)
    sat.set_target(0.0)
    # far from the curve: the bang of eq. (24)
    assert band(1.0, 0.0) == -3.0 and sat(1.0, 0.0) == -3.0
    assert band(-1.0, 0.0) == 3.0 and sat(-1.0, 0.0) == 3.0
    # inside the layer
    assert band(0.005, 0.0) == 0.0  # tanh(k*0) = 0: no position feedback inside the band
    assert sat(0.005, 0.0) == pytest.approx(-1.5)
    assert abs(float(PAPER.switching_function(0.0, 1e-3))) <= 0.01
    assert band(0.0, 1e-3) == pytest.approx(-3.0 * math.tanh(0.1))
    with pytest.raises(InvalidParameter, match="delta"):
        SaturatedLayerLaw(PAPER, 0.001, delta=0.0)


@pytest.mark.parametrize("cubic,size,tol", [(False, 257, 5e-4), (True, 65, 1e-5), (True, 257, 1e-7)])
def test_curve_table_error(cubic, size, tol):
    tab = CurveTable(PAPER.a, PAPER.acc_pos, PAPER.acc_neg, size, cubic)
    err, _ = tab.max_error((-3.0, 5.0))
    assert err < tol
    assert tab(0.0) == 0.0
    assert tab(tab.v_hi) == pytest.approx(float(planner.curve_position(1.0, 6.0, -6.0, tab.v_hi)), rel=1e-12)
    # outside the grid: direct evaluation, counted
    assert tab(5.95) == pytest.approx(planner.curve_position_f(1.0, 6.0, -6.0, 5.95))
    assert tab.fallbacks == 1


def test_curve_table_cubic_converges_fourth_order():
    e1 = CurveTable(1.0, 6.0, -6.0, 65, True).max_error((-3, 5))[0]
    e2 = CurveTable(1.0, 6.0, -6.0, 129, True).max_error((-3, 5))[0]
    assert 10 < e1 / e2 < 24


def test_call_cost_keys():
    c = call_cost(CurveTable(1.0, 6.0, -6.0, 33, False), n=2000)
    assert {"scalar_table_ns", "scalar_direct_ns", "vectorized_linear_table_ns", "vectorized_direct_ns"} <= set(c)
    assert all(c[k] > 0 for k in c if k.endswith("_ns"))


def test_lut_law_lands_without_plant_physics():
    """The LUT law on the exact ZOH discretization of the paper's axis lands within a few ticks of T*.

    The plant is written here (scipy ``expm`` of the augmented matrix), not the controller's own ``_tick_end``."""
    import numpy as np
    from scipy.linalg import expm

    h = 0.001
    aug = np.zeros((3, 3))
    aug[0, 1], aug[1, 1], aug[1, 2] = 1.0, PAPER.a, PAPER.b
    zoh = expm(aug * h)
    phi, gam = zoh[:2, :2], zoh[:2, 2]
    ctl = LutSampled(PAPER, h, table_size=257, cubic=True)
    ctl.set_target(2.0)
    x, v = -3.0, 5.0
    t_star = PAPER.plan((x, v), 2.0).duration
    signs = []
    ticks = 0
    for _ in range(4000):
        ticks += 1
        u = ctl(x, v)
        if u != 0.0:
            signs.append(math.copysign(1.0, u))
        x, v = (float(c) for c in phi @ np.array([x, v]) + gam * u)
        if abs(x - 2.0) <= 1e-9 and abs(v) <= 1e-9:
            break
    arrival = ticks * h
    assert t_star <= arrival + 1e-12 <= t_star + 3 * h
    assert sum(1 for a, b in zip(signs, signs[1:], strict=False) if a != b) <= 2
