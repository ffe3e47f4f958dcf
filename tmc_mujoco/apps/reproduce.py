"""``tmc-mujoco reproduce``: the paper's Section IV in MuJoCo, beside the exact law, with the paper's numbers.

Everything here is recomputed: the exact plan from :mod:`tmc_mujoco.planner`, every MuJoCo row from its own
:class:`~tmc_mujoco.result.RunResult` by :func:`tmc_mujoco.metrics.move_metrics`. The only numbers typed in by hand are
the paper's reported values, all in :data:`PAPER_REPORTED`.

Setting (paper Section IV): ``models/paper_axis.xml`` (a = 1, b = 2, u_max = 3), RK4 at 1 ms, 20 s, x0 = (-3, 5),
reference eq. (25) (2 on [0, 8), 3 on [8, 12), 0 on [12, 20)). Tables 1 and 2 use the interval 0 < t < 8, the
first move (target 2).

Outputs in ``--out`` (default ``out/reproduce/``): ``report.md``, ``report.json`` (schema in :func:`reproduce`) and
``runs/<run>.rrd``, one recording per MuJoCo run.

Needs the ``control`` extra (scipy for the root finding and the unbounded ODE, python-control for the LQR design):
without it, ``reproduce`` stops before writing anything with a one-line error (exit 2). ``--horizon`` is the
simulated time of every run, finite, in (0, :data:`MAX_HORIZON`] s; reference steps at or after it are dropped, and
a row whose event falls after it says "never".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import metrics
from ..atomic import write_json, write_text
from ..control import PAPER_EQ27_GAINS
from ..control.lut import CurveTable, call_cost
from ..control.ptos import PTOS
from ..core.axis import AxisModel
from ..errors import InvalidParameter, MissingExtraError
from ..resources import models_dir
from ..scenario import from_dict

# --------------------------------------------------------------------------------------------------------------------
# THE PAPER'S REPORTED NUMBERS: the only hand-typed values in this module (Section IV text, Table 1, Table 2).
PAPER_REPORTED = {
    "source": "paper Section IV: text ('the minimum time is 2.5545 seconds'), Table 1, Table 2",
    "T_star": 2.5545,  # [s] "corresponding to y_ref(t) = 2, the minimum time is 2.5545 seconds"
    "table1": {  # "Comparison of some control indexes", interval 0 < t < 8
        "proposed": {"settling_time": 2.5545, "peak_output": 2.7559, "peak_control": 3.0},
        "lqr": {"settling_time": 5.6280, "peak_output": 3.1055, "peak_control": 0.5019},
    },
    "table2": {  # "Robustness of the proposed controller", interval 0 < t < 8
        "nominal": {"settling_time": 2.5545, "peak_output": 2.7559},
        "uncertain": {"settling_time": 2.8780, "peak_output": 3.1111},
    },
}
# --------------------------------------------------------------------------------------------------------------------

# The example (paper Section IV); these are the problem statement, not results.
A, B, U_MAX = 1.0, 2.0, 3.0
X0 = (-3.0, 5.0)
REFERENCE = ((0.0, 2.0), (8.0, 3.0), (12.0, 0.0))  # eq. (25)
HORIZON = 20.0  # [s]
MAX_HORIZON = 1000.0  # [s] longest --horizon: 10^6 ticks per run at 1 ms, about 50 runs
WINDOW = (0.0, 8.0)  # the tables' interval 0 < t < 8 [s]
DISTURBANCE = {"start": 4.0, "stop": 5.0, "amplitude": 2.0}  # torque disturbance: an external force, in units of u
MISMATCH = 1.2  # +20 % on a and b inside the controller

# Choices of this reproduction (stated in the report).
AGREE_REL = 5e-4  # a number "agrees" if within 0.05 % of the paper's (about one 1 ms tick on T*)
BAND = 0.02  # settling band: 2 % of the step
LQR_Q = (1.0, 1.0)  # designed LQR: Q = diag(1, 1), R = 1 (stable from x0 when saturated)
LQR_R = 1.0
LQR_AGGRESSIVE_Q = (1.0 / 0.05**2, 1.0 / 0.5**2)  # Bryson: 5 cm, 0.5 m/s, full input: loses the unstable axis
LQR_AGGRESSIVE_R = 1.0 / U_MAX**2
CHATTER_PERIODS = (0.001, 0.005, 0.010)  # [s]
TANH_KS = (10.0, 100.0, 1000.0)
BL_DELTA = 0.01  # [m] boundary-layer half-width of paper-band and paper-sat
PTOS_ALPHA, PTOS_K2 = 0.9, 20.0
LUT_SIZES = (17, 65, 257, 1025)  # points per branch in the error study
LUT_RUNS = ((257, True), (257, False), (17, False))  # (size, cubic) simulated
STEADY_WINDOW = 1.0  # [s] steady-state error: max |x1 - target| over the last second of the move
SIGNIFICANT_U = 1e-3  # sign changes of u with |u| <= this fraction of u_max are not counted as significant


def require_control_extra() -> None:
    """Raise :class:`MissingExtraError` (one line, naming the extra) unless scipy and python-control import."""
    try:
        import control  # noqa: F401
        import scipy.integrate  # noqa: F401
        import scipy.optimize  # noqa: F401
    except ImportError:
        raise MissingExtraError("reproduce needs scipy and python-control: pip install 'tmc_mujoco[control]'") from None


def check_horizon(horizon) -> float:
    """``horizon`` as a float, or :class:`InvalidParameter` unless it is finite and in (0, MAX_HORIZON] s."""
    if isinstance(horizon, bool) or not isinstance(horizon, int | float):
        raise InvalidParameter(f"horizon must be a number of seconds, got {horizon!r}")
    h = float(horizon)
    if not (math.isfinite(h) and 0.0 < h <= MAX_HORIZON):
        raise InvalidParameter(f"horizon must be finite and in (0, {MAX_HORIZON:g}] s, got {h!r}")
    return h


# --- scenarios and rows --------------------------------------------------------------------------------------------
def paper_scenario(controller: str, *, horizon: float = HORIZON, period: float = 0.001, options: dict | None = None,
                   disturbance: bool = False, mismatch: float = 1.0, name: str | None = None):
    """The Section IV scenario for ``controller`` (reference steps at or after ``horizon`` are dropped)."""
    data = {
        "name": name or controller,
        "model": str(models_dir() / "paper_axis.xml"),
        "duration": float(horizon),
        "control_period": float(period),
        "controller": controller,
        "axes": {"x": {"joint": "x", "initial": list(X0),
                       "reference": [[t, sp] for t, sp in REFERENCE if t < horizon]}},
        "options": {k: list(v) if isinstance(v, tuple) else v for k, v in (options or {}).items()},
    }
    if disturbance:
        data["disturbances"] = [{"axis": "x", **DISTURBANCE}]
    if mismatch != 1.0:
        data["mismatch"] = {"a": mismatch, "b": mismatch}
    return from_dict(data, source=f"<reproduce:{data['name']}>")


def _f(x):
    return None if x is None else float(x)


def _move0(result):
    trace = result.axes["x"]
    return trace, trace.moves[0]


def run_row(result, method: str, rrd: str | None = None, **extra) -> dict:
    """A table row recomputed from ``result`` by :func:`metrics.move_metrics` (first move, window 0 < t < 8)."""
    trace, move = _move0(result)
    mm = metrics.move_metrics(result, trace, move, band=BAND, window=WINDOW)
    sl = metrics.move_slice(result, move)
    u_cmd = trace.control[sl][:-1]  # the disturbance is a separate force on the joint: the actuator clips only u
    row = {
        "method": method,
        "run": result.scenario,
        "settling_time": _f(mm.settling_time),
        "arrival_time": _f(mm.arrival_time),
        "T_star": _f(mm.analytic_time),
        "arrival_minus_T_star": (None if mm.arrival_time is None or mm.analytic_time is None
                                 else float(mm.arrival_time - mm.analytic_time)),
        "peak_output": float(mm.peak_output),
        "peak_control": float(mm.peak_control),
        "switches": int(mm.switches + mm.switches_after),
        "final_error": [float(mm.final_error[0]), float(mm.final_error[1])],
        "clamped_ticks": int(np.count_nonzero(np.abs(u_cmd) > U_MAX * (1 + 1e-12))),
        "control_period": result.control_period,
        "rrd": rrd,
    }
    row.update(extra)
    return row


def exact_plan_row(plan) -> dict:
    """The analytic plan, no simulation: T*, the exact 2 % settling time and the exact peak (root finding)."""
    from scipy.optimize import brentq

    target = plan.target
    step = abs(target - plan.x0[0])

    def x_at(t):
        return float(plan.state_at(t)[0])

    def v_at(t):
        return float(plan.state_at(t)[1])

    # peak: where the velocity crosses 0 (the first arc brakes from +5 m/s through 0), else an end point
    ts = np.linspace(0.0, plan.duration, 4001)
    states = plan.state_at(ts)
    up = target >= plan.x0[0]
    i = int(np.argmax(states[:, 0] if up else -states[:, 0]))
    t_peak = ts[i]
    if 0 < i < len(ts) - 1 and v_at(ts[i - 1]) * v_at(ts[i + 1]) < 0:
        t_peak = brentq(v_at, ts[i - 1], ts[i + 1], xtol=1e-15)
    # settling: the last exit from the band, refined by root finding
    inside = np.abs(states[:, 0] - target) <= BAND * step
    out = np.flatnonzero(~inside)
    settling = 0.0
    if out.size:
        j = int(out[-1])
        edge = target + math.copysign(BAND * step, states[j, 0] - target)
        settling = brentq(lambda t: x_at(t) - edge, ts[j], ts[j + 1], xtol=1e-15)
    return {"method": "exact-plan", "settling_time": float(settling), "arrival_time": float(plan.duration),
            "T_star": float(plan.duration), "arrival_minus_T_star": 0.0, "peak_output": x_at(t_peak),
            "peak_time": float(t_peak), "peak_control": float(max(abs(u) for u in plan.controls)), "switches": 1,
            "final_error": [0.0, 0.0], "clamped_ticks": 0, "control_period": None, "rrd": None, "run": None}


def chatter_row(result, variant: str, law: str, rrd: str | None) -> dict:
    """Chattering figures of the first move, recomputed from ``result``."""
    row = run_row(result, variant, rrd, law=law)
    trace, move = _move0(result)
    sl = metrics.move_slice(result, move)
    t = result.time[sl] - move.t_start
    keep = t + move.t_start <= WINDOW[1]
    t = t[keep]
    x = trace.position[sl][keep] - move.target
    v = trace.velocity[sl][keep]
    u = trace.control[sl][keep][:-1]
    inside = (np.abs(x) <= metrics.TOL_POS) & (np.abs(v) <= metrics.TOL_VEL)
    first = np.flatnonzero(inside)
    first_t = float(t[first[0]]) if first.size else None
    off = None if not first.size else float(np.count_nonzero(~inside[first[0]:]) * result.control_period)
    u_sig = np.where(np.abs(u) <= SIGNIFICANT_U * U_MAX, 0.0, u)
    tail = t >= t[-1] - STEADY_WINDOW
    row.update({
        "first_arrival_time": first_t,
        "first_arrival_minus_T_star": None if first_t is None else first_t - row["T_star"],
        "time_off_target_after_first_arrival": off,
        "steady_state_error": float(np.max(np.abs(x[tail]))),
        "significant_switches": metrics.sign_changes(u_sig),
    })
    return row


# --- the parts ------------------------------------------------------------------------------------------------------
@dataclass
class _Runner:
    out: Path
    horizon: float
    rrd: bool
    runs: int = 0
    sim_seconds: float = 0.0

    keep: dict | None = None  # if a dict: run name -> RunResult of every run

    def __call__(self, name: str, controller: str, **kw):
        from .pipeline import simulate_and_write

        scen = paper_scenario(controller, horizon=self.horizon, name=name, **kw)
        rel = f"runs/{name}.rrd" if self.rrd else None
        done = simulate_and_write(scen, rrd=None if rel is None else self.out / rel, make_table=None)
        self.sim_seconds += done.sim_seconds
        self.runs += 1
        if self.keep is not None:
            self.keep[name] = done.result
        return done.result, rel


def designed_lqr_gains(q=LQR_Q, r=LQR_R) -> tuple[float, float]:
    """LQR for the paper's axis by python-control (``control.lqr``), Q = diag(q), R = r."""
    import control

    K, _, _ = control.lqr(np.array([[0.0, 1.0], [0.0, A]]), np.array([[0.0], [B]]), np.diag(q), np.array([[r]]))
    K = np.asarray(K)
    return float(K[0, 0]), float(K[0, 1])


