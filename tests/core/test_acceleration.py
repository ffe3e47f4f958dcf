"""``acceleration_at`` of axis, line and path plans: the derivative of ``state_at``'s velocity (central differences
away from the pieces' boundaries) and the axis ODE ``a*v + b*u - |b|*coulomb*sgn(v)`` with ``control_at``'s u."""

import math

import numpy as np
import pytest

import tmc_mujoco as tmc

AXES = [
    tmc.AxisModel(1.0, 2.0, 3.0),  # the paper's unstable axis
    tmc.AxisModel(-0.95, 1 / 21.05, 60.0),  # the gantry's x, no limits
    tmc.AxisModel(0.0, 1.0, 2.0, -0.5),  # double integrator, asymmetric bounds
    tmc.AxisModel(-0.95, 1 / 21.05, 60.0, v_max=0.25, coulomb=2.0),  # x with its cap and friction
    tmc.AxisModel(-1.3245, 1 / 3.02, 20.57, -79.43, coulomb=1.5),  # z: gravity-loaded, friction
]
STARTS = [((-3.0, 5.0), 2.0), ((0.0, 0.0), 0.3), ((0.1, -0.2), -0.4), ((0.0, 0.0), 0.4), ((0.05, 0.1), -0.2)]


def _interior(boundaries, duration, n=400, gap=1e-4):
    """Times inside (0, duration) at least ``gap`` from every boundary (where the acceleration jumps)."""
    t = np.linspace(0.0, duration, n + 2)[1:-1]
    keep = np.all(np.abs(t[:, None] - np.asarray(boundaries)[None, :]) > gap, axis=1)
    return t[keep]


def _boundaries(plan):
    return [0.0, plan.duration] + [p.start for p in plan.arcs]


@pytest.mark.parametrize("k", range(len(AXES)))
def test_axis_acceleration_is_the_derivative_of_the_velocity(k):
    axis, (x0, target) = AXES[k], STARTS[k]
    plan = axis.plan(x0, target)
    t = _interior(_boundaries(plan), plan.duration)
    h = 1e-6 * plan.duration
    fd = (plan.state_at(t + h)[:, 1] - plan.state_at(t - h)[:, 1]) / (2 * h)
    acc = plan.acceleration_at(t)
    assert acc.shape == t.shape
    scale = max(abs(axis.acc_pos), abs(axis.acc_neg), abs(axis.a) * max(abs(plan.state_at(t)[:, 1]).max(), 1e-9))
    np.testing.assert_allclose(acc, fd, rtol=0, atol=1e-6 * scale)


@pytest.mark.parametrize("k", range(len(AXES)))
def test_axis_acceleration_is_the_ode_with_the_plans_input(k):
    axis, (x0, target) = AXES[k], STARTS[k]
    plan = axis.plan(x0, target)
    t = _interior(_boundaries(plan), plan.duration, gap=1e-9)
    v = plan.state_at(t)[:, 1]
    u = plan.control_at(t)
    ode = axis.a * v + axis.b * u - abs(axis.b) * axis.coulomb * np.sign(v)
    np.testing.assert_allclose(plan.acceleration_at(t), ode, rtol=1e-12, atol=1e-12 * abs(axis.acc_pos))


def test_a_cruise_at_the_cap_has_zero_acceleration_and_rest_after_the_end():
    axis = AXES[3]
    plan = axis.plan((0.0, 0.0), 0.4)
    cruise = next(p for p in plan.arcs if p.kind == "cruise")
    mid = cruise.start + 0.5 * cruise.duration
    assert plan.acceleration_at(mid) == 0.0
    assert math.isclose(plan.state_at(mid)[1], 0.25, rel_tol=1e-12)
    assert np.all(plan.acceleration_at([plan.duration, plan.duration + 1.0]) == 0.0)


def test_two_arc_plan_hand_solved():
    # Double integrator x'' = u, |u| <= 1, from rest 1 m away: bang +1 for 1 s, then -1 for 1 s.
    plan = tmc.AxisModel(0.0, 1.0, 1.0).plan((0.0, 0.0), 1.0)
    assert plan.acceleration_at([0.0, 0.5, 0.999, 1.001, 1.5, 2.0, 3.0]).tolist() == [1, 1, 1, -1, -1, 0, 0]


def _gantry_axes():
    return [AXES[3], tmc.AxisModel(-8 / 9.03, 1 / 9.03, 40.0, v_max=0.3, coulomb=1.2), AXES[4]]


def test_line_acceleration_is_the_derivative_of_the_velocity_and_the_ode():
    axes = _gantry_axes()
    plan = tmc.plan_line(axes, (0.0, 0.0, 0.0), (0.3, 0.2, 0.1))
    bounds = [arc.t0 for arc in plan.arcs]
    t = _interior(bounds, plan.duration)
    h = 1e-7
    fd = (plan.state_at(t + h)[..., 1] - plan.state_at(t - h)[..., 1]) / (2 * h)
    acc = plan.acceleration_at(t)
    assert acc.shape == (len(t), 3)
    np.testing.assert_allclose(acc, fd, rtol=0, atol=1e-5)
    v = plan.state_at(t)[..., 1]
    a = np.array([ax.a for ax in axes])
    b = np.array([ax.b for ax in axes])
    fric = np.array([ax.friction_acc for ax in axes])
    ode = a * v + b * plan.control_at(t) - fric * np.sign(v)
    np.testing.assert_allclose(acc, ode, rtol=0, atol=1e-9)


def test_path_acceleration_is_the_derivative_of_the_velocity_and_zero_at_the_end():
    axes = _gantry_axes()
    plan = tmc.plan_path(axes, [(0.0, 0.0, 0.0), (0.2, 0.1, 0.0), (0.3, 0.2, 0.1)])
    bounds = [s + arc.t0 for s, seg in zip(plan.starts, plan.segments, strict=True) for arc in seg.arcs]
    t = _interior(bounds + list(plan.starts), plan.duration)
    h = 1e-7
    fd = (plan.state_at(t + h)[..., 1] - plan.state_at(t - h)[..., 1]) / (2 * h)
    np.testing.assert_allclose(plan.acceleration_at(t), fd, rtol=0, atol=1e-5)
    assert np.all(plan.acceleration_at([plan.duration, plan.duration + 1.0]) == 0.0)
