"""Table rows: one run (or one computation without MuJoCo) reduced to the figures the report shows.

A MuJoCo row is recomputed from its own :class:`~tmc_mujoco.result.RunResult` by
:func:`tmc_mujoco.metrics.move_metrics` (first move, window 0 < t < 8); the exact-plan and unbounded-ODE rows have
the same keys, with ``run`` and ``rrd`` None.
"""

from __future__ import annotations

import math

import numpy as np

from ... import metrics
from ...control import PAPER_EQ27_GAINS
from .choices import BAND, SIGNIFICANT_U, STEADY_WINDOW
from .paper import U_MAX, WINDOW, X0, A, B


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
