"""The gantry a move runs on, shared by ``move`` and ``move --line``: the machine (a scenario's model, joints,
caps, control period and initial state), the scenario keys a move is built on, where a move starts, and what it
refuses before anything is compiled."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InvalidParameter, ScenarioError

if TYPE_CHECKING:
    from ..scenario import Scenario

GANTRY_AXES = ("x", "y", "z")
MARGIN = 0.5  # [s] simulated after T_sync, so the recording shows the axes at rest
CONTROL_PERIOD = 0.001  # [s]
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
            ``[mismatch]``), which belong to a run at its times, not to the machine; or an axis's ``u_rate``
            (synchronized moves have no rate limit).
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
    rated = [name for name, a in sc.axes.items() if a.u_rate is not None]
    if rated:  # it would be dropped: the machine's moves are synchronized, and those have no rate limit
        raise ScenarioError(f"{sc.source}: axes.{rated[0]}.u_rate: move runs synchronized moves, which have no rate "
                            "limit; remove it, or run the scenario with simulate")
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


def start_state(base: Scenario, start) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(positions [m], velocities [m/s]) a move on ``base``'s machine starts from: ``start`` at rest, or for None the
    machine's initial state."""
    if start is None:
        pos, vel = zip(*(a.initial for a in base.axes.values()), strict=True)
        return tuple(pos), tuple(vel)
    return tuple(start), (0.0,) * len(start)


def scenario_inputs(base: Scenario) -> dict:
    """The scenario file a move's machine came from, which no output may be."""
    return {"scenario": base.source}
