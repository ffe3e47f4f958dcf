"""One synchronized point-to-point move of a gantry (the bundled one by default): plan T_sync, simulate, write the
outputs."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..core.sync import SyncPlan, plan_synchronized
from ..errors import InvalidParameter
from .gantry import MARGIN, check_positions, identified, machine, machine_data, scenario_inputs, start_state

if TYPE_CHECKING:
    from ..scenario import Scenario

#: The controllers that arrive at T_sync: they plan with the scaled bounds' exact switching curve (measured: exact
#: within 0.01 ms, lut within 1.01 ms of T_sync; ptos, lqr and the paper's laws do not reach 1e-6 m by T_sync + 0.5 s).
SYNC_CONTROLLERS = ("exact", "lut")


def check_controller(controller: str) -> None:
    """Refuse a controller that cannot make synchronized moves (:data:`SYNC_CONTROLLERS`).

    Raises:
        InvalidParameter: naming the controller and those that can.
    """
    if controller not in SYNC_CONTROLLERS:
        raise InvalidParameter(f"controller {controller!r} cannot make synchronized moves; controllers that can: "
                               f"{', '.join(SYNC_CONTROLLERS)}")


def move_scenario(start, targets, t_sync: float, controller: str = "exact", *, base: Scenario | None = None,
                  velocities=None):
    """The :class:`~tmc_mujoco.scenario.Scenario` of one synchronized move (duration T_sync + margin) on ``base``'s
    machine (:func:`machine_data`), from ``start`` at ``velocities`` (default at rest).

    Raises:
        InvalidParameter: ``controller`` is not one of :data:`SYNC_CONTROLLERS`.
    """
    from ..scenario import from_dict

    check_controller(controller)
    data, base_dir = machine_data(base)
    velocities = (0.0,) * len(start) if velocities is None else velocities
    data |= {"name": "move", "duration": t_sync + MARGIN, "controller": controller, "synchronized": True}
    data["axes"] = {name: ax | {"initial": [s, v], "reference": [[0.0, t]]}
                    for (name, ax), s, v, t in zip(data["axes"].items(), start, velocities, targets, strict=True)}
    return from_dict(data, base_dir, source="move", name="move")


def move_summary(result, metrics, sync: SyncPlan) -> dict:
    """The ``simulate`` summary (where, for a synchronized run, ``analytic_time`` is the planned arrival T_sync and
    ``own_time`` the axis's own T*) plus ``t_sync`` and ``slowest``, and per move the bound ``scale``."""
    from ..summary import summary

    names = list(result.axes)
    out = summary(result, metrics)
    out["t_sync"] = sync.t_sync
    out["slowest"] = names[sync.slowest]
    for i, name in enumerate(names):
        mv = out["axes"][name]["moves"][0]
        mv["scale"] = sync.scales[i]
    return out


def move_table(result, metrics, sync: SyncPlan, start, targets) -> str:
    """The printed table: per axis start, target, own T*, bound scale, planned and measured arrival."""
    h = result.control_period
    names = list(result.axes)
    lines = [
        f"synchronized move  from ({', '.join(f'{s:g}' for s in start)}) m  to "
        f"({', '.join(f'{t:g}' for t in targets)}) m  controller {result.controller}  control period {h * 1e3:g} ms",
        f"T_sync = {sync.t_sync:.9f} s  (slowest axis: {names[sync.slowest]})",
        f"{'axis':<5} {'from [m]':>9} {'target [m]':>10} {'own T* [s]':>12} {'scale':>12} {'planned [s]':>12} "
        f"{'arrival [s]':>12} {'arr-plan [ticks]':>16} {'u range used':>20} {'scaled bounds':>20}",
    ]
    for i, name in enumerate(names):
        mm = metrics[name][0]
        planned = sync.delays[i] + sync.plans[i].duration  # an axis friction keeps from slowing waits first
        bounds = sync.plans[i].axis
        u = result.axes[name].control[:-1]
        arr = "never" if mm.arrival_time is None else f"{mm.arrival_time:.6f}"
        late = "" if mm.arrival_time is None else f"{(mm.arrival_time - planned) / h:+.3f}"
        used = f"[{u.min():.4g}, {u.max():.4g}]"
        allowed = f"[{bounds.u_min:.4g}, {bounds.u_max:.4g}]"
        lines.append(f"{name:<5} {start[i]:>9.4f} {targets[i]:>10.4f} {sync.own_times[i]:>12.9f} "
                     f"{sync.scales[i]:>12.9f} {planned:>12.9f} {arr:>12} {late:>16} {used:>20} {allowed:>20}")
    lines.append("own T*: the axis's minimum time alone; scale: its bounds' scale factor for the common time; "
                 "planned: its\nplanned arrival; arrival: from the start, within tolerance of the target to the end; "
                 "u range used and\nscaled bounds [units of u]")
    return "\n".join(lines)


def move(start, targets, *, rrd: Path | None, summary: Path | str | None, mode: str = "callback",
         labels: tuple[str, ...] = ("recording", "summary"), controller: str = "exact",
         scenario: str | Path | None = None, **outputs):
    """Plan and simulate the move from ``start`` to ``targets`` (one position [m] per axis), write the outputs.

    The machine is identified here to plan T_sync, which sets the run's duration; the run identifies it again.

    Args:
        start: the start positions [m], at rest; None: the scenario's initial state (positions and velocities).
        targets: where the move ends, at rest [m].
        scenario: the machine (:func:`machine`): a scenario file or a bundled scenario's name; None: the bundled
            gantry.
        controller: one of :data:`SYNC_CONTROLLERS`.
        outputs: further keywords of :func:`~tmc_mujoco.apps.pipeline.simulate_and_write` (``decimate``,
            ``camera``, ``plot``, ``trajectory``, ``live``, ``progress``).

    Returns:
        The pipeline's :class:`~tmc_mujoco.apps.pipeline.Outcome`.
    """
    from .pipeline import simulate_and_write

    check_controller(controller)  # before the model is compiled
    base = machine(scenario)
    start, velocities = start_state(base, start)
    ids = identified(base)
    check_positions(ids, start, targets)
    names = tuple(ids)
    sync = plan_synchronized([ids[n].model for n in names], list(zip(start, velocities, strict=True)), targets,
                             names=names)
    return simulate_and_write(
        move_scenario(start, targets, sync.t_sync, controller, base=base, velocities=velocities), rrd=rrd,
        summary=summary, mode=mode, tool_path=True, make_table=lambda r, mm: move_table(r, mm, sync, start, targets),
        make_summary=lambda r, mm: move_summary(r, mm, sync), labels=labels, inputs=scenario_inputs(base), **outputs,
    )
