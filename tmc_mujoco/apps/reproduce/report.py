"""The whole reproduction: every study run, ``report.json`` and ``report.md`` written, the report returned."""

from __future__ import annotations

import contextlib
import math
import time
from pathlib import Path

import numpy as np

from ... import metrics
from ...atomic import atomic_path, check_outputs, json_text
from ...core.axis import AxisModel
from ...errors import InvalidParameter, MissingExtraError
from ...resources import models_dir
from .choices import (
    AGREE_REL,
    BAND,
    BL_DELTA,
    CHATTER_PERIODS,
    LQR_AGGRESSIVE_Q,
    LQR_AGGRESSIVE_R,
    LQR_Q,
    LQR_R,
    STEADY_WINDOW,
)
from .compare import comparisons
from .figures import require_plot_extra, write_figures
from .markdown import render_markdown
from .paper import (
    DISTURBANCE,
    HORIZON,
    MAX_HORIZON,
    MIN_HORIZON,
    MISMATCH,
    PAPER_REPORTED,
    REFERENCE,
    U_MAX,
    WINDOW,
    X0,
    A,
    B,
)
from .runner import Runner
from .studies import (
    chattering,
    designed_lqr_gains,
    hypotheses,
    lut_study,
    planned_runs,
    ptos_parameters,
    table1,
    table2,
)


def require_control_extra() -> None:
    """Raise :class:`MissingExtraError` (one line, naming the extra) unless scipy and python-control import."""
    try:
        import control  # noqa: F401
        import scipy.integrate  # noqa: F401
        import scipy.optimize  # noqa: F401
    except ImportError:
        raise MissingExtraError("reproduce needs scipy and python-control: pip install 'tmc_mujoco[control]'") from None


def check_horizon(horizon, name: str = "horizon") -> float:
    """``horizon`` as a float [s].

    Args:
        horizon: the simulated time of every run [s].
        name: what the error message calls it (the command line passes its flag).

    Raises:
        InvalidParameter: unless ``horizon`` is a finite number in [MIN_HORIZON, MAX_HORIZON] s (the tables cover
            0 < t < 8: a shorter run would report the moves it cut off as never arriving) and a whole number of
            ticks of every control period the studies use.
    """
    if isinstance(horizon, bool) or not isinstance(horizon, int | float):
        raise InvalidParameter(f"{name} must be a number of seconds, got {horizon!r}")
    h = float(horizon)
    if not (math.isfinite(h) and MIN_HORIZON <= h <= MAX_HORIZON):
        raise InvalidParameter(f"{name} must be finite and in [{MIN_HORIZON:g}, {MAX_HORIZON:g}] s (the tables "
                               f"cover 0 < t < {WINDOW[1]:g}), got {h!r}")
    periods = sorted({0.001, *CHATTER_PERIODS})
    if any(abs(h / p - round(h / p)) > 1e-9 for p in periods):
        raise InvalidParameter(f"{name} must be a whole number of ticks of every control period "
                               f"({', '.join(f'{p:g}' for p in periods)} s), got {h!r}")
    return h


def check_decimate(decimate, name: str = "decimate") -> int:
    """``decimate`` as an int >= 1, else :class:`InvalidParameter` (``name``: what the message calls it)."""
    if isinstance(decimate, bool) or not isinstance(decimate, int) or decimate < 1:
        raise InvalidParameter(f"{name} must be a whole number >= 1, got {decimate!r}")
    return decimate