def table1(runner: _Runner, plan) -> list[dict]:
    rows = [exact_plan_row(plan)]
    for method, ctl, opts in (
        ("paper-law", "paper-tanh", {"tanh_k": 100.0}),
        ("exact-sampled", "exact", {}),
        ("lqr-eq27", "lqr", {"lqr_gains": PAPER_EQ27_GAINS, "lqr_saturate": False}),
        ("lqr-eq27-saturated", "lqr", {"lqr_gains": PAPER_EQ27_GAINS, "lqr_saturate": True}),
        ("lqr-designed", "lqr", {"lqr_gains": designed_lqr_gains(), "lqr_saturate": True}),
        ("lqr-designed-aggressive", "lqr", {"lqr_gains": designed_lqr_gains(LQR_AGGRESSIVE_Q, LQR_AGGRESSIVE_R),
                                            "lqr_saturate": True}),
    ):
        result, rel = runner(f"table1_{method}", ctl, options=opts)
        extra = {"controller": ctl}
        if ctl == "lqr":
            extra["gains"] = list(opts["lqr_gains"])
        rows.append(run_row(result, method, rel, **extra))
        if method == "lqr-eq27":
            rows.append(lqr_ode_row(plan.target, runner.horizon))
    return rows


def lqr_ode_row(target: float, horizon: float) -> dict:
    """Eq. (27) without any bound, integrated by scipy (not MuJoCo: its ctrlrange clamps the force to +-3)."""
    from scipy.integrate import solve_ivp

    k1, k2 = PAPER_EQ27_GAINS
    t_end = min(WINDOW[1], horizon)

    def rhs(_t, x):
        return [x[1], A * x[1] + B * (-k1 * (x[0] - target) - k2 * x[1])]

    t = np.arange(0.0, t_end + 5e-4, 1e-3)
    sol = solve_ivp(rhs, (0.0, t[-1]), list(X0), t_eval=t, method="RK45", rtol=1e-11, atol=1e-12)
    x, v = sol.y
    u = -k1 * (x - target) - k2 * v
    step = abs(target - X0[0])
    settle = metrics.first_time_within(t, np.abs(x - target) <= BAND * step)
    arrive = metrics.first_time_within(t, (np.abs(x - target) <= metrics.TOL_POS) & (np.abs(v) <= metrics.TOL_VEL))
    return {"method": "lqr-eq27-unbounded-ode", "settling_time": settle, "arrival_time": arrive, "T_star": None,
            "arrival_minus_T_star": None, "peak_output": float(np.max(x)), "peak_control": float(np.max(np.abs(u))),
            "switches": metrics.sign_changes(u), "final_error": [float(x[-1] - target), float(v[-1])],
            "clamped_ticks": 0, "control_period": None, "rrd": None, "run": None,
            "note": "scipy solve_ivp, no input bound; not a MuJoCo run"}


