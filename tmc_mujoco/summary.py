"""The JSON summary of a run and its printed table."""

from __future__ import annotations

from .metrics import run_metrics
from .result import RunResult


def _f(x):
    return None if x is None else float(x)


def summary(result: RunResult, metrics=None) -> dict:
    """The ``simulate`` summary schema (see the README)."""
    metrics = metrics or run_metrics(result)
    axes = {}
    for name, ax in result.axes.items():
        moves = []
        for mm in metrics[name]:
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
            })
        axes[name] = {"joint": ax.joint, "a": ax.model.a, "b": ax.model.b, "u_min": ax.model.u_min,
                      "u_max": ax.model.u_max, "u_hold": ax.u_hold, "moves": moves}
    return {"scenario": result.scenario, "model": result.model_path, "controller": result.controller,
            "timestep": result.timestep, "control_period": result.control_period, "duration": result.duration,
            "axes": axes}


def table(result: RunResult, metrics=None) -> str:
    """A plain-text table: one row per axis and move."""
    metrics = metrics or run_metrics(result)
    h = result.control_period
    head = (f"{'axis':<5} {'move':>4} {'t_start':>8} {'target':>9} {'T* [s]':>10} {'arrival':>10} "
            f"{'arr-T* [ticks]':>14} {'final error [m]':>15} {'switches':>8}")
    lines = [f"scenario {result.scenario}  controller {result.controller}  control period {h * 1e3:g} ms", head]
    for name, mms in metrics.items():
        for mm in mms:
            t_star = "infeasible" if mm.analytic_time is None else f"{mm.analytic_time:.6f}"
            arr = "never" if mm.arrival_time is None else f"{mm.arrival_time:.6f}"
            late = "" if mm.arrival_time is None or mm.analytic_time is None else (
                f"{(mm.arrival_time - mm.analytic_time) / h:+.3f}")
            sw = f"{mm.switches}" + (f"+{mm.switches_after}" if mm.switches_after else "")
            lines.append(f"{name:<5} {mm.index:>4} {mm.t_start:>8.3f} {mm.target:>9.4f} {t_star:>10} {arr:>10} "
                         f"{late:>14} {mm.final_error[0]:>15.2e} {sw:>8}")
    return "\n".join(lines)
