"""Ruckig, an independent second-order planner (``max_jerk = inf``, ``max_velocity = inf``, ``min_acceleration``
for asymmetric bounds), against our T* and our synchronized time on undamped axes: the same to 1e-12 relative off
the switching curve. Ruckig is optional (the ``bench`` extra); without it these are skipped."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("ruckig", reason="ruckig (the bench extra) is not installed: the reference check needs it")

from tmc_mujoco.apps.bench.peers import ruckig_duration, undamped_cases  # noqa: E402
from tmc_mujoco.core.axis import AxisModel  # noqa: E402
from tmc_mujoco.core.sync import plan_synchronized  # noqa: E402


def test_one_dof_durations_agree_off_the_curve():
    cases = undamped_cases(2000, np.random.default_rng(1))
    rel = [abs(ruckig_duration([ax], [x0], [0.0]) - ax.plan(x0).duration) / ax.plan(x0).duration for ax, x0 in cases]
    assert max(rel) <= 1e-12


@pytest.mark.parametrize("target", [0.0, 1.25, -0.75])
def test_one_dof_with_a_target_and_symmetric_bounds(target):
    rng = np.random.default_rng(2)
    for _ in range(300):
        ax = AxisModel(0.0, float(rng.uniform(0.5, 3.0)), float(rng.uniform(0.5, 3.0)))
        x0 = (float(rng.uniform(-2.0, 2.0)), float(rng.uniform(-2.0, 2.0)))
        if abs(float(ax.switching_function(x0[0], x0[1], target))) < 1e-6 * (abs(x0[0] - target) + x0[1] ** 2):
            continue
        ours = ax.plan(x0, target).duration
        assert abs(ruckig_duration([ax], [x0], [target]) - ours) <= 1e-12 * ours


def test_three_dof_time_synchronized_agrees_with_plan_synchronized():
    cases = undamped_cases(600, np.random.default_rng(3))
    for i in range(0, len(cases), 3):
        axes, x0s = [a for a, _ in cases[i:i + 3]], [x for _, x in cases[i:i + 3]]
        ours = plan_synchronized(axes, x0s, [0.0] * 3).t_sync
        assert abs(ruckig_duration(axes, x0s, [0.0] * 3) - ours) <= 1e-12 * ours
