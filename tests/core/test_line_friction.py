"""plan_line and plan_path with a moving start over the parameter space.

References from outside ``core/line.py``: the single-axis planner (``AxisModel.plan``) and the 50-digit phase-plane
quadrature of ``tests/line_oracle.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from line_oracle import line_time

from tmc_mujoco import AxisModel, InfeasibleStateError, plan_line


def _oracle_axes(axes):
    return [(ax.a, ax.b, ax.u_min, ax.u_max, None, 0.0) for ax in axes]


def test_moving_start_on_one_damped_axis():
    # one damped axis from a moving start against its own planner: before the fix about one in ten of these
    # stopped the accelerating arc short of the terminal speed it lingers at and skipped part of the line
    rng = np.random.default_rng(0)
    done = 0
    for _ in range(300):
        ax = AxisModel(-float(rng.uniform(0.2, 3.0)), float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.5, 2.0)),
                       -float(rng.uniform(0.5, 2.0)))
        length = float(rng.uniform(0.5, 30.0))
        v0 = float(rng.uniform(0.0, 0.99)) * ax.acc_pos / -ax.a
        try:
            plan = plan_line([ax], [0.0], [length], v0)
        except InfeasibleStateError:  # cannot stop by the goal
            continue
        assert plan.duration == pytest.approx(ax.plan((0.0, v0), length).duration, rel=1e-11)
        assert plan.duration >= length / plan.v_peak
        done += 1
    assert done > 250


def test_moving_start_regression():
    # found by a seeded random search: the accelerating arc ends at the terminal speed 0.75656 m/s, its bracket
    # was cut to the rounded finite time to it, and the plan skipped 2.34 m of the 12.9 m line (T 14.43 s against a
    # lower bound L/v_peak of 17.06 s)
    axes = [AxisModel(0.0, 2.4306156341860565, 1.7387938074772527, -0.7595629832447273),
            AxisModel(-2.6668878914301914, -1.7535977386511001, 0.5898999340459175, -1.9328121459948704),
            AxisModel(0.0, 1.0096634921657792, 0.87026417577398, -1.2560781028738444)]
    start = [0.3892808210083869, 0.49585676339959217, 0.4854463692174983]
    goal = [5.38937006657154, -6.121940204907965, -9.404819780116863]
    v0 = 0.4756385925685796
    plan = plan_line(axes, start, goal, v0)
    assert plan.duration >= plan.length / plan.v_peak
    for prev, arc in zip(plan.arcs, plan.arcs[1:], strict=False):
        assert arc.s0 == pytest.approx(prev.s1, rel=1e-12) and arc.t0 == pytest.approx(prev.t0 + prev.duration)
    assert plan.duration == pytest.approx(line_time(_oracle_axes(axes), start, goal, v0), rel=1e-9)
