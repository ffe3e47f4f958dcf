"""The benchmark: one run, one table, every figure next to what it is compared with.

Rows (each with its ratio and, where the project has one, its goal):

* ``plan()`` median latency of one scalar call, over >= 10^4 random feasible states of the paper axis and the three
  gantry axes (timed in batches of 100 calls, median of the batches) [µs]; goal <= 20 µs.
* vectorized ``min_time`` on 10^6 random feasible states of the paper axis: states/s, and its time over
  ``np.log1p`` on an array of the same size; goal <= 30x. The gantry z axis (asymmetric bounds, a < 0) as a second
  row.
* every controller in :data:`tmc_mujoco.control.CONTROLLERS` (``lut`` too, once it exists): µs per ``__call__``
  along the optimal trajectory of the paper's move (x0 = (-3, 5) -> 2), sampled at the 1 ms ticks, median of
  repeats; ratio to the exact controller.
* the closed-loop gantry demo (``sim.run``, exact controller) against the same model stepped the same number of
  times with constant controls and no callback, in the same process: the wall-time ratio (goal <= 1.2x). Every
  mode of :data:`tmc_mujoco.sim.run.MODES` is timed and ``sim_overhead_ratio`` is the fastest. Breakdown rows show where
  the time goes, per physics step: the bare step, the step with a no-op Python ``mjcb_control`` (MuJoCo calls it at
  all four RK4 stages), the controllers computed in a Python loop with the ctrl set from the loop (no callback), and
  ``prepare`` (MJCF compile + identification).
* optional, with casadi: a free-final-time OCP (time-scaled, RK4 multiple shooting, N = 200, IPOPT) on >= 20 random
  feasible cases: its T against ours (``ours <= theirs + 1e-6``; the worst gap ``min(theirs - ours)`` is reported)
  and the speed ratio (their total solve time over our total ``plan()`` time).
* sweep scaling (full mode only): the same 32-case gantry sweep on warm process pools of 2 workers vs 1, the best of
  3 alternating runs each (goal >= 1.8x).

Quick mode shrinks every size (10^5 states, 10^3 plan calls, 3 OCP cases, one repeat, no scaling) to run in
seconds. :func:`bench` prints the table and writes the figures (schema in :func:`run_bench`) to a JSON file
atomically; the file is opened before the benchmark runs, so a path that cannot be written fails at once, not after
minutes of benchmarking. The command line is :mod:`tmc_mujoco.cli.bench`.
"""

from __future__ import annotations

import contextlib
import math
import os
import platform
import statistics
import time
from dataclasses import dataclass

import numpy as np

from ..core.axis import AxisModel

PAPER_AXIS = AxisModel(1.0, 2.0, 3.0)


@dataclass
class Row:
    figure: str
    value: float | None
    unit: str
    ratio: float | None = None
    versus: str = ""
    goal: str = ""

    def met(self) -> str:
        if not self.goal or self.value is None:
            return ""
        op, target = self.goal.split()
        target = float(target.rstrip("xµs"))
        x = self.ratio if self.goal.endswith("x") else self.value
        ok = x <= target if op == "<=" else x >= target
        return "yes" if ok else "NO"


def machine() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    from ..sim.stepping import mujoco_version

    return {"cpu": cpu, "nproc": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "mujoco": mujoco_version(), "platform": platform.platform()}


def _gantry():
    from .. import scenario as scen
    from ..sim.run import prepare

    s = scen.load(scen.resolve("gantry"))
    m, ids = prepare(s)
    return s, m, ids


def _random_states(axis: AxisModel, n: int, rng, pos_scale: float, vel_scale: float):
    lo, hi = axis.velocity_bounds
    v_lo, v_hi = max(-vel_scale, 0.9 * lo), min(vel_scale, 0.9 * hi)
    return rng.uniform(-pos_scale, pos_scale, n), rng.uniform(v_lo, v_hi, n)


def _axes(ids):
    """(label, model, position scale [m], velocity scale [m/s]) of the benchmark axes."""
    out = [("paper", PAPER_AXIS, 5.0, 6.0)]
    for name, ident in ids.items():
        out.append((f"gantry {name}", ident.model, 0.5, 1.0))
    return out


