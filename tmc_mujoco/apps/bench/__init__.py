"""The benchmark: one run, one table, every figure a median over repeats with its spread, next to what it is
compared with.

Rows (each with its ratio and, where the project has one, its goal; ratios are medians over medians measured in
the same run, their spread that of the per-round ratios):

* ``plan()`` median latency of one scalar call, over >= 10^4 random feasible states of the paper axis (timed in
  batches of 100 calls; median and spread over the batches) [µs]; goal <= 4 µs. The three gantry axes without
  friction and caps, with their dry friction (goal: <= 1.3x the plain axes, timed interleaved on the same states),
  and with friction and caps as further rows; ``plan_synchronized()`` on those three axes (friction and caps)
  against their own three ``plan()`` calls, interleaved (what stretching the two faster axes costs).
* vectorized ``min_time`` on 10^6 random feasible states of the paper axis: states/s, and its time over
  ``np.log1p`` on an array of the same size, interleaved; goal <= 60x. The gantry z axis (asymmetric bounds, a < 0)
  as a second row, goal <= 200x.
* every controller in :data:`tmc_mujoco.control.CONTROLLERS`: µs per ``__call__`` along the optimal trajectory of
  the paper's move (x0 = (-3, 5) -> 2), sampled at the 1 ms ticks, median of repeats; ratio to the exact controller.
* the closed-loop gantry demo (``sim.run``, exact controller) in each mode against the same model stepped the same
  number of times with constant controls and no callback, in interleaved rounds: goal <= 1.8x in callback mode and
  <= 1.25x in batched mode. Breakdown rows, per physics step: the bare step, the step with a no-op Python
  ``mjcb_control`` (MuJoCo calls it at all four RK4 stages: the floor of the callback mode), the controllers
  computed in a Python loop with the ctrl set from the loop (no callback), and ``prepare`` (MJCF compile +
  identification). See :mod:`.simulation`.
* optional, with ruckig: its second-order ``calculate()`` against ``plan()`` on random undamped axes (1 DoF) and
  against ``plan_synchronized()`` (3 DoFs, time-synchronized): the worst relative duration difference (must be
  <= 1e-12 off the switching curve) and our latency over theirs (goals <= 3x for ``plan()``, <= 10x for
  ``plan_synchronized()``). See :mod:`.peers`.
* optional, with casadi: a free-final-time OCP (time-scaled, RK4 multiple shooting, N = 200, IPOPT) on >= 20 random
  feasible cases: its T against ours (``ours <= theirs + 1e-6``; the worst gap ``min(theirs - ours)`` is reported)
  and the speed ratio (their total solve time over our total ``plan()`` time).
* sweep scaling (full mode only): the same 32-case gantry sweep on warm process pools of 2 workers vs 1, the best of
  3 alternating runs each (goal >= 1.8x).

Full mode repeats every timing at least 7 times; quick mode shrinks every size (10^5 states, 10^3 plan calls,
3 OCP cases, 3 repeats, no scaling) to run in seconds. :func:`bench` prints the table and writes the figures
(schema in :func:`run_bench`) to a JSON file atomically; the file is opened before the benchmark runs, so a path
that cannot be written fails at once, not after minutes of benchmarking. The command line is
:mod:`tmc_mujoco.cli.bench`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math

import numpy as np

from .line import run_line_bench
from .peers import bench_casadi, bench_ruckig
from .planning import (
    PAPER_AXIS,
    axes_of,
    bench_controllers,
    bench_min_time,
    bench_plan,
    bench_plan_pair,
    bench_sync_limited,
    gantry,
)
from .rows import Row, finite_json, machine, table
from .simulation import bench_scaling, bench_sim
from .timing import Spread

__all__ = ["PAPER_AXIS", "Row", "Spread", "bench", "machine", "run_bench", "table"]

#: Goals of the rows that have one (issue "Performance you can trust").
GOALS = {"plan": "<= 4µs", "min_time": "<= 60x", "min_time_asym": "<= 200x", "callback": "<= 1.8x",
         "batched": "<= 1.25x", "ruckig_agree": "<= 1e-12", "casadi": ">= -1e-6", "scaling": ">= 1.8x",
         # issue "Performance, second step"
         "ruckig_1dof": "<= 3x", "ruckig_3dof": "<= 10x", "friction": "<= 1.3x"}


def run_bench(quick: bool = False, seed: int = 0, casadi: bool = True, scaling: bool | None = None,
              log=None) -> tuple[dict, list[Row]]:
    """Run every benchmark; ``(figures, rows)``.

    ``figures`` (JSON-ready after :func:`~.rows.finite_json`; a spread is ``{median, min, max, n}``):
    ``plan_latency_us`` (paper axis, median, float), ``plan_latency``, ``plan_latency_gantry`` (its dry friction,
    no caps), ``plan_latency_gantry_plain`` (neither) and ``plan_latency_gantry_capped`` (friction and caps)
    (spreads); ``plan_friction_ratio`` and ``plan_friction_capped_ratio`` (the last two over the plain one, timed
    interleaved on the same states; spreads); ``plan_vs_ruckig_ratio`` and ``sync_vs_ruckig_ratio`` (the Ruckig
    ratios, spreads, or None); ``sync_limited`` ({sync_us, own_plans_us, ratio} spreads: ``plan_synchronized()``
    on the gantry's axes with friction and caps and their own three plans); ``goals`` ({row: {goal, met}} for
    every row with a goal);
    ``min_time_states_per_s``, ``min_time_vs_log1p`` (medians) and ``min_time`` ({paper, gantry_z (without its
    friction), gantry_z_friction}:
    {states_per_s, vs_log1p} spreads);
    ``controller_us`` ({name: median µs}) and ``controller`` ({name: spread}); ``sim_overhead_ratio`` (batched
    mode over bare stepping) and ``callback_overhead_ratio`` (callback mode), spreads; ``callback_floor_ratio``
    (no-op Python callback over bare, spread); ``sim_overhead_by_mode`` ({mode: median ratio});
    ``sim_per_step_us`` ({name: spread}); ``ruckig`` (see :func:`~.peers.bench_ruckig`, or None);
    ``casadi`` ({cases, worst_gap, speed_ratio, ...} or None); ``line`` (see :func:`~.line.run_line_bench`);
    ``sweep_scaling_2v1`` (or None); ``repeats``,
    ``machine``, ``quick``.
    """
    log = log or (lambda _msg: None)
    rng = np.random.default_rng(seed)
    n_plan = 1_000 if quick else 20_000
    n_states = 100_000 if quick else 1_000_000
    repeats = 3 if quick else 7
    scaling = (not quick) if scaling is None else scaling
    mach = machine()  # the load average before the benchmark adds its own
    rows: list[Row] = []
    _, _, ids = gantry()

    log("plan() latency")
    axes = axes_of(ids)
    plain = [(label, dataclasses.replace(m, coulomb=0.0, v_max=math.inf), ps, vs) for label, m, ps, vs in axes[1:]]
    frictional = [(label, dataclasses.replace(m, v_max=math.inf), ps, vs) for label, m, ps, vs in axes[1:]]
    capped = [(label, dataclasses.replace(m, v_max=cap), ps, vs)
              for (label, m, ps, vs), cap in zip(axes[1:], (0.25, 0.3, 0.4), strict=True)]
    plan = bench_plan(axes[:1], n_plan, rng)
    # with and without friction on the same states, interleaved (the friction goal is their ratio)
    plan_plain, plan_gantry, friction_ratio = bench_plan_pair(plain, frictional, n_plan, rng, repeats)
    _, plan_capped, capped_ratio = bench_plan_pair(plain, capped, n_plan, rng, repeats)
    rows.append(Row.timed(f"plan() latency, paper axis, {n_plan} calls in batches of 100", plan, "µs",
                          plan.median / 4.0, "goal 4 µs", GOALS["plan"]))
    rows.append(Row.timed(f"plan() latency, gantry axes without friction, {n_plan} calls", plan_plain, "µs",
                          plan_plain.median / plan.median, "paper axis"))
    rows.append(Row.timed(f"plan() latency, gantry axes with dry friction, {n_plan} calls", plan_gantry, "µs",
                          friction_ratio, "without friction, interleaved", GOALS["friction"]))
    rows.append(Row.timed(f"plan() latency, gantry axes, friction and caps 0.25/0.3/0.4 m/s, {n_plan} calls",
                          plan_capped, "µs", capped_ratio, "without friction, interleaved"))
    n_sync = 30 if quick else 200
    sync_limited = bench_sync_limited(capped, n_sync, rng, repeats)
    rows.append(Row.timed(f"plan_synchronized(), gantry axes with friction and caps, {n_sync} cases",
                          sync_limited[0], "µs", sync_limited[2], "their 3 plan() calls, interleaved"))

    log("min_time")
    # the asymmetric row is the closed form's (the gantry's z without its friction); with the friction it is the
    # piecewise plan of core.limits_array
    z_plain = dataclasses.replace(ids["z"].model, coulomb=0.0)
    mt = {"paper": bench_min_time(PAPER_AXIS, n_states, rng, repeats, 5.0, 6.0),
          "gantry_z": bench_min_time(z_plain, n_states, rng, repeats, 0.5, 1.0),
          "gantry_z_friction": bench_min_time(ids["z"].model, n_states, rng, repeats, 0.5, 1.0)}
    rows.append(Row.timed(f"min_time, paper axis, {n_states:.0e} states", mt["paper"][0], "states/s",
                          mt["paper"][1], "np.log1p", GOALS["min_time"]))
    rows.append(Row.timed(f"min_time, gantry z (asymmetric), {n_states:.0e} states", mt["gantry_z"][0], "states/s",
                          mt["gantry_z"][1], "np.log1p", GOALS["min_time_asym"]))
    rows.append(Row.timed(f"min_time, gantry z with dry friction, {n_states:.0e} states",
                          mt["gantry_z_friction"][0], "states/s", mt["gantry_z_friction"][1], "np.log1p"))

    log("controllers")
    ctl = bench_controllers(repeats)
    rows += _controller_rows(ctl)

    log("simulation overhead")
    sim = bench_sim(repeats)
    rows += _sim_rows(sim)

    log("ruckig")
    rk = bench_ruckig(30 if quick else 300, rng, repeats)
    rows += _ruckig_rows(rk)

    cas = None
    if casadi:
        log("casadi OCP")
        cas = bench_casadi(3 if quick else 20, rng)
        rows += _casadi_rows(cas)

    log("straight lines")
    line, line_table = run_line_bench([ids[n].model for n in ("x", "y", "z")], quick, seed)
    rows += line_table

    sc = None
    if scaling:
        log("sweep scaling")
        sc = bench_scaling()
        rows.append(Row(f"sweep, {sc['cases']} gantry cases, 2 workers vs 1 (load avg before "
                        f"{sc['loadavg_1min_before']:.2f})", sc["cases_per_s_2"], "cases/s",
                        sc["ratio"], "1 worker", GOALS["scaling"]))

    figures = _figures(plan, (plan_plain, plan_gantry, plan_capped), mt, ctl, sim, rk, cas, line, sc, repeats, quick,
                       mach)
    figures["plan_friction_ratio"] = friction_ratio
    figures["plan_friction_capped_ratio"] = capped_ratio
    figures["sync_limited"] = {"sync_us": sync_limited[0], "own_plans_us": sync_limited[1],
                               "ratio": sync_limited[2]}
    figures["goals"] = {r.figure: {"goal": r.goal, "met": r.met() == "yes"} for r in rows if r.met()}
    return figures, rows


def _figures(plan, gantry_plans, mt, ctl, sim, rk, cas, line, sc, repeats, quick, mach) -> dict:
    """The JSON figures of :func:`run_bench` from what each benchmark returned."""
    ratios, modes = sim["ratios"], sim["modes"]
    plan_plain, plan_gantry, plan_capped = gantry_plans
    return {
        "plan_latency_us": plan.median,
        "plan_latency": plan,
        "plan_latency_gantry": plan_gantry,
        "plan_latency_gantry_plain": plan_plain,
        "plan_latency_gantry_capped": plan_capped,
        "min_time_states_per_s": mt["paper"][0].median,
        "min_time_vs_log1p": mt["paper"][1].median,
        "min_time_gantry_z_states_per_s": mt["gantry_z"][0].median,
        "min_time": {k: {"states_per_s": v[0], "vs_log1p": v[1]} for k, v in mt.items()},
        "controller_us": {k: v.median for k, v in ctl.items() if isinstance(v, Spread)},
        "controller": {k: v for k, v in ctl.items() if isinstance(v, Spread)},
        "sim_overhead_ratio": ratios[modes["batched"]],
        "callback_overhead_ratio": ratios[modes["callback"]],
        "callback_floor_ratio": ratios["mj_step + no-op Python mjcb_control"],
        "sim_overhead_by_mode": {mode: ratios[name].median for mode, name in modes.items()},
        "sim_per_step_us": sim["per_step_us"],
        "ruckig": rk,
        "plan_vs_ruckig_ratio": None if rk is None else rk["ratio_1dof"],
        "sync_vs_ruckig_ratio": None if rk is None else rk["ratio_3dof"],
        "casadi": cas,
        "line": line,
        "sweep_scaling_2v1": None if sc is None else sc["ratio"],
        "sweep_scaling": sc,
        "repeats": repeats,
        "quick": quick,
        "machine": mach,
    }


def _controller_rows(ctl: dict[str, Spread | str]) -> list[Row]:
    ref = ctl.get("exact") if isinstance(ctl.get("exact"), Spread) else None
    rows = []
    for name, us in ctl.items():
        if isinstance(us, str):
            rows.append(Row(f"controller {name} per tick (failed: {us})", None, "µs"))
        else:
            rows.append(Row.timed(f"controller {name} per tick", us, "µs", us.median / ref.median if ref else None,
                                  "exact"))
    return rows


def _sim_rows(sim: dict) -> list[Row]:
    rows = []
    for mode, name in sim["modes"].items():
        rows.append(Row.timed(f"gantry demo sim.run (mode {mode}), {sim['steps']} steps", sim["seconds"][name], "s",
                              sim["ratios"][name], "bare mj_step loop", GOALS.get(mode, "")))
    for what, us in sim["per_step_us"].items():
        if what not in sim["modes"].values():
            rows.append(Row.timed(f"  per step: {what}", us, "µs", sim["ratios"][what], "bare mj_step"))
    return rows


def _ruckig_rows(rk: dict | None) -> list[Row]:
    if rk is None:
        return [Row("Ruckig reference (ruckig not installed: pip install 'tmc_mujoco[bench]')", None, "")]
    n1, n3 = rk["cases"], rk["triples"]
    return [
        Row(f"Ruckig 1-DoF vs plan(), undamped, {n1} cases: worst relative T difference", rk["worst_rel_1dof"], "",
            None, "", GOALS["ruckig_agree"]),
        Row(f"Ruckig 3-DoF time-synchronized vs plan_synchronized(), {n3} cases: worst relative T difference",
            rk["worst_rel_3dof"], "", None, "", GOALS["ruckig_agree"]),
        Row.timed("Ruckig 1-DoF calculate()", rk["ruckig_1dof_us"], "µs"),
        Row.timed("plan() on the same cases", rk["plan_us"], "µs", rk["ratio_1dof"], "Ruckig 1-DoF",
                  GOALS["ruckig_1dof"]),
        Row.timed("Ruckig 3-DoF calculate()", rk["ruckig_3dof_us"], "µs"),
        Row.timed("plan_synchronized() on the same cases", rk["sync_us"], "µs", rk["ratio_3dof"], "Ruckig 3-DoF",
                  GOALS["ruckig_3dof"]),
    ]


def _casadi_rows(cas: dict | None) -> list[Row]:
    if cas is None:
        return [Row("CasADi OCP (casadi not installed)", None, "")]
    if not cas["cases"]:
        return [Row(f"CasADi OCP: all {cas['failed']} cases failed to converge", None, "")]
    return [Row(f"CasADi OCP N=200 RK4, worst T gap (theirs - ours), {cas['cases']} cases", cas["worst_gap"], "s",
                None, f"{cas['failed']} failed", GOALS["casadi"]),
            Row("CasADi OCP solve vs plan()", cas["their_solve_ms"], "ms", cas["speed_ratio"], "plan()")]


def bench(json_path=None, *, quick: bool = False, seed: int = 0, casadi: bool = True, scaling: bool | None = None,
          log=None) -> None:
    """Run the benchmark, print the table and, with ``json_path``, write the figures there.

    Args:
        json_path: JSON output path (str or Path), or None; opened (as a temporary file beside it) before the
            benchmark starts and renamed into place only when the figures are in.
        quick, seed, casadi, scaling, log: as for :func:`run_bench`.

    Raises:
        OSError: ``json_path`` cannot be written (before any timing).
        InvalidParameter: ``seed`` is not an integer >= 0.
    """
    from ...atomic import atomic_path, json_text
    from ...errors import InvalidParameter

    # numpy's default_rng refuses negative seeds, and only after the output is opened; say so first.
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidParameter(f"seed must be an integer >= 0, got {seed!r}")
    with contextlib.ExitStack() as stack:
        # A path that cannot be written fails now, not after minutes of timing.
        tmp = stack.enter_context(atomic_path(json_path)) if json_path else None
        figures, rows = run_bench(quick=quick, seed=seed, casadi=casadi, scaling=scaling, log=log)
        print(table(rows, figures["machine"]))
        if tmp is not None:
            tmp.write_text(json_text(finite_json(figures)))
    if json_path:
        print(f"json       {json_path}")
