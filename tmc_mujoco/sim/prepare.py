"""What a run needs, loaded and checked before anything is stepped or written: the compiled model and its
identified axes, and every refusal of a scenario the model makes possible (periods, ranges, velocity bands,
horizons, stops)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import InfeasibleStateError, InvalidParameter, ScenarioError
from ..scenario import Scenario
from .model import AxisIdentification, identify_axes, load_model

__all__ = ["prepare"]


def _with_cap(ident: AxisIdentification, v_max: float) -> AxisIdentification:
    """The identification with the scenario's velocity cap on its model (unchanged without one)."""
    if v_max == math.inf:
        return ident
    return dataclasses.replace(ident, model=dataclasses.replace(ident.model, v_max=v_max))


def prepare(scenario: Scenario):
    """Load and validate everything a run needs, before anything is stepped or written.

    Args:
        scenario: what to run.

    Returns:
        ``(model, identifications)``: the compiled model and axis name -> :class:`AxisIdentification`.

    Raises:
        ScenarioError: the control period is not a multiple of the timestep, a synchronized scenario's axes step at
            different times, a position or a path waypoint is outside its joint's range (less the joint's margin),
            an initial velocity is outside the feasible band, or an axis cannot stop inside its range from its
            initial state; one line each.
        ModelError: the model does not load or an axis cannot be identified.
    """
    m = load_model(scenario.model)
    n_sub = scenario.control_period / m.opt.timestep
    if abs(n_sub - round(n_sub)) > 1e-9 * n_sub or round(n_sub) < 1:
        raise ScenarioError(
            f"{scenario.source}: control_period: {scenario.control_period!r} s is not a multiple of the model "
            f"timestep {m.opt.timestep!r} s"
        )
    ids = identify_axes(m, {name: spec.joint for name, spec in scenario.axes.items()}, keyframe=scenario.keyframe)
    ids = {name: _with_cap(ident, scenario.axes[name].v_max) for name, ident in ids.items()}
    if scenario.synchronized:
        times = {name: [t for t, _ in spec.reference] for name, spec in scenario.axes.items()}
        first_name, first = next(iter(times.items()))
        for name, ts in times.items():
            if ts != first:
                raise ScenarioError(
                    f"{scenario.source}: axes.{name}.reference: a synchronized scenario needs the same step times on "
                    f"every axis; {first_name!r} has {first}, {name!r} has {ts}"
                )
    if scenario.path is not None:  # before the axes, whose start and goal are its first and last points
        for i, point in enumerate(scenario.path.waypoints):
            for name, value in zip(scenario.axes, point, strict=True):
                why = ids[name].outside_range(value)
                if why:
                    raise ScenarioError(f"{scenario.source}: path.waypoints[{i}]: {name} = {value!r} m is {why}")
    for name, spec in scenario.axes.items():
        ident = ids[name]
        checks = [(f"axes.{name}.initial[0]", spec.initial[0])]
        checks += [(f"axes.{name}.reference[{i}]", sp) for i, (_, sp) in enumerate(spec.reference)]
        for key, value in checks:
            why = ident.outside_range(value)
            if why:
                raise ScenarioError(f"{scenario.source}: {key}: position {value!r} m is {why}")
        lo, hi = ident.model.velocity_bounds
        if not lo < spec.initial[1] < hi:
            raise ScenarioError(
                f"{scenario.source}: axes.{name}.initial[1]: velocity {spec.initial[1]!r} m/s is outside the feasible "
                f"band ({lo!r}, {hi!r}) m/s of axis {name!r} (a = {ident.model.a!r} > 0)"
            )
        _check_horizons(scenario, name, ident.model)
        _check_stop(scenario, name, ident)
    return m, ids


def _extreme(plan, side: float) -> float:
    """The plan's farthest position [m] in the direction ``side`` (+1 or -1): sampled, then sampled again
    around the farthest sample, to well below a micrometre."""
    t = np.linspace(0.0, plan.duration, 4097)
    x = side * plan.state_at(t)[:, 0]
    i = int(np.argmax(x))
    t = np.linspace(t[max(i - 1, 0)], t[min(i + 1, len(t) - 1)], 4097)
    return float(side * np.max(side * plan.state_at(t)[:, 0]))


def _check_stop(scenario: Scenario, name: str, ident: AxisIdentification) -> None:
    """The first move's time-optimal plan brakes at the bound from the start whenever the axis moves away from
    its target or too fast to stop at it, so its farthest point is the nearest stop there is: outside the positions
    where the joint's limit does not act, no controller can keep the axis off its limit."""
    spec = scenario.axes[name]
    if ident.joint_range is None or not spec.reference:
        return
    try:
        plan = ident.model.plan(spec.initial, spec.reference[0][1])
    except (InvalidParameter, InfeasibleStateError):
        return  # the velocity band and the horizon checks above speak for such a start
    lo, hi = ident.free_range
    for side, bound in ((1.0, hi), (-1.0, lo)):
        x = _extreme(plan, side)
        if side * x > side * bound or not math.isfinite(x):
            x0, v0 = spec.initial
            raise ScenarioError(
                f"{scenario.source}: axes.{name}.initial: from {x0!r} m at {v0!r} m/s axis {name!r} cannot stop "
                f"inside joint {ident.joint!r} range: braking at its bound it reaches {x:.9g} m, "
                f"{ident.outside_range(x)}"
            )


def _check_horizons(scenario: Scenario, name: str, model) -> None:
    """Each move of an unstable axis, planned from where the previous one ends (at rest at its set-point), must be
    short enough to run forward in double precision (see :meth:`AxisModel.check_horizon`)."""
    if model.a <= 0.0:
        return
    spec = scenario.axes[name]
    start = spec.initial
    for i, (_, target) in enumerate(spec.reference):
        key = f"{scenario.source}: axes.{name}.reference[{i}]"
        try:
            model.check_horizon(model.plan(start, target).duration, what="T*")
        except (InvalidParameter, InfeasibleStateError) as exc:
            raise ScenarioError(f"{key}: the move to {target!r} m: {exc}") from None
        start = (target, 0.0)
