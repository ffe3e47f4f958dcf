"""The third-order figure draws the two exact plans it names: each panel's lines are the plans' own values."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from tmc_mujoco.core.axis import AxisModel  # noqa: E402
from tmc_mujoco.core.jerk import plan_rate_limited  # noqa: E402
from tmc_mujoco.viz.third_order import third_order_figure, write_third_order_figure  # noqa: E402


def test_panels_are_the_plans(tmp_path):
    axis = AxisModel(-1.5, 0.8, 2.0, -1.0)
    fig = third_order_figure(axis, (0.0, 0.0), 0.4, 5.0, v_max=0.6)
    third = plan_rate_limited(axis, (0.0, 0.0), 0.4, 5.0, v_max=0.6)
    second = AxisModel(-1.5, 0.8, 2.0, -1.0, v_max=0.6).plan((0.0, 0.0), 0.4)
    panels = fig.axes
    assert len(panels) == 5
    t = panels[0].lines[0].get_xdata()
    assert t[-1] >= max(third.duration, second.duration)
    np.testing.assert_array_equal(panels[0].lines[0].get_ydata(), third.state_at(t)[:, 0])
    np.testing.assert_array_equal(panels[1].lines[1].get_ydata(), second.state_at(t)[:, 1])
    np.testing.assert_array_equal(panels[4].lines[0].get_ydata(), third.rate_at(t))
    assert f"{third.duration:.4f}" in panels[0].lines[0].get_label()
    out = write_third_order_figure(tmp_path / "f.png", axis, (0.0, 0.0), 0.4, 5.0, v_max=0.6)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