def table2(runner: _Runner, t1_rows: list[dict]) -> tuple[list[dict], list[dict]]:
    """Rows (nominal = the Table 1 runs, uncertain = disturbance + mismatch) and a breakdown of the two effects."""
    by = {r["method"]: r for r in t1_rows}
    rows, breakdown = [], []
    for method, ctl, opts in (("paper-law", "paper-tanh", {"tanh_k": 100.0}), ("exact-sampled", "exact", {})):
        rows.append({**by[method], "case": "nominal"})
        for case, dist, mism in (("uncertain", True, MISMATCH), ("disturbance-only", True, 1.0),
                                 ("mismatch-only", False, MISMATCH)):
            result, rel = runner(f"table2_{method}_{case}", ctl, options=opts, disturbance=dist, mismatch=mism)
            row = {**run_row(result, method, rel, controller=ctl), "case": case}
            (rows if case == "uncertain" else breakdown).append(row)
    return rows, breakdown


def chattering(runner: _Runner) -> list[dict]:
    variants = [("paper-sgn", "paper", {}, "eq. (24): -u_max sgn(s), sgn(x2) on s == 0")]
    for k in TANH_KS:
        variants.append((f"paper-tanh-k{k:g}", "paper-tanh", {"tanh_k": k},
                         f"eq. (26) as written: tanh({k:g} x2) only where s == 0 exactly"))
    for k in TANH_KS:
        variants.append((f"paper-band-k{k:g}", "paper-band", {"tanh_k": k, "bl_delta": BL_DELTA},
                         f"eq. (26) as probably meant: tanh({k:g} x2) where |s| <= {BL_DELTA:g} m"))
    variants.append(("paper-sat", "paper-sat", {"bl_delta": BL_DELTA},
                     f"Remark 1: -u_max sat(s/{BL_DELTA:g} m)"))
    variants.append(("ptos", "ptos", {"ptos_alpha": PTOS_ALPHA, "ptos_k2": PTOS_K2},
                     f"PTOS, alpha = {PTOS_ALPHA:g}, k2 = {PTOS_K2:g} 1/s"))
    variants.append(("exact-sampled", "exact", {}, "exact sampled law"))
    rows = []
    for period in CHATTER_PERIODS:
        for name, ctl, opts, law in variants:
            result, rel = runner(f"chatter_{name}_{period * 1e3:g}ms", ctl, period=period, options=opts)
            rows.append(chatter_row(result, name, law, rel))
    return rows


