"""One straight-line (or waypoint) move of the bundled gantry: plan the exact line, simulate it, write the outputs."""

from __future__ import annotations

import math
from pathlib import Path

from ..core.path import PathPlan, plan_path
from ..errors import InvalidParameter
from .move import CONTROL_PERIOD, GANTRY_AXES, MARGIN, check_positions


def line_scenario(waypoints, t_line: float):
    """The :class:`~tmc_mujoco.scenario.Scenario` of one path move through ``waypoints`` (duration t_line + margin,
    rounded up to a tick)."""
    from ..resources import models_dir
    from ..scenario import from_dict

    ticks = -int(-(t_line + MARGIN) // CONTROL_PERIOD)  # whole ticks, so the run ends on one
    data = {
        "name": "move",
        "model": "cartesian3.xml",
        "duration": ticks * CONTROL_PERIOD,
        "control_period": CONTROL_PERIOD,
        "axes": {name: {"joint": name} for name in GANTRY_AXES},
        "path": {"waypoints": [list(p) for p in waypoints]},
    }
    return from_dict(data, models_dir(), source="move", name="move")


def line_summary(result, metrics) -> dict:
    """The ``simulate`` summary (``analytic_time`` of every axis is the planned arrival t_line) plus ``t_line`` [s],
    ``max_path_deviation`` [m] (from every physics step), its bound under a held input ``held_deviation_bound`` [m],
    the ``waypoints`` and the controller's ``replans``."""
    from ..summary import summary

    p = result.path
    out = summary(result, metrics)
    out["t_line"] = p.plan.duration
    out["max_path_deviation"] = p.max_deviation
    out["held_deviation_bound"] = p.held_bound
    out["waypoints"] = [list(w) for w in p.plan.waypoints]
    out["replans"] = p.replans
    return out


def line_table(result, metrics) -> str:
    """The printed table: the path, t_line, the deviation, and per axis the planned and measured arrival."""
    p, h = result.path, result.control_period
    pts = "  ->  ".join(f"({', '.join(f'{x:g}' for x in w)})" for w in p.plan.waypoints)
    lines = [
        f"line move  {pts} m  control period {h * 1e3:g} ms",
        f"t_line = {p.plan.duration:.9f} s  ({len(p.plan.segments)} segment(s))  max deviation from the path "
        f"{p.max_deviation * 1e6:.2f} um (every physics step; held-input bound {p.held_bound * 1e6:.2f} um)",
        f"{'axis':<5} {'from [m]':>9} {'target [m]':>10} {'planned [s]':>12} {'arrival [s]':>12} "
        f"{'arr-plan [ticks]':>16} {'final error [m]':>15} {'u range used':>20}",
    ]
    for i, name in enumerate(GANTRY_AXES):
        mm = metrics[name][0]
        u = result.axes[name].control[:-1]
        arr = "never" if mm.arrival_time is None else f"{mm.arrival_time:.6f}"
        late = "" if mm.arrival_time is None else f"{(mm.arrival_time - p.plan.duration) / h:+.3f}"
        lines.append(f"{name:<5} {p.plan.waypoints[0][i]:>9.4f} {p.plan.waypoints[-1][i]:>10.4f} "
                     f"{p.plan.duration:>12.9f} {arr:>12} {late:>16} {mm.final_error[0]:>15.2e} "
                     f"{f'[{u.min():.4g}, {u.max():.4g}]':>20}")
    lines.append("planned: t_line, the exact minimum time along the path (at rest at each waypoint); arrival: from "
                 "the start,\nwithin tolerance of the goal to the end; u range used [units of u above the hold]")
    return "\n".join(lines)


def plan_gantry_path(waypoints) -> PathPlan:
    """The exact plan through ``waypoints`` on the bundled gantry's identified axes.

    Raises:
        InvalidParameter: a point outside a joint's range, or two consecutive points equal.
    """
    from ..resources import models_dir
    from ..sim.model import identify_axes, load_model

    m = load_model(models_dir() / "cartesian3.xml")
    ids = identify_axes(m, {name: name for name in GANTRY_AXES})
    pts = [tuple(float(x) for x in p) for p in waypoints]
    check_positions(ids, pts[0], pts[-1])
    for k, p in enumerate(pts[1:-1], start=1):
        for name, value in zip(GANTRY_AXES, p, strict=True):
            why = ids[name].outside_range(value) if math.isfinite(value) else "not a finite number"
            if why:
                raise InvalidParameter(f"via point {k} for axis {name!r} = {value!r} m is {why}")
    for k in range(1, len(pts)):
        if pts[k] == pts[k - 1]:
            what = "the goal" if k == len(pts) - 1 else f"via point {k}"
            raise InvalidParameter(f"{what} {pts[k]!r} repeats the point before it: a segment needs two points")
    return plan_path([ids[n].model for n in GANTRY_AXES], pts)


def line_move(waypoints, *, rrd: Path | None, summary: Path | str | None, mode: str = "callback",
              labels: tuple[str, ...] = ("recording", "summary"), **outputs):
    """Plan and simulate the path move through ``waypoints`` (start, via points..., goal; x, y, z [m]; at rest at
    each), write the outputs (``outputs``: further keywords of
    :func:`~tmc_mujoco.apps.pipeline.simulate_and_write`).

    Returns:
        The pipeline's :class:`~tmc_mujoco.apps.pipeline.Outcome`.

    Raises:
        InvalidParameter: a point outside a joint's range, repeated consecutive points.
    """
    from .pipeline import simulate_and_write

    plan = plan_gantry_path(waypoints)
    return simulate_and_write(
        line_scenario(plan.waypoints, plan.duration), rrd=rrd, summary=summary, mode=mode, tool_path=True,
        make_table=line_table, make_summary=line_summary, labels=labels, **outputs,
    )
