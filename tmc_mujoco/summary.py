"""The JSON summary of a run and its printed table."""

from __future__ import annotations

import math

from .metrics import not_arrived, run_metrics
from .result import PathTrace, RunResult


def _f(x):
    return None if x is None else float(x)


def summary(result: RunResult, metrics=None) -> dict:
    """The ``simulate`` summary schema (see the README).

    A summary is written only for a run that finished; a run that failed (a MuJoCo warning, a contact or a joint
    limit on an axis: :class:`~tmc_mujoco.errors.RunFailed`) writes none, so no file can be mistaken for a result.
    ``status`` is ``"ok"`` when every move arrived, else ``"not_arrived"``, and then ``"not_arrived"`` lists each
    move that did not, ``{"axis": NAME, "move": INDEX}`` (the key is absent from an ``"ok"`` summary).

    A path run (a scenario with ``[path]``; every axis's ``analytic_time`` is then the planned arrival t_line) adds
    :func:`path_fields`. An axis with a rate limit adds ``u_rate`` [units of u per s], and each of its moves
    ``rate_time``, the third-order T* from the move's start state and the input held then [s] (None if infeasible),
    which is then also its ``analytic_time``; ``own_time`` stays the second-order T*.
    """
    metrics = metrics or run_metrics(result)
    axes = {}
    for name, ax in result.axes.items():
        moves = []
        for mm, move in zip(metrics[name], ax.moves, strict=True):
            moves.append({
                "t_start": mm.t_start,
                "x0": [float(mm.x0[0]), float(mm.x0[1])],
                "target": mm.target,
                "analytic_time": _f(mm.analytic_time),
                "own_time": _f(mm.own_time),
                "arrival_time": _f(mm.arrival_time),
                "final_error": [mm.final_error[0], mm.final_error[1]],
                "switches": mm.switches,
                "switches_after_arrival": mm.switches_after,
                "peak_output": mm.peak_output,
                "peak_control": mm.peak_control,
                "final_approach": move.final_approach,
                "min_ticks": move.min_ticks,
                "learned": move.learned,
            })
            if ax.u_rate is not None:
                moves[-1]["rate_time"] = None if move.rate_plan is None else move.rate_plan.duration
        axes[name] = {"joint": ax.joint, "a": ax.model.a, "b": ax.model.b, "u_min": ax.model.u_min,
                      "u_max": ax.model.u_max, "u_hold": ax.u_hold, "coulomb": ax.model.coulomb,
                      "v_max": _f(ax.model.v_max) if math.isfinite(ax.model.v_max) else None, "moves": moves}
        if ax.u_rate is not None:
            axes[name]["u_rate"] = ax.u_rate
    missed = not_arrived(metrics)
    out = {"status": "not_arrived" if missed else "ok", "scenario": result.scenario, "model": result.model_path,
           "controller": result.controller, "timestep": result.timestep, "control_period": result.control_period,
           "duration": result.duration, "axes": axes}
    if missed:
        out["not_arrived"] = [{"axis": name, "move": index} for name, index in missed]
    if result.path is not None:
        out |= path_fields(result.path)
    return out


def path_fields(trace: PathTrace) -> dict:
    """What a path run's :class:`~tmc_mujoco.result.PathTrace` adds to its summary: ``t_line`` (the exact
    minimum time along the path [s]), ``max_path_deviation`` (the tool's largest distance from the polyline over every
    physics step [m]), its bound under a held input ``held_deviation_bound`` [m], the ``waypoints`` [m] and the
    controller's ``replans``."""
    return {"t_line": trace.plan.duration, "max_path_deviation": trace.max_deviation,
            "held_deviation_bound": trace.held_bound, "waypoints": [list(w) for w in trace.plan.waypoints],
            "replans": trace.replans}


def table(result: RunResult, metrics=None) -> str:
    """A plain-text table: one row per axis and move, and a legend of the columns."""
    metrics = metrics or run_metrics(result)
    h = result.control_period
    head = (f"{'axis':<5} {'move':>4} {'t_start [s]':>11} {'target [m]':>10} {'planned [s]':>11} {'arrival [s]':>11} "
            f"{'arr-plan [ticks]':>16} {'final error [m]':>15} {'switches':>8}")
    lines = [f"scenario {result.scenario}  controller {result.controller}  control period {h * 1e3:g} ms", head]
    for name, mms in metrics.items():
        moves = {move.index: move for move in result.axes[name].moves}
        for mm in mms:
            t_star = "infeasible" if mm.analytic_time is None else f"{mm.analytic_time:.6f}"
            learned = moves[mm.index].learned or {}
            arr = ("blocked" if learned.get("load_blocked") else "never") if mm.arrival_time is None else \
                f"{mm.arrival_time:.6f}"
            late = "" if mm.arrival_time is None or mm.analytic_time is None else (
                f"{(mm.arrival_time - mm.analytic_time) / h:+.3f}")
            sw = f"{mm.switches}" + (f"+{mm.switches_after}" if mm.switches_after else "")
            lines.append(f"{name:<5} {mm.index:>4} {mm.t_start:>11.3f} {mm.target:>10.4f} {t_star:>11} {arr:>11} "
                         f"{late:>16} {mm.final_error[0]:>15.2e} {sw:>8}")
    lines.append(LEGEND)
    return "\n".join(lines)


#: The columns the table's header abbreviates; times are measured from the move's start.
LEGEND = (
    "planned: the planned arrival, T* from the state at t_start (T_sync in a synchronized run); arrival: the\n"
    "time from t_start after which the axis stays at the target (position and velocity within tolerance) to the\n"
    "move's end; final error: x1 - target at the move's end; switches: sign changes of u before arrival (+ after);\n"
    "arrival blocked: a load the bounds cannot move the axis against (learned.load_blocked in the summary)"
)
