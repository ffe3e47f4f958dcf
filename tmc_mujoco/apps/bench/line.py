"""Line figures: ``plan_line`` against toppra on undamped axes, against the synchronized move on the damped gantry,
and its latency against one ``plan()``.

* toppra (optional, the ``bench`` extra): on random undamped 3-axis lines with asymmetric bounds, the same line
  (a spline through collinear, evenly spaced points, exactly the line) and the same acceleration bounds, TOPP-RA at
  N = 50, 200, 1000 grid points. Its discretization restricts the switch to a grid point, so its T can only be
  longer: ``ours <= theirs * (1 + 1e-9)`` on every case (the worst ``ours/theirs - 1`` is reported, <= 1e-9), with
  its T gap and solve time per N.
* the gantry (damped, z under gravity): per move the line time ``t_line`` and the synchronized ``T_sync`` side by
  side, with how far each leaves the straight line: planned (the synchronized plans sampled at 10^4 instants; the
  line's plan is on it by construction) and, in full mode, measured in MuJoCo (the line at every physics step, the
  synchronized move at every tick).
* latency: ``plan_line`` on random 3D gantry lines against one ``plan()`` of one gantry axis on random states,
  interleaved; goal <= 10x.
"""

from __future__ import annotations

import logging

import numpy as np

from ...core.axis import AxisModel
from ...core.line import plan_line
from ...core.sync import plan_synchronized
from .rows import Row
from .timing import Spread, clock, interleaved, ratio

__all__ = ["GANTRY_MOVES", "LINE_GOALS", "bench_gantry_lines", "bench_line_latency", "bench_toppra", "line_rows",
           "run_line_bench"]

LINE_GOALS = {"toppra": "<= 1e-9", "latency": "<= 10x"}
TOPPRA_GRIDS = (50, 200, 1000)
#: (start, goal) [m] of the gantry comparison: the README's move and the issue's two measured ones.
GANTRY_MOVES = (((0.05, 0.0, 0.02), (0.3, -0.2, 0.1)), ((0.0, 0.0, 0.0), (0.3, 0.2, 0.1)),
                ((0.0, 0.0, 0.0), (0.1, 0.4, -0.05)))


def toppra_available() -> bool:
    try:
        import toppra  # noqa: F401
    except ImportError:
        return False
    return True


def undamped_lines(n: int, rng) -> list[tuple[list[AxisModel], np.ndarray, np.ndarray]]:
    """``n`` random undamped 3-axis problems: asymmetric bounds, points within 1 m."""
    out = []
    for _ in range(n):
        axes = [AxisModel(0.0, float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.5, 5.0)),
                          -float(rng.uniform(0.5, 5.0))) for _ in range(3)]
        out.append((axes, rng.uniform(-1.0, 1.0, 3), rng.uniform(-1.0, 1.0, 3)))
    return out


