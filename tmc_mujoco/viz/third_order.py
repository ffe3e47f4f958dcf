"""The figure of a third-order (rate-limited) move beside the second-order one of the same axis: position, velocity,
acceleration, the input and its rate against time, from the exact plans (no simulation)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.axis import AxisModel
from ..core.jerk import plan_rate_limited
from .figures import figure_class, figure_format, save

_THIRD, _SECOND = "#1f77b4", "#ff7f0e"


def third_order_figure(axis: AxisModel, x0: tuple[float, float], target: float, u_rate: float,
                       v_max: float | None = None, *, title: str | None = None, samples: int = 1500):
    """A matplotlib ``Figure``: five panels over time, the rate-limited plan and the second-order plan (whose input
    steps, its rate drawn as the steps themselves)."""
    third = plan_rate_limited(axis, x0, target, u_rate, v_max=v_max)
    cap = {} if v_max is None else {"v_max": v_max}
    second = AxisModel(axis.a, axis.b, axis.u_max, axis.u_min, **cap).plan(x0, target)
    end = 1.05 * max(third.duration, second.duration)
    t = np.linspace(0.0, end, samples)
    fig = figure_class()(figsize=(9.0, 9.0), layout="constrained")
    panels = fig.subplots(5, 1, sharex=True)
    rows = (
        ("position [m]", third.state_at(t)[:, 0], second.state_at(t)[:, 0]),
        ("velocity [m/s]", third.state_at(t)[:, 1], second.state_at(t)[:, 1]),
        ("acceleration [m/s^2]", third.acceleration_at(t), second.acceleration_at(t)),
        ("input u", third.control_at(t), second.control_at(t)),
        ("input rate du/dt [u/s]", third.rate_at(t), None),
    )
    for ax, (label, y3, y2) in zip(panels, rows, strict=True):
        ax.plot(t, y3, color=_THIRD, label=f"rate-limited, T* = {third.duration:.4f} s")
        if y2 is not None:
            ax.plot(t, y2, color=_SECOND, label=f"second order, T* = {second.duration:.4f} s", linestyle="--")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for switch in _input_steps(second):
        panels[4].axvline(switch, color=_SECOND, linestyle="--", alpha=0.7)
    panels[4].axhline(u_rate, color="grey", linewidth=0.8)
    panels[4].axhline(-u_rate, color="grey", linewidth=0.8)
    panels[0].legend(loc="lower right", fontsize="small")
    panels[-1].set_xlabel("time [s]")
    fig.suptitle(title or f"a = {axis.a:g} 1/s, b = {axis.b:g}, u in [{axis.u_min:g}, {axis.u_max:g}], R = {u_rate:g}"
                 " u/s\ndashed in the rate panel: the second-order input's steps")
    return fig


def _input_steps(plan) -> list[float]:
    """The times the second-order plan's input steps (an infinite rate)."""
    times = [p.start for p in plan.arcs[1:]] + [plan.duration]
    return [s for s in times if s > 0.0]


def write_third_order_figure(path: Path | str, *args, **kwargs) -> Path:
    """:func:`third_order_figure` written to ``path`` (PNG, SVG or PDF by its suffix)."""
    return save(third_order_figure(*args, **kwargs), path, figure_format(path))