# --- plan() and min_time -------------------------------------------------------------------------------------------
def bench_plan(axes, n_calls: int, rng, batch: int = 100) -> float:
    """Median µs per scalar ``plan()`` call, over ``n_calls`` calls spread over ``axes``."""
    per_axis = max(batch, n_calls // len(axes))
    per_call = []
    for _, axis, ps, vs in axes:
        x1, x2 = _random_states(axis, per_axis, rng, ps, vs)
        states = list(zip(x1.tolist(), x2.tolist(), strict=True))
        for s in states[:batch]:  # warm-up
            axis.plan(s)
        plan = axis.plan
        for i in range(0, per_axis - batch + 1, batch):
            chunk = states[i:i + batch]
            t0 = time.perf_counter()
            for s in chunk:
                plan(s)
            per_call.append((time.perf_counter() - t0) / len(chunk))
    return statistics.median(per_call) * 1e6


def bench_min_time(axis: AxisModel, n: int, rng, repeats: int, pos_scale: float, vel_scale: float):
    """(states/s of ``min_time``, seconds of ``min_time``, seconds of ``np.log1p``) on ``n`` states."""
    x1, x2 = _random_states(axis, n, rng, pos_scale, vel_scale)
    y = rng.uniform(0.0, 10.0, n)
    t_mt, t_log = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        axis.min_time(x1, x2)
        t_mt.append(time.perf_counter() - t0)
    for _ in range(max(5, repeats)):
        t0 = time.perf_counter()
        np.log1p(y)
        t_log.append(time.perf_counter() - t0)
    t_mt, t_log = statistics.median(t_mt), statistics.median(t_log)
    return n / t_mt, t_mt, t_log


# --- controllers ----------------------------------------------------------------------------------------------------
def bench_controllers(repeats: int, period: float = 1e-3) -> dict[str, float | str]:
    """µs per controller call along the paper move's optimal trajectory; a string where a controller fails."""
    from ..control import CONTROLLERS, make_controller

    x0, target = (-3.0, 5.0), 2.0
    plan = PAPER_AXIS.plan(x0, target)
    states = [tuple(map(float, s)) for s in plan.state_at(np.arange(0.0, plan.duration, period))]
    out: dict[str, float | str] = {}
    for name in CONTROLLERS:
        try:
            ctl = make_controller(name, PAPER_AXIS, period)
        except Exception as exc:  # noqa: BLE001 - a controller that cannot be built is reported, not fatal
            out[name] = f"{type(exc).__name__}: {exc}"
            continue
        times = []
        for _ in range(repeats + 1):  # the first pass warms caches (and builds any lazily built table)
            ctl.set_target(target)
            t0 = time.perf_counter()
            for x1, x2 in states:
                ctl(x1, x2)
            times.append((time.perf_counter() - t0) / len(states))
        out[name] = statistics.median(times[1:]) * 1e6
    return out


# --- simulation overhead --------------------------------------------------------------------------------------------
def bench_sim(repeats: int) -> dict:
    """Wall time of the gantry demo per mode vs a plain constant-control ``mj_step`` loop, plus a breakdown."""
    from ..control import make_controller
    from ..sim import run as sim
    from ..sim import stepping

    scenario, m, ids = _gantry()
    n_ticks = max(1, round(scenario.duration / scenario.control_period))
    n_sub = round(scenario.control_period / m.opt.timestep)
    n_steps = n_ticks * n_sub

    def bare(callback=None):
        return stepping.time_bare_steps(m, ids, n_steps, callback)

    def loop_control():
        """The controllers at every tick, ctrl set from the Python loop (no callback), no logging."""
        controllers = []
        for name, ident in ids.items():
            ctl = make_controller("exact", ident.model, scenario.control_period)
            ctl.set_target(scenario.axes[name].reference[0][1])
            controllers.append(ctl)
        return stepping.time_loop_control(m, ids, controllers, n_ticks, n_sub)

    def timed(fn):
        fn()  # warm-up
        return statistics.median(fn() for _ in range(repeats))

    t_bare = timed(bare)
    modes = {}
    for mode in sim.MODES:

        def one(mode=mode):
            t0 = time.perf_counter()
            sim.run(scenario, mode=mode)
            return time.perf_counter() - t0

        modes[mode] = timed(one)

    def prep():
        t0 = time.perf_counter()
        sim.prepare(scenario)
        return time.perf_counter() - t0

    per_step = {
        "bare mj_step": t_bare / n_steps * 1e6,
        "mj_step + no-op Python mjcb_control": timed(lambda: bare(lambda _m, _d: None)) / n_steps * 1e6,
        "mj_step + exact controllers from the loop": timed(loop_control) / n_steps * 1e6,
        "prepare (compile + identify), per step of the run": timed(prep) / n_steps * 1e6,
    }
    for name, t in modes.items():
        per_step[f"sim.run mode {name}"] = t / n_steps * 1e6
    return {"steps": n_steps, "bare_s": t_bare, "modes_s": modes, "per_step_us": per_step,
            "ratios": {k: v / t_bare for k, v in modes.items()}}


# --- CasADi free-final-time OCP -------------------------------------------------------------------------------------
def _ocp_solver(n: int):
    import casadi as ca

    x = ca.SX.sym("x", 2)
    acc = ca.SX.sym("acc")
    a = ca.SX.sym("a")
    f = ca.Function("f", [x, acc, a], [ca.vertcat(x[1], a * x[1] + acc)])
    X = ca.SX.sym("X", 2, n + 1)
    U = ca.SX.sym("U", n)
    T = ca.SX.sym("T")
    P = ca.SX.sym("P", 3)  # a, x0[0] - target, x0[1]
    h = T / n
    g = [X[:, 0] - P[1:3]]
    for k in range(n):
        xk, uk = X[:, k], U[k]
        k1 = f(xk, uk, P[0])
        k2 = f(xk + h / 2 * k1, uk, P[0])
        k3 = f(xk + h / 2 * k2, uk, P[0])
        k4 = f(xk + h * k3, uk, P[0])
        g.append(X[:, k + 1] - (xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
    g.append(X[:, n])
    nlp = {"x": ca.vertcat(ca.vec(X), U, T), "f": T, "g": ca.vertcat(*g), "p": P}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
            "ipopt.max_iter": 3000}
    return ca.nlpsol("ocp", "ipopt", nlp, opts), int(nlp["g"].shape[0])


def _hermite_guess(axis: AxisModel, x1: float, x2: float, t: float, n: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n + 1)
    pos = (2 * s**3 - 3 * s**2 + 1) * x1 + (s**3 - 2 * s**2 + s) * t * x2
    vel = ((6 * s**2 - 6 * s) * x1 + (3 * s**2 - 4 * s + 1) * t * x2) / t
    acc = ((12 * s - 6) * x1 + (6 * s - 4) * t * x2) / t**2
    u = np.clip(acc[:-1] - axis.a * vel[:-1], axis.acc_neg, axis.acc_pos)
    return np.concatenate([np.vstack([pos, vel]).ravel(order="F"), u, [t]])


def bench_casadi(n_cases: int, rng, n: int = 200, tol: float = 1e-6) -> dict | None:
    """Free-final-time OCP vs ``plan()`` on random feasible cases; None without casadi."""
    try:
        import casadi  # noqa: F401
    except ImportError:
        return None
    _, _, ids = _gantry()
    axes = _axes(ids)
    solver, n_g = _ocp_solver(n)
    gaps, t_theirs, t_ours, failed = [], 0.0, 0.0, 0
    for i in range(n_cases):
        _, axis, ps, vs = axes[i % len(axes)]
        x1, x2 = _random_states(axis, 1, rng, ps, vs)
        x1, x2 = float(x1[0]), float(min(max(x2[0], 0.75 * axis.velocity_bounds[0]), 0.75 * axis.velocity_bounds[1]))
        reps = 200
        t0 = time.perf_counter()
        for _ in range(reps):
            ours = axis.plan((x1, x2)).duration
        t_ours += (time.perf_counter() - t0) / reps
        # A generic initial guess, not our answer: a double-integrator time estimate and the cubic Hermite path
        # between the boundary states over that time (consistent positions, velocities and clipped inputs).
        acc = min(axis.acc_pos, -axis.acc_neg)
        t_est = abs(x2) / acc + 2.0 * math.sqrt((abs(x1) + x2 * x2 / (2.0 * acc)) / acc)
        lbx = np.concatenate([np.full(2 * (n + 1), -np.inf), np.full(n, axis.acc_neg), [1e-3]])
        ubx = np.concatenate([np.full(2 * (n + 1), np.inf), np.full(n, axis.acc_pos), [1e3]])
        t0 = time.perf_counter()
        for attempt in range(3):  # a larger time guess if IPOPT reports (local) infeasibility
            w0 = _hermite_guess(axis, x1, x2, 1.5 * t_est * 2.0**attempt, n)
            sol = solver(x0=w0, p=[axis.a, x1, x2], lbx=lbx, ubx=ubx, lbg=np.zeros(n_g), ubg=np.zeros(n_g))
            if solver.stats()["success"]:
                break
        t_theirs += time.perf_counter() - t0
        if not solver.stats()["success"]:
            failed += 1
            continue
        gaps.append(float(sol["x"][-1]) - ours)
    if not gaps:
        return {"cases": 0, "failed": failed, "worst_gap": None, "mean_gap": None, "speed_ratio": None}
    return {"cases": len(gaps), "failed": failed, "worst_gap": min(gaps), "mean_gap": float(np.mean(gaps)),
            "max_gap": max(gaps), "ours_le_theirs": bool(min(gaps) >= -tol), "speed_ratio": t_theirs / t_ours,
            "their_solve_ms": t_theirs / n_cases * 1e3, "our_plan_us": t_ours / n_cases * 1e6}


# --- sweep scaling --------------------------------------------------------------------------------------------------
SCALING_SPEC = {
    "base": "gantry", "n_cases": 32, "seed": 7, "duration": 2.0,
    "axes": {"x": {"position": [-0.45, 0.45], "velocity": [-0.3, 0.3], "target": [-0.45, 0.45]},
             "y": {"position": [-0.35, 0.35], "velocity": [-0.3, 0.3], "target": [-0.35, 0.35]},
             "z": {"position": [-0.25, 0.25], "velocity": [-0.2, 0.2], "target": [-0.25, 0.25]}},
    "mismatch": {"a": [0.9, 1.1], "b": [0.97, 1.03]},
}


def bench_scaling() -> dict:
    from .sweep import scaling, spec_from_dict

    spec = spec_from_dict(SCALING_SPEC, source="<bench scaling spec>", name="bench-scaling")
    load = os.getloadavg()[0]  # other processes on the machine make 2 workers share fewer than 2 cores
    rate = scaling(spec, workers=(1, 2), trials=3)
    return {"cases": spec.n_cases, "cases_per_s_1": rate[1], "cases_per_s_2": rate[2], "ratio": rate[2] / rate[1],
            "loadavg_1min_before": load}


# --- the run --------------------------------------------------------------------------------------------------------
def run_bench(quick: bool = False, seed: int = 0, casadi: bool = True, scaling: bool | None = None,
              log=None) -> tuple[dict, list[Row]]:
    """Run every benchmark; ``(figures, rows)``.

    ``figures`` has at least ``plan_latency_us``, ``min_time_states_per_s``, ``min_time_vs_log1p``,
    ``controller_us`` ({name: µs}), ``sim_overhead_ratio``, ``casadi`` ({cases, worst_gap, speed_ratio, ...} or
    None), ``sweep_scaling_2v1`` (or None), and ``machine``, ``quick``, ``details``.
    """
    log = log or (lambda _msg: None)
    rng = np.random.default_rng(seed)
    n_plan = 1_000 if quick else 20_000
    n_states = 100_000 if quick else 1_000_000
    repeats = 1 if quick else 5
    scaling = (not quick) if scaling is None else scaling
    rows: list[Row] = []
    _, _, ids = _gantry()
    axes = _axes(ids)

    log("plan() latency")
    plan_us = bench_plan(axes, n_plan, rng)
    rows.append(Row(f"plan() median latency, {n_plan} calls", plan_us, "µs", plan_us / 20.0, "goal 20 µs",
                    "<= 20µs"))

    log("min_time")
    rate, t_mt, t_log = bench_min_time(PAPER_AXIS, n_states, rng, 1 if quick else 3, 5.0, 6.0)
    rows.append(Row(f"min_time, paper axis, {n_states:.0e} states", rate, "states/s", t_mt / t_log, "np.log1p",
                    "<= 30x"))
    z = ids["z"].model
    rate_z, t_z, t_log_z = bench_min_time(z, n_states, rng, 1, 0.5, 1.0)
    rows.append(Row(f"min_time, gantry z (asymmetric), {n_states:.0e} states", rate_z, "states/s", t_z / t_log_z,
                    "np.log1p"))

    log("controllers")
    ctl = bench_controllers(repeats)
    rows += _controller_rows(ctl)

    log("simulation overhead")
    sim = bench_sim(repeats)
    best_mode = min(sim["ratios"], key=sim["ratios"].get)
    rows += _sim_rows(sim, best_mode)

    cas = None
    if casadi:
        log("casadi OCP")
        cas = bench_casadi(3 if quick else 20, rng)
        rows += _casadi_rows(cas)

    sc = None
    if scaling:
        log("sweep scaling")
        sc = bench_scaling()
        rows.append(Row(f"sweep, {sc['cases']} gantry cases, 2 workers vs 1 (load avg before "
                        f"{sc['loadavg_1min_before']:.2f})", sc["cases_per_s_2"], "cases/s",
                        sc["ratio"], "1 worker", ">= 1.8x"))

    figures = {
        "plan_latency_us": plan_us,
        "min_time_states_per_s": rate,
        "min_time_vs_log1p": t_mt / t_log,
        "controller_us": {k: v for k, v in ctl.items() if isinstance(v, float)},
        "sim_overhead_ratio": sim["ratios"][best_mode],
        "sim_overhead_by_mode": sim["ratios"],
        "sim_per_step_us": sim["per_step_us"],
        "casadi": cas,
        "sweep_scaling_2v1": None if sc is None else sc["ratio"],
        "sweep_scaling": sc,
        "min_time_gantry_z_states_per_s": rate_z,
        "quick": quick,
        "machine": machine(),
    }
    return figures, rows


def _controller_rows(ctl: dict[str, float | str]) -> list[Row]:
    ref = ctl.get("exact") if isinstance(ctl.get("exact"), float) else None
    rows = []
    for name, us in ctl.items():
        if isinstance(us, str):
            rows.append(Row(f"controller {name} per tick (failed: {us})", None, "µs"))
        else:
            rows.append(Row(f"controller {name} per tick", us, "µs", us / ref if ref else None, "exact"))
    return rows


def _sim_rows(sim: dict, best_mode: str) -> list[Row]:
    rows = []
    for mode, r in sim["ratios"].items():
        rows.append(Row(f"gantry demo sim.run (mode {mode}), {sim['steps']} steps", sim["modes_s"][mode], "s", r,
                        "bare mj_step loop", "<= 1.2x" if mode == best_mode else ""))
    bare_us = sim["per_step_us"]["bare mj_step"]
    for what, us in sim["per_step_us"].items():
        if not what.startswith("sim.run"):
            rows.append(Row(f"  per step: {what}", us, "µs", us / bare_us, "bare mj_step"))
    return rows


def _casadi_rows(cas: dict | None) -> list[Row]:
    if cas is None:
        return [Row("CasADi OCP (casadi not installed)", None, "")]
    if not cas["cases"]:
        return [Row(f"CasADi OCP: all {cas['failed']} cases failed to converge", None, "")]
    return [Row(f"CasADi OCP N=200 RK4, worst T gap (theirs - ours), {cas['cases']} cases", cas["worst_gap"], "s",
                None, f"{cas['failed']} failed", ">= -1e-6"),
            Row("CasADi OCP solve vs plan()", cas["their_solve_ms"], "ms", cas["speed_ratio"], "plan()")]


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    if x == 0 or 1e-3 <= abs(x) < 1e6:
        return f"{x:.4g}"
    return f"{x:.3e}"


def table(rows: list[Row], mach: dict) -> str:
    """A Markdown table (fits a README as is), the machine on the first line."""
    lines = [f"machine: {mach['cpu']}, {mach['nproc']} CPUs, Python {mach['python']}, numpy {mach['numpy']}, "
             f"mujoco {mach['mujoco']}", "",
             "| figure | value | unit | ratio | vs | goal | met |", "|---|---:|---|---:|---|---|---|"]
    for r in rows:
        ratio = "" if r.ratio is None else f"{r.ratio:.3g}x"
        lines.append(f"| {r.figure} | {_fmt(r.value)} | {r.unit} | {ratio} | {r.versus} | {r.goal} | {r.met()} |")
    return "\n".join(lines)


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
    from ..atomic import atomic_path, json_text
    from ..errors import InvalidParameter

    # numpy's default_rng refuses negative seeds, and only after the output is opened; say so first.
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidParameter(f"seed must be an integer >= 0, got {seed!r}")
    with contextlib.ExitStack() as stack:
        # A path that cannot be written fails now, not after minutes of timing.
        tmp = stack.enter_context(atomic_path(json_path)) if json_path else None
        figures, rows = run_bench(quick=quick, seed=seed, casadi=casadi, scaling=scaling, log=log)
        print(table(rows, figures["machine"]))
        if tmp is not None:
            tmp.write_text(json_text(_finite_json(figures)))
    if json_path:
        print(f"json       {json_path}")


def _finite_json(x):
    """JSON has no inf/nan: they become None."""
    if isinstance(x, dict):
        return {k: _finite_json(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite_json(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x