def reproduce(out: Path | str = "out/reproduce", *, horizon: float = HORIZON, rrd: bool = True,
              chatter: bool = True, runs: dict | None = None, figures: bool = True, decimate: int = 1,
              progress: bool = False) -> dict:
    """Run everything, write ``report.json``, ``report.md``, the figures and the recordings; return the report dict.

    Args:
        out: output folder.
        horizon: simulated time of every run [s], in (0, MAX_HORIZON].
        rrd: write one recording per MuJoCo run, ``runs/<run>.rrd``.
        chatter: run the chattering study.
        runs: if a dict, it receives every MuJoCo run, ``{run name: RunResult}`` (a row's run name is the stem of
            its ``rrd``).
        figures: draw the paper's figures from the runs to ``figures/*.png`` (matplotlib, the ``plot`` extra),
            linked from ``report.md``; False: a report without figures, which says so in one line.
        decimate: keep every N-th tick in the recordings' plots (the tables and figures use every tick).
        progress: a progress bar on standard error, one step per run (only if it is a terminal).

    Raises:
        MissingExtraError: without scipy/python-control, or with ``figures`` and without matplotlib, before
            anything is written.
        InvalidParameter: for a bad ``horizon`` or ``decimate``, before anything is written.

    Every file is staged: the recordings, the figures and both reports are temporary files until the last figure is
    drawn, then renamed into place (``report.json`` last). An error or an interrupt (Ctrl-C, SIGTERM) removes them
    all, and the folders this call created: nothing of an unfinished reproduction is left.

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
    from ...progress import bar

    require_control_extra()
    if figures:
        require_plot_extra()
    horizon = check_horizon(horizon)
    decimate = check_decimate(decimate)
    out = Path(out)
    keep = runs if runs is not None else ({} if figures else None)
    check_outputs({name: out / name for name in ("report.json", "report.md")},
                  {"model": models_dir() / "paper_axis.xml"})
    with contextlib.ExitStack() as stage:
        # Entered first, renamed last: report.json appears only when everything else is in place; an output folder
        # that cannot be made fails here, before any run.
        json_tmp = stage.enter_context(atomic_path(out / "report.json"))
        md_tmp = stage.enter_context(atomic_path(out / "report.md"))
        with bar(planned_runs(chatter), "reproduce", enabled=progress, unit="run") as shown:
            runner = Runner(out, horizon, rrd, keep=keep, stage=stage, decimate=decimate, bar=shown)
            report = _run_studies(runner, horizon, chatter)
        drawn = write_figures(keep, out, stage) if figures else None
        json_tmp.write_text(json_text(report))
        md_tmp.write_text(render_markdown(report, drawn))
    return report


def _run_studies(runner: Runner, horizon: float, chatter: bool) -> dict:
    """Every study run through ``runner``: the report dict, with its comparisons and run time."""
    t_start = time.perf_counter()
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
        "settings": _settings(horizon),
    }
    report["comparisons"] = comparisons(report)
    report["runtime"] = {"runs": runner.runs, "simulation_seconds": runner.sim_seconds,
                         "total_seconds": time.perf_counter() - t_start}
    return report


def _settings(horizon: float) -> dict:
    """The report's ``settings``: the problem as simulated and the choices of this reproduction."""
    return {"model": "models/paper_axis.xml", "a": A, "b": B, "u_max": U_MAX, "x0": list(X0),
            "reference": [list(r) for r in REFERENCE], "horizon": float(horizon), "timestep": 0.001,
            "integrator": "RK4", "window": list(WINDOW), "settling_band": BAND,
            "arrival_tolerances": {"position": metrics.TOL_POS, "velocity": metrics.TOL_VEL},
            "agree_relative": AGREE_REL, "disturbance": {**DISTURBANCE, "interpretation":
            "an external force on the joint (MuJoCo qfrc_applied) of 2 N on the cart, in units of u "
            "(gear 1); the actuator's ctrlrange does not clip it"},
            "mismatch": MISMATCH, "lqr_designed": {"Q": list(LQR_Q), "R": LQR_R, "gains": list(designed_lqr_gains())},
            "lqr_designed_aggressive": {"Q": list(LQR_AGGRESSIVE_Q), "R": LQR_AGGRESSIVE_R, "gains": list(
                designed_lqr_gains(LQR_AGGRESSIVE_Q, LQR_AGGRESSIVE_R))},
            "boundary_layer_delta": BL_DELTA, "steady_state_window": STEADY_WINDOW}
