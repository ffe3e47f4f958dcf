"""One straight-line (or waypoint) move of a gantry (the bundled one by default): plan the exact line, simulate it,
write the outputs."""

from __future__ import annotations

from pathlib import Path

from ..errors import InvalidParameter
from .gantry import MARGIN, machine, machine_data, scenario_inputs, start_state

#: How refusals name a line move's points: ``path.waypoints[0]`` is the start, then the via points in order, the
#: last the goal.
SOURCE = "move --line"


def line_scenario(waypoints, *, base=None):
    """The :class:`~tmc_mujoco.scenario.Scenario` of one path move through ``waypoints`` on ``base``'s machine
    (:func:`~tmc_mujoco.apps.gantry.machine_data`; None: the bundled model alone). Its ``duration`` is the margin
    alone, rounded up to a tick: run it with ``margin=MARGIN`` (:func:`~tmc_mujoco.sim.run.run`), which plans the
    path and runs until that margin after its arrival."""
    from ..scenario import from_dict

    data, base_dir = machine_data(base)
    ticks = -int(-MARGIN // data["control_period"])  # whole ticks, so the run ends on one
    data |= {"name": "move", "duration": ticks * data["control_period"],
             "path": {"waypoints": [list(p) for p in waypoints]}}
    return from_dict(data, base_dir, source=SOURCE, name="move")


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
    for i, name in enumerate(result.axes):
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


def line_move(waypoints, *, rrd: Path | None, summary: Path | str | None, mode: str = "callback",
              labels: tuple[str, ...] = ("recording", "summary"), scenario: str | Path | None = None, **outputs):
    """Plan and simulate the path move through ``waypoints`` (start, via points..., goal; one position [m] per axis;
    at rest at each), write the outputs (``outputs``: further keywords of
    :func:`~tmc_mujoco.apps.pipeline.simulate_and_write`).

    The run loads the model, identifies the axes and plans the path once; its length (t_line + margin) follows from
    that plan (:func:`~tmc_mujoco.sim.run.run` with ``margin``).

    Args:
        waypoints: the points; a first point None: the scenario's initial position, which must be at rest.
        scenario: the machine (:func:`~tmc_mujoco.apps.gantry.machine`): a scenario file or a bundled scenario's
            name; None: the bundled gantry.

    Returns:
        The pipeline's :class:`~tmc_mujoco.apps.pipeline.Outcome`.

    Raises:
        InvalidParameter: a start that is not at rest.
        ScenarioError: a point outside a joint's range, repeated consecutive points (naming ``path.waypoints[i]``).
    """
    from ..sim.run import run
    from .pipeline import simulate_and_write

    base = machine(scenario)
    pts = list(waypoints)
    start, velocities = start_state(base, pts[0])
    for name, v in zip(base.axes, velocities, strict=True):
        if v != 0.0:
            raise InvalidParameter(f"a line move starts at rest; {base.source}: axes.{name}.initial has velocity "
                                   f"{v!r} m/s: give the start (--from)")
    pts[0] = start
    return simulate_and_write(
        line_scenario(pts, base=base), rrd=rrd, summary=summary, mode=mode, tool_path=True,
        make_table=line_table, labels=labels, inputs=scenario_inputs(base),
        run=lambda sc, mode: run(sc, mode=mode, margin=MARGIN), **outputs,
    )