def toppra_duration(axes, p0, p1, n_grid: int) -> tuple[float, float]:
    """toppra's T [s] on the line from ``p0`` to ``p1`` with the axes' acceleration bounds, and its solve time [s]
    (path, constraint, solve and parametrization)."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.ERROR)
    t0 = clock()
    ss = np.linspace(0.0, 1.0, 5)
    path = ta.SplineInterpolator(ss, p0 + ss[:, None] * (p1 - p0))
    alim = np.array([[ax.acc_neg, ax.acc_pos] for ax in axes])
    inst = algo.TOPPRA([constraint.JointAccelerationConstraint(alim)], path,
                       gridpoints=np.linspace(0.0, 1.0, n_grid + 1), parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0.0, 0.0)
    elapsed = clock() - t0
    return (float(traj.duration) if traj is not None else float("nan")), elapsed


def bench_toppra(n_cases: int, rng, grids=TOPPRA_GRIDS) -> dict | None:
    """Per grid size N: the worst ``ours/theirs - 1`` (<= 1e-9 required), the median T gap [s] and toppra's median
    solve time [ms]; and our median ``plan_line`` time [µs] on the same cases. None without toppra."""
    if not toppra_available():
        return None
    cases = undamped_lines(n_cases, rng)
    ours, ours_t = [], []
    for axes, p0, p1 in cases:
        t0 = clock()
        ours.append(plan_line(axes, p0, p1).duration)
        ours_t.append(clock() - t0)
    out = {"cases": n_cases, "ours_us": Spread.of(ours_t).scaled(1e6), "grids": {}}
    for n in grids:
        theirs, solve = zip(*(toppra_duration(axes, p0, p1, n) for axes, p0, p1 in cases), strict=True)
        rel = [o / t - 1.0 for o, t in zip(ours, theirs, strict=True)]
        out["grids"][n] = {"worst_rel": max(rel), "median_gap_s": float(np.median(np.subtract(theirs, ours))),
                           "solve_ms": Spread.of(solve).scaled(1e3)}
    return out


def _line_deviation(points: np.ndarray, p0, p1) -> float:
    d = np.subtract(p1, p0)
    d = d / np.linalg.norm(d)
    rel = points - np.asarray(p0)
    return float(np.linalg.norm(rel - (rel @ d)[:, None] * d, axis=1).max())


def bench_gantry_lines(models, moves=GANTRY_MOVES, mujoco: bool = True) -> list[dict]:
    """Per move: ``t_line``, ``t_sync`` [s], the synchronized plans' planned deviation from the line [m] and, with
    ``mujoco``, both measured in MuJoCo [m] (see the module docstring)."""
    out = []
    for p0, p1 in moves:
        line = plan_line(models, p0, p1)
        sync = plan_synchronized(models, [(x, 0.0) for x in p0], p1)
        t = np.linspace(0.0, sync.t_sync, 10_001)
        pts = np.stack([p.state_at(t)[:, 0] for p in sync.plans], axis=-1)
        row = {"start": p0, "goal": p1, "t_line": line.duration, "t_sync": sync.t_sync,
               "sync_planned_dev": _line_deviation(pts, p0, p1)}
        if mujoco:
            row |= _measured(p0, p1, sync.t_sync)
        out.append(row)
    return out


def _measured(p0, p1, t_sync: float) -> dict:
    from ...sim.run import run
    from ..gantry import MARGIN
    from ..line_move import line_scenario
    from ..move import move_scenario

    r = run(line_scenario((p0, p1)), margin=MARGIN)
    s = run(move_scenario(p0, p1, t_sync))
    pts = np.stack([s.axes[n].position for n in "xyz"], axis=-1)
    return {"line_measured_dev": r.path.max_deviation, "sync_measured_dev": _line_deviation(pts, p0, p1)}


def bench_line_latency(models, n_calls: int, rng, repeats: int) -> dict:
    """µs per ``plan_line`` (random 3D gantry lines) and per ``plan()`` (random states of the first axis), the
    same number of calls per round, interleaved; and their ratio."""
    pts = rng.uniform(-0.3, 0.3, (n_calls, 2, 3))
    axis = models[0]
    states = [(float(x), 0.0) for x in rng.uniform(-0.3, 0.3, n_calls)]

    def lines() -> float:
        t0 = clock()
        for p0, p1 in pts:
            plan_line(models, p0, p1)
        return (clock() - t0) / n_calls

    def plans() -> float:
        t0 = clock()
        for s in states:
            axis.plan(s)
        return (clock() - t0) / n_calls

    runs = interleaved({"line": lines, "plan": plans}, repeats)
    return {"line_us": Spread.of(runs["line"]).scaled(1e6), "plan_us": Spread.of(runs["plan"]).scaled(1e6),
            "ratio": ratio(runs["line"], runs["plan"])}


def line_rows(fig: dict) -> list[Row]:
    """The table rows of :func:`run_line_bench`'s figures."""
    rows = []
    tp = fig["toppra"]
    if tp is None:
        rows.append(Row("toppra reference (toppra not installed: pip install 'tmc_mujoco[bench]')", None, ""))
    else:
        for n, g in tp["grids"].items():
            rows.append(Row(f"plan_line vs toppra N={n}, undamped, {tp['cases']} lines: worst ours/theirs - 1",
                            g["worst_rel"], "", None, "", LINE_GOALS["toppra"]))
            rows.append(Row.timed(f"  toppra N={n} solve (median T gap {g['median_gap_s']:.2e} s)", g["solve_ms"],
                                  "ms"))
        rows.append(Row.timed("  plan_line on the same lines", tp["ours_us"], "µs"))
    for m in fig["gantry"]:
        where = f"{tuple(m['start'])} -> {tuple(m['goal'])}"
        rows.append(Row(f"gantry {where}: t_line vs T_sync", m["t_line"], "s", m["t_line"] / m["t_sync"], "T_sync"))
        measured = (f", measured line {m['line_measured_dev'] * 1e6:.1f} µm vs synchronized "
                    f"{m['sync_measured_dev'] * 1e3:.2f} mm") if "line_measured_dev" in m else ""
        rows.append(Row(f"  synchronized move off the line, planned{measured}", m["sync_planned_dev"], "m"))
    lat = fig["latency"]
    rows.append(Row.timed("plan_line (3D gantry line)", lat["line_us"], "µs", lat["ratio"], "one plan()",
                          LINE_GOALS["latency"]))
    return rows


def run_line_bench(models, quick: bool = False, seed: int = 0) -> tuple[dict, list[Row]]:
    """Every line figure on the gantry's identified ``models`` (x, y, z); ``(figures, rows)``. Quick mode: 5
    toppra cases, one gantry move without MuJoCo, 200 calls x 3 rounds."""
    rng = np.random.default_rng(seed)
    fig = {
        "toppra": bench_toppra(5 if quick else 30, rng),
        "gantry": bench_gantry_lines(models, GANTRY_MOVES[:1] if quick else GANTRY_MOVES, mujoco=not quick),
        "latency": bench_line_latency(models, 200 if quick else 2000, rng, 3 if quick else 7),
    }
    return fig, line_rows(fig)
