"""LQR gains against python-control's ``control.lqr`` and the double integrator's closed form.

Kills the mutation ``K = B^T P`` (R^-1 dropped): every case has r != 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

control = pytest.importorskip("control")

from tmc_mujoco import AxisModel  # noqa: E402
from tmc_mujoco.control import lqr_gains, make_controller  # noqa: E402

CASES = [
    # a, b, (q1, q2), r
    (0.0, 1.0, (1.0, 0.0), 4.0),
    (0.0, 2.5, (400.0, 4.0), 0.01),
    (-1.5, 1.0, (10.0, 1.0), 0.2),
    (1.0, 2.0, (1.0, 0.5), 3.0),  # the paper's unstable axis
    (0.3, -0.7, (2.0, 0.0), 0.05),  # b < 0
    (-20.0, 50.0, (1e4, 10.0), 1e-4),
]


@pytest.mark.parametrize("a,b,q,r", CASES)
def test_gains_equal_python_control(a, b, q, r):
    A = np.array([[0.0, 1.0], [0.0, a]])
    B = np.array([[0.0], [b]])
    K, _, _ = control.lqr(A, B, np.diag(q), np.array([[r]]))
    k1, k2 = lqr_gains(a, b, q, r)
    np.testing.assert_allclose([k1, k2], np.asarray(K).ravel(), rtol=1e-9, atol=1e-12)
    # and the closed loop is stable (the gain is the stabilizing solution, not just a Riccati root)
    eig = np.linalg.eigvals(A - B @ np.array([[k1, k2]]))
    assert np.all(eig.real < 0.0)


@pytest.mark.parametrize("b", [1.0, 3.0, -2.0])
@pytest.mark.parametrize("q1,q2,r", [(1.0, 0.0, 1.0), (9.0, 2.0, 0.25), (4.0, 1.0, 16.0)])
def test_double_integrator_closed_form(b, q1, q2, r):
    """a = 0 by hand from the Riccati equation: k1 = sgn(b) sqrt(q1/r), k2 = sgn(b) sqrt((q2 + 2 sqrt(q1 r)/|b|)/r)."""
    k1, k2 = lqr_gains(0.0, b, (q1, q2), r)
    s = math.copysign(1.0, b)
    assert k1 == pytest.approx(s * math.sqrt(q1 / r), rel=1e-10)
    assert k2 == pytest.approx(s * math.sqrt((q2 + 2.0 * math.sqrt(q1 * r) / abs(b)) / r), rel=1e-10)


def test_controller_uses_brysons_rule_and_saturates():
    """The lqr controller's default gains are Bryson's rule, R = 1/u_ref^2 with u_ref the smaller bound."""
    axis = AxisModel(-0.5, 2.0, 3.0, -1.5)
    ctl = make_controller("lqr", axis, 0.001, pos_scale=0.1, vel_scale=0.4)
    A = np.array([[0.0, 1.0], [0.0, -0.5]])
    B = np.array([[0.0], [2.0]])
    K, _, _ = control.lqr(A, B, np.diag([1 / 0.1**2, 1 / 0.4**2]), np.array([[1.5**2]]) ** -1)
    np.testing.assert_allclose(ctl.gains, np.asarray(K).ravel(), rtol=1e-9)
    ctl.set_target(0.0)
    # a small error: linear; a large one: clipped to the bound on each side
    x = 1e-4
    assert ctl(x, 0.0) == pytest.approx(-K[0, 0] * x, rel=1e-9)
    assert ctl(10.0, 0.0) == axis.u_min and ctl(-10.0, 0.0) == axis.u_max


def test_default_design_is_brysons_rule_with_the_smaller_bound():
    """Defaults pos_scale = 5 cm, vel_scale = 0.5 m/s, u_ref = min(u_max, -u_min) (here -u_min = 0.8 < u_max)."""
    axis = AxisModel(0.4, 1.5, 2.0, -0.8)
    ctl = make_controller("lqr", axis, 0.001)
    A = np.array([[0.0, 1.0], [0.0, 0.4]])
    B = np.array([[0.0], [1.5]])
    K, _, _ = control.lqr(A, B, np.diag([1 / 0.05**2, 1 / 0.5**2]), np.array([[0.8**2]]) ** -1)
    np.testing.assert_allclose(ctl.gains, np.asarray(K).ravel(), rtol=1e-9)


def test_feedback_signs_and_the_unsaturated_law():
    axis = AxisModel(0.0, 1.0, 1.0)
    k = (3.0, 2.0)
    ctl = make_controller("lqr", axis, 0.001, gains=k, saturate=False)
    ctl.set_target(0.5)
    # u = -k1 (x1 - target) - k2 x2, unclipped: far beyond the bound of 1
    assert ctl(0.5, 0.25) == -0.5
    assert ctl(10.5, 0.0) == -30.0 and ctl(0.5, -4.0) == 8.0
    sat = make_controller("lqr", axis, 0.001, gains=k)
    sat.set_target(0.5)
    assert sat(10.5, 0.0) == -1.0 and sat(0.5, 0.25) == -0.5


@pytest.mark.parametrize("q,r", [((0.0, 1.0), 1.0), ((1.0, -1e-9), 1.0), ((1.0, 0.0), 0.0), ((1.0, 0.0), -2.0)])
def test_bad_weights_are_refused(q, r):
    from tmc_mujoco.errors import InvalidParameter

    with pytest.raises(InvalidParameter, match=r"LQR weights must be q1 > 0, q2 >= 0, r > 0"):
        lqr_gains(0.0, 1.0, q, r)
