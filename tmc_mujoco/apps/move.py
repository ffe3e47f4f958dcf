"""One synchronized point-to-point move of the bundled gantry: plan T_sync, simulate, write the outputs."""

from __future__ import annotations

import math
from pathlib import Path

from ..core.sync import SyncPlan, plan_synchronized
from ..errors import InvalidParameter

GANTRY_AXES = ("x", "y", "z")
MARGIN = 0.5  # [s] simulated after T_sync, so the recording shows the axes at rest
CONTROL_PERIOD = 0.001  # [s]
#: The controllers that arrive at T_sync: they plan with the scaled bounds' exact switching curve (measured: exact
#: within 0.01 ms, lut within 1.01 ms of T_sync; ptos, lqr and the paper's laws do not reach 1e-6 m by T_sync + 0.5 s).
SYNC_CONTROLLERS = ("exact", "lut")


def check_positions(ids, start, targets) -> None:
    """Start and target inside every joint's range (``ids``: axis name -> identification)."""
    for what, values in (("start", start), ("target", targets)):
        for name, value in zip(GANTRY_AXES, values, strict=True):
            if not math.isfinite(value):
                raise InvalidParameter(f"{what} for axis {name!r} = {value!r} m is not a finite number")
            why = ids[name].outside_range(value)
            if why:
                raise InvalidParameter(f"{what} for axis {name!r} = {value!r} m is {why}")


def move_scenario(start, targets, t_sync: float, controller: str = "exact"):
    """The :class:`~tmc_mujoco.scenario.Scenario` of one synchronized gantry move (duration T_sync + margin).

    Raises:
        InvalidParameter: ``controller`` is not one of :data:`SYNC_CONTROLLERS`.
    """
    from ..resources import models_dir
    from ..scenario import from_dict

    if controller not in SYNC_CONTROLLERS:
        raise InvalidParameter(f"controller {controller!r} cannot make synchronized moves; controllers that can: "
                               f"{', '.join(SYNC_CONTROLLERS)}")
    data = {
        "name": "move",
        "model": "cartesian3.xml",
        "duration": t_sync + MARGIN,
        "control_period": CONTROL_PERIOD,
        "controller": controller,
        "synchronized": True,
        "axes": {name: {"joint": name, "initial": [s, 0.0], "reference": [[0.0, t]]}
                 for name, s, t in zip(GANTRY_AXES, start, targets, strict=True)},
    }
    return from_dict(data, models_dir(), source="move", name="move")


def move_summary(result, metrics, sync: SyncPlan) -> dict:
    """The ``simulate`` summary (where, for a synchronized run, ``analytic_time`` is the planned arrival T_sync and
    ``own_time`` the axis's own T*) plus ``t_sync`` and ``slowest``, and per move the bound ``scale``."""
    from ..summary import summary

    out = summary(result, metrics)
    out["t_sync"] = sync.t_sync
    out["slowest"] = GANTRY_AXES[sync.slowest]
    for i, name in enumerate(GANTRY_AXES):
        mv = out["axes"][name]["moves"][0]
        mv["scale"] = sync.scales[i]
    return out


def move_table(result, metrics, sync: SyncPlan, start, targets) -> str:
    """The printed table: per axis start, target, own T*, bound scale, planned and measured arrival."""
    h = result.control_period
    lines = [
        f"synchronized move  from ({', '.join(f'{s:g}' for s in start)}) m  to "
        f"({', '.join(f'{t:g}' for t in targets)}) m  controller {result.controller}  control period {h * 1e3:g} ms",
        f"T_sync = {sync.t_sync:.9f} s  (slowest axis: {GANTRY_AXES[sync.slowest]})",
        f"{'axis':<5} {'from [m]':>9} {'target [m]':>10} {'own T* [s]':>12} {'scale':>12} {'planned [s]':>12} "
        f"{'arrival [s]':>12} {'arr-plan [ticks]':>16} {'u range used':>20} {'scaled bounds':>20}",
    ]
    for i, name in enumerate(GANTRY_AXES):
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
         labels: tuple[str, ...] = ("recording", "summary"), controller: str = "exact", **outputs):
    """Plan and simulate the move from ``start`` to ``targets`` (x, y, z [m], at rest), write the outputs.

    ``controller`` is one of :data:`SYNC_CONTROLLERS`; ``outputs`` are further keywords of
    :func:`~tmc_mujoco.apps.pipeline.simulate_and_write` (``decimate``, ``camera``, ``plot``, ``trajectory``,
    ``live``, ``progress``).

    Returns:
        The pipeline's :class:`~tmc_mujoco.apps.pipeline.Outcome`.
    """
    from ..resources import models_dir
    from ..sim.model import identify_axes, load_model
    from .pipeline import simulate_and_write

    if controller not in SYNC_CONTROLLERS:  # before the model is compiled
        move_scenario(start, targets, 1.0, controller)
    m = load_model(models_dir() / "cartesian3.xml")
    ids = identify_axes(m, {name: name for name in GANTRY_AXES})
    check_positions(ids, start, targets)
    sync = plan_synchronized([ids[n].model for n in GANTRY_AXES], [(s, 0.0) for s in start], targets,
                             names=GANTRY_AXES)
    return simulate_and_write(
        move_scenario(start, targets, sync.t_sync, controller), rrd=rrd, summary=summary, mode=mode, tool_path=True,
        make_table=lambda r, mm: move_table(r, mm, sync, start, targets),
        make_summary=lambda r, mm: move_summary(r, mm, sync), labels=labels, **outputs,
    )