def lut_study(runner: _Runner, exact_sampled_arrival: float | None, v_visited: tuple[float, float]) -> dict:
    axis = AxisModel(A, B, U_MAX)
    errors = []
    for size in LUT_SIZES:
        for cubic in (False, True):
            tab = CurveTable(axis.a, axis.acc_pos, axis.acc_neg, size, cubic)
            err_all, v_all = tab.max_error()
            err_vis, v_vis = tab.max_error(v_visited)
            errors.append({"size_per_branch": size, "interpolation": "cubic-hermite" if cubic else "linear",
                           "values_stored": tab.n_values, "bytes": tab.nbytes, "v_range": [tab.v_lo, tab.v_hi],
                           "max_abs_s_error": err_all, "at_velocity": v_all,
                           "max_abs_s_error_visited": err_vis, "at_velocity_visited": v_vis})
    runs = []
    for size, cubic in LUT_RUNS:
        interp = "cubic-hermite" if cubic else "linear"
        result, rel = runner(f"lut_{interp}_{size}", "lut", options={"lut_size": size, "lut_cubic": cubic})
        row = run_row(result, f"lut-{interp}-{size}", rel, size_per_branch=size, interpolation=interp)
        row["arrival_minus_exact_sampled"] = (None if row["arrival_time"] is None or exact_sampled_arrival is None
                                              else row["arrival_time"] - exact_sampled_arrival)
        runs.append(row)
    tab = CurveTable(axis.a, axis.acc_pos, axis.acc_neg, 257, True)
    cost = call_cost(tab)
    cost["table"] = "cubic-hermite, 257 per branch"
    tab_lin = CurveTable(axis.a, axis.acc_pos, axis.acc_neg, 257, False)
    cost["scalar_linear_table_ns"] = call_cost(tab_lin)["scalar_table_ns"]
    return {"choice": "exact sampled law with Gamma(v) from a table, two uniform grids (one per branch, v = 0 a "
                      "node) over (1 - 0.02) of the feasible band, linear or cubic Hermite with exact slopes",
            "visited_velocity_range": list(v_visited), "errors": errors, "runs": runs, "per_call_cost": cost}


def ptos_parameters() -> dict:
    ctl = PTOS(AxisModel(A, B, U_MAX), 0.001, PTOS_ALPHA, PTOS_K2)
    z = ctl.linear_zone
    return {"alpha": PTOS_ALPHA, "k2": PTOS_K2, "linear_zone_m": z["y_l_pos"], "k1": z["k1_pos"],
            "damping_ratio": PTOS_K2 / (2.0 * math.sqrt(z["k1_pos"])), "linear_zone_neg_m": z["y_l_neg"]}


def hypotheses(plan) -> dict:
    """Simple perturbations tried to explain the paper's T* and peak (none fits both; see the report)."""
    from scipy.optimize import brentq

    def plan_from(x0, u_max=U_MAX):
        p = AxisModel(A, B, u_max).plan(x0, plan.target)
        ts = np.linspace(0.0, p.duration, 20001)
        return p.duration, float(np.max(p.state_at(ts)[:, 0]))

    def delayed(d):  # u = 0 for d seconds, then the optimum
        x0 = (X0[0] + X0[1] * math.expm1(A * d) / A, X0[1] * math.exp(A * d))
        T, peak = plan_from(x0)
        return T + d, peak

    rep = PAPER_REPORTED["table1"]["proposed"]
    d_peak = brentq(lambda d: delayed(d)[1] - rep["peak_output"], 0.0, 0.01, xtol=1e-12)
    d_T = brentq(lambda d: delayed(d)[0] - PAPER_REPORTED["T_star"], 0.0, 0.1, xtol=1e-12)
    u_T = brentq(lambda u: plan_from(X0, u)[0] - PAPER_REPORTED["T_star"], 2.8, U_MAX, xtol=1e-12)
    return {
        "input_delay_matching_peak": {"delay": d_peak, "T_star": delayed(d_peak)[0], "peak": delayed(d_peak)[1]},
        "input_delay_matching_T": {"delay": d_T, "T_star": delayed(d_T)[0], "peak": delayed(d_T)[1]},
        "u_max_matching_T": {"u_max": u_T, "T_star": plan_from(X0, u_T)[0], "peak": plan_from(X0, u_T)[1]},
    }


