"""``AxisModel.min_time`` refuses what ``plan()`` refuses, in one line, and keeps broadcasting."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmc_mujoco import AxisModel, InvalidParameter

AXIS = AxisModel(0.0, 1.0, 1.0)  # the unit double integrator: T* from (x, 0) is 2 sqrt(|x|) (by hand)


@pytest.mark.parametrize(("args", "message"), [
    ((0.0, 0.0, math.nan), "target must be a finite number, got nan"),
    ((math.inf, 0.0), "x1 must be a finite number, got inf"),
    ((0.0, -math.inf), "x2 must be a finite number, got -inf"),
    ((np.array([[0.0, 1.0], [2.0, math.nan]]), 0.0), r"x1\[1, 1\] must be a finite number, got nan"),
    ((["a"], 0.0), "x1 must be finite numbers, got \\['a'\\]"),
])
def test_non_finite_or_non_numeric_inputs_are_refused_as_plan_refuses_them(args, message):
    with pytest.raises(InvalidParameter, match=f"^{message}$"):
        AXIS.min_time(*args)


def test_plan_refuses_the_same_nan_target():
    with pytest.raises(InvalidParameter, match="target must be a finite number"):
        AXIS.plan((0.0, 0.0), math.nan)


@pytest.mark.parametrize(("x1", "x2", "target", "shapes"), [
    (np.zeros(2), np.zeros(3), 0.0, r"\(2,\), \(3,\) and \(\)"),
    (np.zeros(2), 0.0, np.zeros(3), r"\(2,\), \(\) and \(3,\)"),
    (np.zeros((2, 3)), np.zeros((3, 2)), 0.0, r"\(2, 3\), \(3, 2\) and \(\)"),
])
def test_shapes_that_do_not_broadcast_are_named(x1, x2, target, shapes):
    with pytest.raises(InvalidParameter, match=f"^x1, x2 and target must broadcast to one shape, got shapes {shapes}$"):
        AXIS.min_time(x1, x2, target)


def test_broadcastable_shapes_still_work():
    t = AXIS.min_time(np.array([[1.0], [4.0]]), np.zeros(3), np.array([0.0, 0.0, 1.0]))
    want = [[2.0, 2.0, 0.0], [4.0, 4.0, 2.0 * math.sqrt(3.0)]]
    assert t.shape == (2, 3) and t == pytest.approx(np.array(want), rel=1e-14, abs=1e-300)


def test_a_distance_beyond_dbl_max_is_too_large_not_infeasible():
    # 1e308 - (-1e308) overflows to inf: the state is finite, its T* (~2e154 s) outside the representable range
    with pytest.raises(InvalidParameter, match="too large to plan in double precision"):
        AXIS.min_time(1e308, 0.0, -1e308)
    with pytest.raises(InvalidParameter, match="too large to plan in double precision"):
        AXIS.plan((1e308, 0.0), -1e308)
