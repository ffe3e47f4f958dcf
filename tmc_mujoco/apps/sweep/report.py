"""The sweep's printed summary: row counts, arrival - T* quantiles per axis, failures and the worst case."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .case import FAILED
from .scheduler import SweepResult


def _quantiles(x: np.ndarray) -> str:
    """Quantiles and mean of ``x`` [s] in ms."""
    q = np.quantile(x, [0.0, 0.5, 0.9, 0.99, 1.0]) * 1e3
    return (f"min {q[0]:+.3f}  p50 {q[1]:+.3f}  p90 {q[2]:+.3f}  p99 {q[3]:+.3f}  max {q[4]:+.3f}  "
            f"mean {x.mean() * 1e3:+.3f}")


def worst_row(rows: list[dict]) -> dict | None:
    """The row with the largest arrival - T* (ties: the lowest case)."""
    ok = [r for r in rows if r["arrival_minus_T_star"] is not None]
    return max(ok, key=lambda r: (r["arrival_minus_T_star"], -r["case"])) if ok else None


def summary_text(res: SweepResult, spec_arg: str, out: Path | None) -> str:
    """The printed summary: counts, arrival - T* per axis, the failures, the worst case and how to re-run it.

    Args:
        res: the sweep's result.
        spec_arg: the SPEC as the user named it (the re-run commands repeat it).
        out: the results file, or None.
    """
    spec, rows = res.spec, res.rows
    h = spec.base_data["control_period"]
    lines = [f"sweep {spec.name}: {spec.n_cases} cases x {len(spec.axes)} axes ({', '.join(spec.axis_names)}), "
             f"controller {spec.controller}, seed {spec.seed}; {res.executor}, {res.workers} workers, "
             f"{res.wall:.2f} s ({res.cases_per_s:.1f} cases/s)"]
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", *FAILED)}
    lines.append("rows: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    lines.append(f"arrival - T* [ms] (control period {h * 1e3:g} ms):")
    for name in spec.axis_names:
        x = np.array([r["arrival_minus_T_star"] for r in rows if r["axis"] == name
                      and r["arrival_minus_T_star"] is not None])
        lines.append(f"  {name:<4} n={x.size:<6} " + (_quantiles(x) if x.size else "no arrivals"))
    fails = [r for r in rows if r["status"] in FAILED]
    if fails:
        lines.append(f"failures ({len(fails)}):")
        for r in fails[:20]:
            what = r["error"] or (f"T* = {r['T_star']}" if r["status"] == "not_arrived" else "")
            lines.append(f"  case {r['case']} seed {r['case_seed']} axis {r['axis'] or '-'}: {r['status']} {what}")
        if len(fails) > 20:
            lines.append(f"  ... {len(fails) - 20} more in the results file")
    w = worst_row(rows)
    if w is not None:
        lines.append(f"worst case: case {w['case']} (seed {w['case_seed']}) axis {w['axis']}: arrival - T* = "
                     f"{w['arrival_minus_T_star'] * 1e3:+.3f} ms ({w['arrival_minus_T_star'] / h:+.2f} ticks), "
                     f"T* = {w['T_star']:.6f} s, x0 = ({w['x0']:.6g}, {w['v0']:.6g}), target {w['target']:.6g}")
        lines.append(f"reproduce: tmc-mujoco sweep {spec_arg} --case {w['case']} --rrd out/{spec.name}_case"
                     f"{w['case']}.rrd")
    if fails:
        f0 = fails[0]
        lines.append(f"reproduce first failure: tmc-mujoco sweep {spec_arg} --case {f0['case']}")
    if out is not None:
        lines.append(f"results: {out}")
    return "\n".join(lines)