# --- the whole reproduction -----------------------------------------------------------------------------------------
def reproduce(out: Path | str = "out/reproduce", *, horizon: float = HORIZON, rrd: bool = True,
              chatter: bool = True, runs: dict | None = None) -> dict:
    """Run everything, write ``report.json``, ``report.md`` and the recordings; return the report dict.

    ``runs``: if a dict, it receives every MuJoCo run, ``{run name: RunResult}`` (a row's run name is the stem of
    its ``rrd``). Raises :class:`MissingExtraError` without scipy/python-control and :class:`InvalidParameter` for
    a bad ``horizon``, both before anything is written.

    ``report.json``::

        {"exact": {"T_star", "switch_time", "switch_state", "peak_output", "peak_time", "settling_time"},
         "paper_reported": PAPER_REPORTED,
         "table1": [row], "table2": [row + "case"], "table2_breakdown": [row + "case"],
         "chattering": [row + chattering figures], "lut": {...}, "ptos": {...}, "comparisons": [...],
         "hypotheses": {...}, "settings": {...}}

    A row: ``{"method", "run", "settling_time", "arrival_time", "T_star", "arrival_minus_T_star", "peak_output",
    "peak_control", "switches", "final_error", "clamped_ticks", "control_period", "rrd"}`` (times [s] from the
    move's start, None if never; ``run`` is the MuJoCo run's name, None for a row computed without MuJoCo;
    ``clamped_ticks`` counts the ticks where the commanded |u| exceeded u_max, so the actuator clipped it).
    """
    require_control_extra()
    horizon = check_horizon(horizon)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)  # an output folder that cannot exist fails here, before any run
    t_start = time.perf_counter()
    runner = _Runner(out, horizon, rrd, keep=runs)
    plan = AxisModel(A, B, U_MAX).plan(X0, REFERENCE[0][1])
    t1 = table1(runner, plan)
    t2, t2b = table2(runner, t1)
    chat = chattering(runner) if chatter else []
    es = next(r for r in t1 if r["method"] == "exact-sampled")
    v_plan = plan.state_at(np.linspace(0.0, plan.duration, 2001))[:, 1]
    lut = lut_study(runner, es["arrival_time"], (float(v_plan.min()), float(v_plan.max())))
    ep = t1[0]
    report = {
        "exact": {"T_star": plan.duration, "switch_time": plan.switch_time, "switch_state": list(plan.switch_state),
                  "final_time": plan.final_time, "controls": list(plan.controls), "peak_output": ep["peak_output"],
                  "peak_time": ep["peak_time"], "settling_time": ep["settling_time"]},
        "paper_reported": PAPER_REPORTED,
        "table1": t1,
        "table2": t2,
        "table2_breakdown": t2b,
        "chattering": chat,
        "lut": lut,
        "ptos": ptos_parameters(),
        "hypotheses": hypotheses(plan),
        "settings": {"model": "models/paper_axis.xml", "a": A, "b": B, "u_max": U_MAX, "x0": list(X0),
                     "reference": [list(r) for r in REFERENCE], "horizon": float(horizon), "timestep": 0.001,
                     "integrator": "RK4", "window": list(WINDOW), "settling_band": BAND,
                     "arrival_tolerances": {"position": metrics.TOL_POS, "velocity": metrics.TOL_VEL},
                     "agree_relative": AGREE_REL, "disturbance": {**DISTURBANCE, "interpretation":
                     "an external force on the joint (MuJoCo qfrc_applied) of 2 N on the cart, in units of u "
                     "(gear 1); the actuator's ctrlrange does not clip it"},
                     "mismatch": MISMATCH, "lqr_designed": {"Q": list(LQR_Q), "R": LQR_R,
                                                            "gains": list(designed_lqr_gains())},
                     "lqr_designed_aggressive": {"Q": list(LQR_AGGRESSIVE_Q), "R": LQR_AGGRESSIVE_R, "gains": list(
                         designed_lqr_gains(LQR_AGGRESSIVE_Q, LQR_AGGRESSIVE_R))},
                     "boundary_layer_delta": BL_DELTA, "steady_state_window": STEADY_WINDOW},
    }
    report["comparisons"] = comparisons(report)
    report["runtime"] = {"runs": runner.runs, "simulation_seconds": runner.sim_seconds,
                         "total_seconds": time.perf_counter() - t_start}
    write_json(out / "report.json", report)
    write_text(out / "report.md", render_markdown(report))
    return report


# --- comparison with the paper --------------------------------------------------------------------------------------
def _agrees(ours, paper) -> bool | None:
    if paper is None:
        return None
    if ours is None:
        return False
    return abs(ours - paper) <= AGREE_REL * abs(paper)


def comparisons(report: dict) -> list[dict]:
    """Each number the paper reports, beside ours, with agrees? and one line on why not."""
    ex = report["exact"]
    rep = report["paper_reported"]
    hyp = report["hypotheses"]
    t1 = {r["method"]: r for r in report["table1"]}
    t2 = {(r["method"], r["case"]): r for r in report["table2"]}
    not_expl = "not explained by the equations as written"
    d_pk, u_T = hyp["input_delay_matching_peak"], hyp["u_max_matching_T"]
    why_T = (f"the exact T* is {ex['T_star']:.7f} s (planner; checked by an independent scipy shooting solve in the "
             f"tests); {not_expl}: an input delay matching the paper's peak ({d_pk['delay'] * 1e3:.3f} ms) gives "
             f"T* = {d_pk['T_star']:.4f} s, a u_max matching its T* ({u_T['u_max']:.4f}) gives peak "
             f"{u_T['peak']:.4f} m; no single perturbation fits both")
    why_peak = (f"the peak is reached on the first arc (u = -u_max from x0, at t = {ex['peak_time']:.6f} s, before "
                f"the switch) and depends on no control-law detail; exact peak {ex['peak_output']:.6f} m; {not_expl}")
    rows = []

    def add(table, what, method, ours, paper, why):
        ok = _agrees(ours, paper)
        rows.append({"table": table, "quantity": what, "method": method, "ours": ours, "paper": paper,
                     "agrees": ok, "why": None if ok or ok is None else why})

    add("text", "minimum time T* [s]", "exact-plan", ex["T_star"], rep["T_star"], why_T)
    p1 = rep["table1"]["proposed"]
    for m in ("exact-plan", "paper-law", "exact-sampled"):
        r = t1[m]
        arr = r["arrival_time"]
        why_set = why_T if arr is not None else (
            "the sampled law of eq. (26) chatters around the target and never stays within 1e-6 (it never "
            "'arrives'); its 2 % settling time is " + f"{_n(r['settling_time'])} s")
        add("1", "settling time [s] (paper's = its T*; ours: arrival)", m, arr, p1["settling_time"], why_set)
        add("1", "peak output [m]", m, r["peak_output"], p1["peak_output"], why_peak)
        add("1", "peak |u|", m, r["peak_control"], p1["peak_control"], not_expl)
    pl = rep["table1"]["lqr"]
    for m in ("lqr-eq27", "lqr-eq27-saturated", "lqr-eq27-unbounded-ode"):
        r = t1[m]
        add("1", "settling time [s] (2 % band)", m, r["settling_time"], pl["settling_time"],
            f"eq. (27) closes the loop to xi'' + 2 xi' + 2 xi = 0 (zeta = 0.707, omega = 1.41 rad/s); {not_expl}")
        add("1", "peak output [m]", m, r["peak_output"], pl["peak_output"], not_expl)
        add("1", "peak |u|", m, r["peak_control"], pl["peak_control"],
            f"|u(0)| = |-(x1(0) - 2) - 1.5 x2(0)| = 2.5 already exceeds 0.5019 from the equation itself; {not_expl}")
    p2 = rep["table2"]
    for m in ("paper-law", "exact-sampled"):
        for case in ("nominal", "uncertain"):
            r = t2[(m, case)]
            arr = r["arrival_time"]
            ours_set = arr if case == "nominal" and arr is not None else r["settling_time"]
            what = "settling time [s] (" + ("arrival" if ours_set is arr else "2 % band") + ")"
            why = why_T if case == "nominal" and arr is not None else not_expl
            add("2", what + f", {case}", m, ours_set, p2[case]["settling_time"], why)
            add("2", f"peak output [m], {case}", m, r["peak_output"], p2[case]["peak_output"],
                why_peak if case == "nominal" else not_expl)
    return rows


