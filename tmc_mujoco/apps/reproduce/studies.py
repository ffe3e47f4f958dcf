"""The studies of the reproduction: Tables 1 and 2, chattering, the lookup table, PTOS and the hypotheses tried on
the paper's numbers. Each takes the :class:`~.runner.Runner` (or none, for a study without MuJoCo) and returns rows
or a dict for ``report.json``."""

from __future__ import annotations

import math

import numpy as np

from ...control import PAPER_EQ27_GAINS
from ...control.lut import CurveTable, call_cost
from ...control.ptos import PTOS
from ...core.axis import AxisModel
from .choices import (
    BL_DELTA,
    CHATTER_PERIODS,
    LQR_AGGRESSIVE_Q,
    LQR_AGGRESSIVE_R,
    LQR_Q,
    LQR_R,
    LUT_RUNS,
    LUT_SIZES,
    PTOS_ALPHA,
    PTOS_K2,
    TANH_KS,
)
from .paper import MISMATCH, PAPER_REPORTED, U_MAX, X0, A, B
from .rows import chatter_row, exact_plan_row, lqr_ode_row, run_row
from .runner import Runner


def designed_lqr_gains(q=LQR_Q, r=LQR_R) -> tuple[float, float]:
    """LQR for the paper's axis by python-control (``control.lqr``), Q = diag(q), R = r."""
    import control

    K, _, _ = control.lqr(np.array([[0.0, 1.0], [0.0, A]]), np.array([[0.0], [B]]), np.diag(q), np.array([[r]]))
    K = np.asarray(K)
    return float(K[0, 0]), float(K[0, 1])


# Table 2's laws (method, controller, options) and cases (case, disturbed, mismatch factor); "uncertain" is the
# paper's case, the other two the breakdown of its two effects.
TABLE2_LAWS = (("paper-law", "paper-tanh", {"tanh_k": 100.0}), ("exact-sampled", "exact", {}))
TABLE2_CASES = (("uncertain", True, MISMATCH), ("disturbance-only", True, 1.0), ("mismatch-only", False, MISMATCH))


def table1_runs() -> tuple[tuple[str, str, dict], ...]:
    """Table 1's MuJoCo runs: (method, controller, options); the LQR gains are designed here (python-control)."""
    return (
        ("paper-law", "paper-tanh", {"tanh_k": 100.0}),
        ("exact-sampled", "exact", {}),
        ("lqr-eq27", "lqr", {"lqr_gains": PAPER_EQ27_GAINS, "lqr_saturate": False}),
        ("lqr-eq27-saturated", "lqr", {"lqr_gains": PAPER_EQ27_GAINS, "lqr_saturate": True}),
        ("lqr-designed", "lqr", {"lqr_gains": designed_lqr_gains(), "lqr_saturate": True}),
        ("lqr-designed-aggressive", "lqr", {"lqr_gains": designed_lqr_gains(LQR_AGGRESSIVE_Q, LQR_AGGRESSIVE_R),
                                            "lqr_saturate": True}),
    )


def planned_runs(chatter: bool) -> int:
    """How many MuJoCo runs the studies make (the progress bar's total), counted from the same lists they run."""
    n = len(table1_runs()) + len(TABLE2_LAWS) * len(TABLE2_CASES) + len(LUT_RUNS)
    return n + (len(chatter_variants()) * len(CHATTER_PERIODS) if chatter else 0)


def table1(runner: Runner, plan) -> list[dict]:
    """Table 1 rows: the exact plan, the paper's law, the exact sampled law and the LQR variants (one run each)."""
    rows = [exact_plan_row(plan)]
    for method, ctl, opts in table1_runs():
        result, rel = runner(f"table1_{method}", ctl, options=opts)
        extra = {"controller": ctl}
        if ctl == "lqr":
            extra["gains"] = list(opts["lqr_gains"])
        rows.append(run_row(result, method, rel, **extra))
        if method == "lqr-eq27":
            rows.append(lqr_ode_row(plan.target, runner.horizon))
    return rows


def table2(runner: Runner, t1_rows: list[dict]) -> tuple[list[dict], list[dict]]:
    """Rows (nominal = the Table 1 runs, uncertain = disturbance + mismatch) and a breakdown of the two effects."""
    by = {r["method"]: r for r in t1_rows}
    rows, breakdown = [], []
    for method, ctl, opts in TABLE2_LAWS:
        rows.append({**by[method], "case": "nominal"})
        for case, dist, mism in TABLE2_CASES:
            result, rel = runner(f"table2_{method}_{case}", ctl, options=opts, disturbance=dist, mismatch=mism)
            row = {**run_row(result, method, rel, controller=ctl), "case": case}
            (rows if case == "uncertain" else breakdown).append(row)
    return rows, breakdown


def chatter_variants() -> list[tuple[str, str, dict, str]]:
    """The chattering study's laws: (variant, controller, options, what it is)."""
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
    return variants


def chattering(runner: Runner) -> list[dict]:
    """Chattering rows: every reading of the paper's law, PTOS and the exact law at each control period."""
    rows = []
    for period in CHATTER_PERIODS:
        for name, ctl, opts, law in chatter_variants():
            result, rel = runner(f"chatter_{name}_{period * 1e3:g}ms", ctl, period=period, options=opts)
            rows.append(chatter_row(result, name, law, rel))
    return rows


def lut_study(runner: Runner, exact_sampled_arrival: float | None, v_visited: tuple[float, float]) -> dict:
    """Remark 3's lookup table: its error per size and interpolation, simulated runs and the per-call cost.

    Args:
        runner: the runner.
        exact_sampled_arrival: arrival time of the exact sampled law [s] (None if it never arrives).
        v_visited: lowest and highest velocity of the exact plan [m/s].
    """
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
    """The PTOS design of the chattering study: alpha, k2 [1/s], linear zone [m], k1 [1/s^2], damping ratio."""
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
