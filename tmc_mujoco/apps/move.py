"""One synchronized point-to-point move of a gantry (the bundled one by default): plan T_sync, simulate, write the
outputs."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING

from ..core.sync import SyncPlan, plan_synchronized
from ..errors import InvalidParameter, ScenarioError

if TYPE_CHECKING:
    from ..scenario import Scenario

GANTRY_AXES = ("x", "y", "z")
MARGIN = 0.5  # [s] simulated after T_sync, so the recording shows the axes at rest
CONTROL_PERIOD = 0.001  # [s]
#: The controllers that arrive at T_sync: they plan with the scaled bounds' exact switching curve (measured: exact
#: within 0.01 ms, lut within 1.01 ms of T_sync; ptos, lqr and the paper's laws do not reach 1e-6 m by T_sync + 0.5 s).
SYNC_CONTROLLERS = ("exact", "lut")
#: The machine ``move`` drives by default: the bundled gantry scenario, whose x and y drives are capped.
DEFAULT_MACHINE = "gantry"


def machine(scenario: str | Path | None = None) -> Scenario:
    """The scenario whose machine a move runs on: its model, keyframe, joints, velocity caps, control period,
    controller options and initial state (the model brings the friction and the integrator). Its set-points,
    duration, controller and ``[path]`` are the scenario's own run and play no part.

    Args:
        scenario: a scenario file or a bundled scenario's name; None: :data:`DEFAULT_MACHINE`.

    Raises:
        ScenarioError: the file does not load; it has other than three axes (``move`` takes X Y Z, one coordinate per
            axis in the order of its ``[axes]`` tables), or loads or model error (``[[disturbances]]``,
            ``[mismatch]``), which belong to a run at its times, not to the machine.
    """
    from ..scenario import load, resolve

    sc = load(resolve(DEFAULT_MACHINE if scenario is None else str(scenario)))
    if len(sc.axes) != len(GANTRY_AXES):
        raise ScenarioError(f"{sc.source}: axes: move takes three coordinates X Y Z, one per axis; the scenario has "
                            f"{len(sc.axes)}: {', '.join(sc.axes)}")
    if sc.disturbances:
        raise ScenarioError(f"{sc.source}: disturbances: move runs the machine without a scenario's loads; remove "
                            "them, or run the scenario with simulate")
    if (sc.mismatch_a, sc.mismatch_b) != (1.0, 1.0):
        raise ScenarioError(f"{sc.source}: mismatch: move runs the machine without a scenario's model error; remove "
                            "it, or run the scenario with simulate")
    return sc


def machine_data(base: Scenario | None) -> tuple[dict, Path]:
    """The scenario keys (and the base directory) of ``base``'s machine, to build a move on; None: the bundled model
    alone, without caps (the library's default; ``move`` itself runs :func:`machine`)."""
    from ..resources import models_dir

    if base is None:
        return {"model": "cartesian3.xml", "control_period": CONTROL_PERIOD,
                "axes": {name: {"joint": name} for name in GANTRY_AXES}}, models_dir()
    data = {"model": str(base.model), "control_period": base.control_period,
            "options": {k: list(v) if isinstance(v, tuple) else v for k, v in base.options.items()},
            "axes": {name: {"joint": a.joint} | ({"v_max": a.v_max} if math.isfinite(a.v_max) else {})
                     for name, a in base.axes.items()}}
    if base.keyframe is not None:
        data["keyframe"] = base.keyframe
    return data, base.model.parent


def identified(base: Scenario | None):
    """``base``'s machine compiled and identified: axis name -> identification, with each axis's cap on its model."""
    from ..sim.model import identify_axes, load_model

    data, base_dir = machine_data(base)
    m = load_model(Path(base_dir) / data["model"])
    ids = identify_axes(m, {name: a["joint"] for name, a in data["axes"].items()}, keyframe=data.get("keyframe"))
    return {name: dataclasses.replace(ident, model=dataclasses.replace(ident.model, v_max=a["v_max"]))
            if "v_max" in a else ident for (name, ident), a in zip(ids.items(), data["axes"].values(), strict=True)}


def check_positions(ids, start, targets) -> None:
    """Start and target inside every joint's range (``ids``: axis name -> identification, in axis order)."""
    for what, values in (("start", start), ("target", targets)):
        for name, value in zip(ids, values, strict=True):
            if not math.isfinite(value):
                raise InvalidParameter(f"{what} for axis {name!r} = {value!r} m is not a finite number")
            why = ids[name].outside_range(value)
            if why:
                raise InvalidParameter(f"{what} for axis {name!r} = {value!r} m is {why}")


def move_scenario(start, targets, t_sync: float, controller: str = "exact", *, base: Scenario | None = None,
                  velocities=None):
    """The :class:`~tmc_mujoco.scenario.Scenario` of one synchronized move (duration T_sync + margin) on ``base``'s
    machine (:func:`machine_data`), from ``start`` at ``velocities`` (default at rest).

    Raises:
        InvalidParameter: ``controller`` is not one of :data:`SYNC_CONTROLLERS`.
    """
    from ..scenario import from_dict

    if controller not in SYNC_CONTROLLERS:
        raise InvalidParameter(f"controller {controller!r} cannot make synchronized moves; controllers that can: "
                               f"{', '.join(SYNC_CONTROLLERS)}")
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


def scenario_inputs(base: Scenario) -> dict:
    """The scenario file a move's machine came from, which no output may be."""
    return {"scenario": base.source}


def move(start, targets, *, rrd: Path | None, summary: Path | str | None, mode: str = "callback",
         labels: tuple[str, ...] = ("recording", "summary"), controller: str = "exact",
         scenario: str | Path | None = None, **outputs):
    """Plan and simulate the move from ``start`` to ``targets`` (one position [m] per axis), write the outputs.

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

    if controller not in SYNC_CONTROLLERS:  # before the model is compiled
        move_scenario((0.0,) * 3, (0.0,) * 3, 1.0, controller)
    base = machine(scenario)
    if start is None:
        start, velocities = zip(*(a.initial for a in base.axes.values()), strict=True)
    else:
        velocities = (0.0,) * len(start)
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