# --- markdown --------------------------------------------------------------------------------------------------------
def _n(x, fmt=".4f"):
    if x is None:
        return "never"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    return format(x, fmt)


def _table(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def findings(rep: dict) -> list[str]:
    """Plain statements, each computed from the report."""
    ex, pr = rep["exact"], rep["paper_reported"]
    t1 = {r["method"]: r for r in rep["table1"]}
    comp = rep["comparisons"]
    ok = [c for c in comp if c["agrees"]]
    out = [f"- {len(ok)} of the {len(comp)} paper numbers compared agree within {AGREE_REL * 100:g} %: "
           + (", ".join(f"{c['quantity']} of {c['method']}" for c in ok) or "none") + "."]
    out.append(f"- The minimum time does not agree: exact T* = {ex['T_star']:.4f} s, the paper says "
               f"{pr['T_star']} s ({(pr['T_star'] - ex['T_star']) * 1e3:+.1f} ms). The exact sampled law in MuJoCo "
               f"arrives at {_n(t1['exact-sampled']['arrival_time'])} s (the first 1 ms tick after T* or the next; "
               "'never' if the horizon ends first).")
    dp = pr["table1"]["proposed"]["peak_output"] - ex["peak_output"]
    dl = pr["table1"]["lqr"]["peak_output"] - t1["lqr-eq27-saturated"]["peak_output"]
    out.append(f"- Peak outputs: the paper's are {dp * 1e3:+.2f} mm (proposed) and {dl * 1e3:+.2f} mm (LQR, vs the "
               "saturated eq. (27) loop) above ours: close, and of the same size, as if the paper's runs started "
               "from a slightly different state; the peak of the proposed method is on the first arc (u = −3 from "
               "x0), so no control-law detail can move it.")
    pl = t1["paper-law"]
    out.append(f"- The paper's law (26) does not reach the target exactly in MuJoCo at 1 ms: u changes sign "
               f"{pl['switches']} times in 0 < t < 8 (the paper: at most one switch) and the state never stays "
               "within 1e-6 m and 1e-6 m/s; its tanh branch never fires (s is never exactly 0). The exact "
               f"sampled law switches {t1['exact-sampled']['switches']} times and ends "
               f"{abs(t1['exact-sampled']['final_error'][0]):.1e} m from the target.")
    lo = t1["lqr-eq27-unbounded-ode"]
    out.append(f"- LQR eq. (27): its peak |u| is {lo['peak_control']:.3f} unbounded (|u(0)| = 2.5 from the equation "
               f"itself), not 0.5019; its settling time is {_n(t1['lqr-eq27-saturated']['settling_time'], '.3f')} s "
               f"saturated / {_n(lo['settling_time'], '.3f')} s unbounded, not 5.628 s; its peak output agrees only "
               f"roughly, and only with the input saturated ({t1['lqr-eq27-saturated']['peak_output']:.4f} m vs "
               "3.1055 m; unbounded: " + f"{lo['peak_output']:.4f} m).")
    t2 = {(r["method"], r["case"]): r for r in rep["table2"]}
    eu = t2[("exact-sampled", "uncertain")]
    out.append(f"- Table 2's uncertain case is not reproduced under our interpretation (the disturbance an "
               f"external force of 2 N, +20 % a and b in the controller): 2 % settling "
               f"{_n(eu['settling_time'], '.3f')} s (paper 2.878), peak "
               f"{eu['peak_output']:.4f} m (paper 3.1111) for the exact law; the breakdown rows show the peak comes "
               "from the mismatch alone (the disturbance acts after arrival). Both laws stay robust in the sense "
               "the paper means: the output returns to the set-point.")
    return out


def render_markdown(rep: dict) -> str:
    ex, st = rep["exact"], rep["settings"]
    pr = rep["paper_reported"]
    L = ["# Reproduction of the paper's Section IV in MuJoCo", ""]
    L.append(f"Setting: `{st['model']}` (a = {st['a']:g}, b = {st['b']:g}, u_max = {st['u_max']:g}), "
             f"{st['integrator']} at {st['timestep'] * 1e3:g} ms, horizon {st['horizon']:g} s, x0 = "
             f"({st['x0'][0]:g}, {st['x0'][1]:g}), reference eq. (25). Tables 1 and 2 use 0 < t < 8 (the first move, "
             "target 2). Every MuJoCo number is recomputed from its own run by `tmc_mujoco.metrics`; the paper's "
             "numbers come from one place, `PAPER_REPORTED` in `tmc_mujoco/reproduce.py`.")
    L += ["", "## Findings", ""] + findings(rep) + ["", "## Definitions", "",
          f"- **settling time**: first time after which |x1 − target| ≤ {st['settling_band'] * 100:g} % of the step "
          "(|2 − (−3)| = 5 m, so 0.1 m) holds to the end of the interval.",
          f"- **arrival time**: first time after which |x1 − target| ≤ {st['arrival_tolerances']['position']:g} m "
          f"and |x2| ≤ {st['arrival_tolerances']['velocity']:g} m/s hold to the end of the interval (the gantry "
          "tolerances); 'never' if the last sample is outside.",
          "- **peak output**: max x1 over the interval (the move is upward); **peak |u|**: max |u| commanded by the "
          "controller (the disturbance excluded); **switches**: sign changes of u (zeros skipped).",
          f"- **agrees?**: within {st['agree_relative'] * 100:g} % of the paper's value (it quotes 5 significant "
          "digits; one 1 ms tick is 0.04 % of 2.5 s).",
          "- The paper calls its settling time for the proposed method the minimum time (2.5545 s in the text and in "
          "both tables), so for the time-optimal rows it is compared with our arrival time / T*; for LQR with the "
          "2 % settling time.", ""]
    L += ["## The exact solution", "",
          f"T* = **{ex['T_star']:.7f} s** (paper: {pr['T_star']}), switch after {ex['switch_time']:.7f} s at "
          f"(x1, x2) = ({ex['switch_state'][0]:.6f}, {ex['switch_state'][1]:.6f}), controls u = "
          f"{ex['controls'][0]:g} then {ex['controls'][1]:g}; peak output {ex['peak_output']:.6f} m at "
          f"t = {ex['peak_time']:.6f} s (paper: {pr['table1']['proposed']['peak_output']}); exact 2 % settling time "
          f"{ex['settling_time']:.6f} s.", ""]

    L += ["## Table 1 (0 < t < 8)", ""]
    p1 = pr["table1"]
    head = ["method", "settling 2 % [s]", "arrival [s]", "paper settling", "peak output [m]", "paper peak",
            "peak abs(u)", "paper peak abs(u)", "switches", "clamped ticks"]
    rows = []
    for r in rep["table1"]:
        p = p1["lqr"] if r["method"].startswith("lqr-eq27") else (None if r["method"].startswith("lqr-designed")
                                                                 else p1["proposed"])
        rows.append([r["method"], _n(r["settling_time"]), _n(r["arrival_time"]),
                     "n/a" if p is None else p["settling_time"], _n(r["peak_output"]),
                     "n/a" if p is None else p["peak_output"], _n(r["peak_control"]),
                     "n/a" if p is None else p["peak_control"], r["switches"], r["clamped_ticks"]])
    L += [_table(head, rows), ""]
    lq, lqa = st["lqr_designed"], st["lqr_designed_aggressive"]
    L += [f"lqr-eq27: u = −(x1 − y_ref) − 1.5 x2 as written; unsaturated in the controller, but MuJoCo's "
          "ctrlrange [−3, 3] clamps the applied force (the 'clamped ticks' column counts the ticks where it did), so "
          "in MuJoCo it behaves as lqr-eq27-saturated; lqr-eq27-unbounded-ode is the same law with no bound at all, "
          "integrated by scipy (not MuJoCo). "
          f"lqr-designed: python-control `lqr` with Q = diag({lq['Q'][0]:g}, {lq['Q'][1]:g}), R = {lq['R']:.4g} "
          f"→ K = ({lq['gains'][0]:.4f}, {lq['gains'][1]:.4f}), saturated. lqr-designed-aggressive: Bryson's rule "
          f"(5 cm, 0.5 m/s, full input), Q = diag({lqa['Q'][0]:g}, {lqa['Q'][1]:g}), R = {lqa['R']:.4g} → "
          f"K = ({lqa['gains'][0]:.4f}, {lqa['gains'][1]:.4f}), saturated: on this unstable axis (a = +1) the "
          "saturated high-gain loop lets the velocity leave the recoverable band and the output diverges.", ""]

    L += ["## Table 2 (0 < t < 8)", "",
          f"Uncertain case: a torque disturbance of amplitude {DISTURBANCE['amplitude']:g} during "
          f"{DISTURBANCE['start']:g} < t < {DISTURBANCE['stop']:g}, interpreted as an **external force** on the cart "
          "(2 N, 4 m/s², MuJoCo `qfrc_applied`: the actuator's ctrlrange does not clip it, so it adds to u even "
          f"while u is saturated), together with a and b multiplied by {MISMATCH:g} inside the controller (the plant "
          "is unchanged). Nominal = the Table 1 runs. The breakdown separates the two effects.", ""]
    p2 = pr["table2"]
    head = ["method", "case", "settling 2 % [s]", "arrival [s]", "paper settling", "peak output [m]", "paper peak",
            "final error [m]"]
    rows = []
    for r in rep["table2"] + rep["table2_breakdown"]:
        p = p2.get(r["case"])
        rows.append([r["method"], r["case"], _n(r["settling_time"]), _n(r["arrival_time"]),
                     "" if p is None else p["settling_time"], _n(r["peak_output"]),
                     "" if p is None else p["peak_output"], _n(r["final_error"][0], ".2e")])
    L += [_table(head, rows), ""]

    L += ["## Agreement with the paper", ""]
    head = ["table", "quantity", "method", "ours", "paper", "agrees?", "why not"]
    rows = [[c["table"], c["quantity"], c["method"], _n(c["ours"]), c["paper"], _n(c["agrees"]) if c["agrees"]
             is not None else "n/a", c["why"] or ""] for c in rep["comparisons"]]
    L += [_table(head, rows), ""]

    if rep["chattering"]:
        L += ["## Chattering study (first move, 0 < t < 8)", "",
              "- `paper-sgn`: eq. (24). `paper-tanh-k*`: eq. (26) **as written** — tanh(k x2) only where s == 0 "
              "exactly, which never happens in floating point, so it is eq. (24). `paper-band-k*`: eq. (26) **as "
              f"probably meant** — the test s == 0 replaced by |s| ≤ {BL_DELTA:g} m, where u = −u_max tanh(k x2). "
              f"`paper-sat`: Remark 1's sat, u = −u_max sat(s/{BL_DELTA:g} m).",
              f"- `ptos`: u = sat((k2 (f(e) − x2) − a x2)/b), e = target − x1, with the switching curve of the "
              f"axis at α = {rep['ptos']['alpha']:g} of the acceleration, offset by the curve's acceleration/k2, "
              f"k2 = {rep['ptos']['k2']:g} 1/s, linear zone |e| ≤ {rep['ptos']['linear_zone_m']:.4f} m (the tangent "
              f"from the origin, so f is C¹) with k1 = {rep['ptos']['k1']:.2f} 1/s² (damping ratio "
              f"{rep['ptos']['damping_ratio']:.3f}); see `tmc_mujoco/control/ptos.py`.",
              "- switches: all sign changes of u; significant: those with |u| > "
              f"{SIGNIFICANT_U:g} u_max. First arrival: first sample within the arrival tolerances; off-target: "
              "time outside them after the first arrival. Steady-state error: max |x1 − target| over the last "
              f"{STEADY_WINDOW:g} s of the interval.", ""]
        head = ["variant", "period [ms]", "switches", "significant", "first arrival − T* [s]", "arrival − T* [s]",
                "off-target after first arrival [s]", "steady-state error [m]", "peak abs(u)"]
        rows = [[r["method"], f"{r['control_period'] * 1e3:g}", r["switches"], r["significant_switches"],
                 _n(r["first_arrival_minus_T_star"], "+.4f"), _n(r["arrival_minus_T_star"], "+.4f"),
                 _n(r["time_off_target_after_first_arrival"], ".3f"), _n(r["steady_state_error"], ".2e"),
                 _n(r["peak_control"], ".3f")] for r in rep["chattering"]]
        L += [_table(head, rows), ""]

    lut = rep["lut"]
    L += ["## Lookup table (Remark 3)", "", f"Choice: {lut['choice']}.", ""]
    head = ["points/branch", "interpolation", "values stored", "bytes", "max abs(s) error, whole table [m]",
            "max abs(s) error, visited velocities [m]"]
    rows = [[e["size_per_branch"], e["interpolation"], e["values_stored"], e["bytes"],
             f"{e['max_abs_s_error']:.2e} (v = {e['at_velocity']:.3f})", f"{e['max_abs_s_error_visited']:.2e}"]
            for e in lut["errors"]]
    L += [_table(head, rows), ""]
    head = ["run", "arrival [s]", "arrival − exact-sampled [s]", "switches", "final error [m]"]
    rows = [[r["method"], _n(r["arrival_time"]), _n(r["arrival_minus_exact_sampled"], "+.4f"), r["switches"],
             _n(r["final_error"][0], ".2e")] for r in lut["runs"]]
    L += [_table(head, rows), ""]
    c = lut["per_call_cost"]
    L += [f"Per-call cost, measured in this run with `time.perf_counter` over {c['n_calls']} random velocities "
          f"(best of 3): scalar Python call — table ({c['table']}) {c['scalar_table_ns']:.0f} ns, linear table "
          f"{c['scalar_linear_table_ns']:.0f} ns, direct Γ (log1p) {c['scalar_direct_ns']:.0f} ns; vectorized numpy — "
          f"np.interp {c['vectorized_linear_table_ns']:.1f} ns/value, direct {c['vectorized_direct_ns']:.1f} "
          "ns/value. In CPython the interpreter overhead dominates a scalar call either way; the table's "
          "deterministic, log-free cost matters on an embedded target, which this measurement does not represent.",
          ""]
    rt = rep["runtime"]
    L += [f"Runtime: {rt['runs']} MuJoCo runs, {rt['simulation_seconds']:.1f} s simulating, "
          f"{rt['total_seconds']:.1f} s in total.", ""]
    return "\n".join(L)


# --- CLI --------------------------------------------------------------------------------------------------------------
def _cli(args) -> int:
    require_control_extra()
    try:
        check_horizon(args.horizon)
    except InvalidParameter as exc:
        raise InvalidParameter(f"--{exc}") from None
    rep = reproduce(args.out, horizon=args.horizon, rrd=not args.no_rrd, chatter=not args.no_chatter)
    out = Path(args.out)
    ex = rep["exact"]
    print(f"T* = {ex['T_star']:.7f} s (paper {PAPER_REPORTED['T_star']}), switch {ex['switch_time']:.7f} s, "
          f"peak {ex['peak_output']:.6f} m (paper {PAPER_REPORTED['table1']['proposed']['peak_output']})")
    n_ok = sum(1 for c in rep["comparisons"] if c["agrees"])
    print(f"{n_ok}/{len(rep['comparisons'])} of the paper's numbers agree; see {out / 'report.md'}")
    print(f"report     {out / 'report.md'}\njson       {out / 'report.json'}\n"
          f"runs       {rep['runtime']['runs']} ({rep['runtime']['total_seconds']:.1f} s)")
    return 0


def register(subparsers) -> None:
    """Add ``reproduce`` to the ``tmc-mujoco`` sub-commands."""
    p = subparsers.add_parser("reproduce", help="the paper's Section IV (Tables 1-2), chattering and lookup-table "
                                                "studies in MuJoCo; writes report.md, report.json and .rrd files")
    p.add_argument("--out", default="out/reproduce", help="output folder (default out/reproduce/)")
    p.add_argument("--horizon", type=float, default=HORIZON,
                   help=f"simulated time [s], in (0, {MAX_HORIZON:g}] (default 20, the paper's)")
    p.add_argument("--no-rrd", action="store_true", help="do not write recordings")
    p.add_argument("--no-chatter", action="store_true", help="skip the chattering study")
    p.set_defaults(func=_cli)


__all__ = ["PAPER_REPORTED", "paper_scenario", "register", "reproduce", "run_row"]
