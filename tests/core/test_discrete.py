"""The n-period closed form of a one-period affine map, against plain iteration of the map and, for the exact
zero-order hold, against the matrix exponential of the continuous axis (scipy)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import expm

from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.errors import InvalidParameter


def _iterate(tm: TickMap, x, v, u, n):
    for _ in range(n):
        x, v = x + tm.alpha * v + tm.gamma * u + tm.c1, tm.beta * v + tm.delta * u + tm.c2
    return x, v


def _zoh_expm(a, b, h):
    """Exact discretization of [x1, x2, u]' = [[0, 1, 0], [0, a, b], [0, 0, 0]] over h (Van Loan)."""
    e = expm(np.array([[0.0, 1.0, 0.0], [0.0, a, b], [0.0, 0.0, 0.0]]) * h)
    return e[0, 1], e[1, 1], e[0, 2], e[1, 2]  # alpha, beta, gamma, delta


@pytest.mark.parametrize(("a", "b", "h"), [(-0.95, 0.0475, 1e-3), (0.0, 1.0, 1e-3), (1.0, 2.0, 1e-3),
                                           (-40.0, 3.0, 0.01), (1e-9, 1.0, 0.02)])
def test_zero_order_hold_is_the_matrix_exponential(a, b, h):
    tm = TickMap.zero_order_hold(a, b, h)
    want = _zoh_expm(a, b, h)
    assert (tm.alpha, tm.beta, tm.gamma, tm.delta) == pytest.approx(want, rel=1e-13, abs=0.0)


@given(beta=st.floats(0.5, 1.5), alpha=st.floats(1e-4, 1e-2), gamma=st.floats(-1e-3, 1e-3),
       delta=st.floats(1e-4, 1.0), c1=st.floats(-1e-6, 1e-6), c2=st.floats(-1e-6, 1e-6),
       x=st.floats(-1.0, 1.0), v=st.floats(-1.0, 1.0), u=st.floats(-5.0, 5.0), n=st.integers(0, 60))
def test_closed_form_equals_iteration(beta, alpha, gamma, delta, c1, c2, x, v, u, n):
    tm = TickMap(1e-3, alpha, beta, gamma, delta, c1, c2)
    got = tm.advance(x, v, u, n)
    want = _iterate(tm, x, v, u, n)
    # rounding of n iterations, relative to the largest term that moved
    size = (1.0 + abs(x) + abs(v) + abs(delta * u) + abs(gamma * u)) * max(1.0, beta ** n) * (n + 1) ** 2
    assert got == pytest.approx(want, abs=1e-12 * size)


def test_semi_implicit_euler_double_integrator_by_hand():
    # MuJoCo's Euler on x'' = u: v+ = v + h u, x+ = x + h v+ = x + h v + h^2 u. After n steps from rest under u = 1:
    # v = n h, x = h^2 (1 + 2 + ... + n) = h^2 n (n + 1) / 2.
    h = 1e-3
    tm = TickMap(h, h, 1.0, h * h, h)
    x, v = tm.advance(0.0, 0.0, 1.0, 1000)
    assert v == pytest.approx(1.0, rel=1e-14)
    assert x == pytest.approx(h * h * 1000 * 1001 / 2, rel=1e-13)


def test_input_response_is_the_derivative():
    tm = TickMap(1e-3, 9.9e-4, 0.999, 4e-7, 8e-4, 1e-9, -2e-9)
    gx, gv = tm.input_response(37)
    x1, v1 = _iterate(tm, 0.0, 0.0, 1.0, 37)
    x0, v0 = _iterate(tm, 0.0, 0.0, 0.0, 37)
    assert (gx, gv) == pytest.approx((x1 - x0, v1 - v0), rel=1e-12)


@pytest.mark.parametrize(("kw", "match"), [
    ({"beta": 0.0}, "beta = dv\\+/dv must be > 0"),
    ({"beta": -0.5}, "beta = dv\\+/dv must be > 0"),
    ({"delta": 0.0}, "delta = dv\\+/du must be nonzero"),
    ({"alpha": math.nan}, "alpha must be a finite number"),
    ({"period": 0.0}, "period must be > 0"),
])
def test_bad_maps_are_refused(kw, match):
    args = {"period": 1e-3, "alpha": 1e-3, "beta": 1.0, "gamma": 5e-7, "delta": 1e-3} | kw
    with pytest.raises(InvalidParameter, match=match):
        TickMap(**args)


def test_lead_of_semi_implicit_euler_is_half_a_period():
    # a = 0, semi-implicit Euler: v+ = v + h*b*u, x+ = x + h*v+, so from rest x_n = b*u*h^2*n*(n+1)/2
    # = b*u*(n*h)^2/2 + (h/2)*v_n: the positions lead the continuous arc by h/2 per unit of velocity gained
    h, b = 1e-3, 2.0
    euler = TickMap(h, h, 1.0, h * h * b, h * b)
    assert euler.lead == pytest.approx(h / 2, rel=1e-9)
    assert TickMap.zero_order_hold(-0.95, 0.05, h).lead == 0.0
    x, v = euler.advance(0.0, 0.0, 3.0, 40)
    assert x == pytest.approx(b * 3.0 * (40 * h) ** 2 / 2 + euler.lead * v, rel=1e-12)
