"""The line reference (tests/line_oracle.py) checked on its own, against what needs neither it nor the package's line
planner: hand-solved double integrators with friction, and the single-axis T* (a line along one axis is that axis's
own move) from the 60-digit single-axis reference."""

import math

import pytest
from decimal_ref import min_time as ref_min_time
from line_oracle import OutsideDomain, line_time, path_time


def _double_integrator_time(length, up, down):
    """Accelerate at ``up``, brake at ``down`` (both > 0) over ``length`` from rest to rest."""
    w = math.sqrt(2 * length / (1 / up + 1 / down))
    return w / up + w / down


def test_friction_by_hand():
    # x'' = u - 0.5 sgn(x'), |u| <= 1: accelerates at 0.5, brakes at 1.5
    assert line_time([(0.0, 1.0, -1.0, 1.0, None, 0.5)], [0.0], [1.0]) == pytest.approx(
        _double_integrator_time(1.0, 0.5, 1.5), rel=1e-15)
    assert line_time([(0.0, 1.0, -1.0, 1.0, None, 0.5)], [0.0], [1.0]) == pytest.approx(2.3094010767585, rel=1e-13)


@pytest.mark.parametrize("b", [2.0, -2.0])
def test_two_axes_and_friction_by_hand(b):
    # d = (0.6, 0.8), L = 5: axis 1 pushes the path at up to |b|·3/0.6 whatever the sign of b, its friction
    # |b|·0.25/0.6 against accelerating and with braking; axis 2 at 2/0.8 both ways
    axes = [(0.0, b, -3.0, 3.0, None, 0.25), (0.0, 1.0, -2.0, 2.0, None, 0.0)]
    f1 = abs(b) * 0.25 / 0.6
    up = min(abs(b) * 3.0 / 0.6 - f1, 2.0 / 0.8)
    down = min(abs(b) * 3.0 / 0.6 + f1, 2.0 / 0.8)
    assert line_time(axes, [0.0, 0.0], [3.0, 4.0]) == pytest.approx(_double_integrator_time(5.0, up, down), rel=1e-14)


def test_cap_and_moving_start_by_hand():
    # a = 0, |v'| <= 1, cap 0.5: from v0 = 0.25, accelerate 0.25 s, cruise, brake 0.5 s
    axes = [(0.0, 1.0, -1.0, 1.0, 0.5, 0.0)]
    t_up, s_up = 0.25, (0.5**2 - 0.25**2) / 2
    s_dn = 0.5**2 / 2
    expected = t_up + (2.0 - s_up - s_dn) / 0.5 + 0.5
    assert line_time(axes, [0.0], [2.0], v0=0.25) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("a", [-2.0, -0.3, 0.0, 0.4, 1.0])
@pytest.mark.parametrize("b", [1.5, -0.7])
@pytest.mark.parametrize("target", [0.3, -2.0])
def test_one_axis_is_the_single_axis_time(a, b, target):
    u_max, u_min = 2.0, -1.25
    acc = sorted((b * u_max, b * u_min))
    a_pos, a_neg = acc[1], acc[0]
    expected = float(ref_min_time(a, a_pos, a_neg, -target, 0.0))  # xi = x0 - target, from rest
    assert line_time([(a, b, u_min, u_max, None, 0.0)], [0.0], [target]) == pytest.approx(expected, rel=1e-13)


def test_outside_the_domain_is_said():
    with pytest.raises(OutsideDomain, match="cannot accelerate"):
        line_time([(0.0, 1.0, -1.0, 1.0, None, 1.0)], [0.0], [1.0])  # friction equals the push
    with pytest.raises(OutsideDomain, match="too fast"):
        line_time([(0.0, 1.0, -1.0, 1.0, None, 0.0)], [0.0], [0.1], v0=1.0)


def test_path_is_the_sum_of_its_segments():
    axes = [(0.0, 1.0, -1.0, 1.0, None, 0.0)] * 2
    assert path_time(axes, [[0, 0], [1, 0], [1, 1]]) == pytest.approx(4.0, rel=1e-15)
