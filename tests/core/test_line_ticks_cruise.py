"""tick_aligned_line on capped axes: a cruise whose start and end fall on ticks, on or under every cap, within the
bounds, at most a few ticks longer than the exact plan (which no plan within the bounds and caps can beat)."""

from __future__ import annotations

import numpy as np
import pytest

from tmc_mujoco import AxisModel, plan_line
from tmc_mujoco.core.line import ACCELERATE, BRAKE, CRUISE
from tmc_mujoco.core.line_ticks import tick_aligned_line

H = 1e-3
# the bundled gantry's axes with its drives' caps on x and y (scenarios/gantry.toml)
CAPPED = [AxisModel(-0.95, 0.0475, 60.0, v_max=0.25), AxisModel(-0.886, 0.111, 40.0, v_max=0.3),
          AxisModel(-1.32, 0.331, 20.57, -79.43, v_max=0.4)]


@pytest.mark.parametrize("goal", [(0.3, 0.2, 0.1), (0.1, 0.4, -0.05), (-0.45, 0.1, 0.0), (0.0, 0.0, -0.28),
                                  (0.2, -0.35, 0.25)])
def test_cruise_starts_and_ends_on_ticks_under_the_caps(goal):
    start = (0.0, 0.0, 0.0)
    exact = plan_line(CAPPED, start, goal)
    assert any(a.kind == CRUISE for a in exact.arcs)  # every case here reaches a cap
    p = tick_aligned_line(CAPPED, start, goal, H, headroom=3e-4)
    for kind in (ACCELERATE, CRUISE, BRAKE):
        t = sum(a.duration for a in p.arcs if a.kind == kind)
        assert t > 0.0 and t / H == pytest.approx(round(t / H), abs=1e-6), kind
    assert exact.duration <= p.duration <= exact.duration + 3.0 * H + 1e-3 * exact.duration
    t = np.linspace(0.0, p.duration, 4001)
    s = p.path_at(t)
    for i, ax in enumerate(CAPPED):
        assert np.abs(p.direction[i] * s[:, 1]).max() <= ax.v_max
        u = p.direction[i] * (s[:, 2] - ax.a * s[:, 1]) / ax.b  # the input that keeps axis i on the line
        assert u.max() <= ax.u_max * (1 + 1e-9) and u.min() >= ax.u_min * (1 + 1e-9)
    np.testing.assert_allclose(p.state_at(p.duration)[:, 0], goal, atol=1e-15)
