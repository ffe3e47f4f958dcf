"""Static figures (PNG, SVG, PDF): of a run, per axis the phase plane and the time responses; of several runs of one
axis, the paper's figures as ``reproduce`` redraws them. The only matplotlib importer of the package; matplotlib is
the optional ``plot`` extra.

matplotlib is used through its object-oriented API (``Figure`` with the Agg canvas), never through ``pyplot``: no
global figure state, no GUI backend chosen behind the caller's back, safe in worker processes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core import planner
from ..errors import MissingExtraError
from ..metrics import run_metrics, sign_changes
from ..result import AxisTrace, RunResult
from .curves import curve_velocities, move_indices, switching_curve

#: The file formats a figure is written in, by suffix (matplotlib's Agg, SVG and PDF backends).
FORMATS = ("png", "svg", "pdf")
_EXTRA = "pip install 'tmc_mujoco[plot]'"

# One color per signal, the same as the recording's plots (tab10).
_POSITION, _REFERENCE, _VELOCITY, _CONTROL, _CURVE, _SWITCH = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#d62728")
_DISTURBANCE = "#8c564b"


def figure_class():
    """matplotlib's ``Figure``; a :class:`MissingExtraError` naming the ``plot`` extra if matplotlib is absent."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise MissingExtraError(f"figures need matplotlib: {_EXTRA}") from None
    return Figure


def figure_format(path: Path | str) -> str:
    """The format of a figure file from its suffix (``.png``, ``.svg``, ``.pdf``).

    Raises:
        ValueError: another suffix (the message lists the formats).
    """
    fmt = Path(path).suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(f"figure {str(path)!r}: unknown format {Path(path).suffix or '(no suffix)'!r}; "
                         f"formats: {', '.join('.' + f for f in FORMATS)}")
    return fmt


def save(fig, path: Path | str, fmt: str, dpi: float = 110.0) -> Path:
    """Write ``fig`` to ``path`` in format ``fmt`` (given separately, so a staged temporary name can be written).

    PNG metadata carry no software version or date, so the same figure gives the same bytes on every run.
    """
    metadata = {"Software": None} if fmt == "png" else ({"Date": None} if fmt == "svg" else {"CreationDate": None})
    fig.savefig(path, format=fmt, dpi=dpi, metadata=metadata)
    return Path(path)


def run_figure(result: RunResult, metrics: dict | None = None, *, title: str | None = None, tool_path: bool = False):
    """One row per axis: the phase plane, position and reference, velocity, input; with ``tool_path`` a last row
    with the tool's path in the plane of the first two axes and of the first and the third.

    Args:
        result: the run; read are ``time`` (N,) [s] and per axis ``position`` [m], ``reference`` [m],
            ``velocity`` [m/s], ``control`` [units of u], ``disturbance`` [units of u], the axis model and each
            move's plan.
        metrics: the run's :func:`~tmc_mujoco.metrics.run_metrics`; the measured arrival of each move is marked.
            If None, computed with the default tolerances.
        title: the figure's title (default: scenario and controller).
        tool_path: add the tool-path row (``move``; a run with at least two axes). On a Cartesian gantry the axes'
            positions are the tool's displacement from its home, so the path is drawn in axis coordinates.

    Returns:
        A matplotlib ``Figure`` (not attached to pyplot).
    """
    Figure = figure_class()
    metrics = run_metrics(result) if metrics is None else metrics
    names = list(result.axes)
    extra = int(tool_path and len(names) >= 2)
    fig = Figure(figsize=(15.0, 3.1 * (len(names) + extra) + 0.6), layout="constrained")
    grid = fig.subplots(len(names) + extra, 4, squeeze=False, gridspec_kw={"width_ratios": [1.25, 1, 1, 1]})
    time = np.asarray(result.time, dtype=float)
    for row, name in zip(grid, names, strict=False):
        trace = result.axes[name]
        phase_panel(row[0], trace, time, title=f"{name}: phase plane")
        time_panels(row[1:], trace, time, metrics.get(name, []), name)
    if extra:
        tool_path_panels(grid[-1], result)
    fig.suptitle(title or f"{result.scenario}  (controller {result.controller}, "
                          f"control period {result.control_period * 1e3:g} ms)")
    return fig


def tool_path_panels(row, result: RunResult) -> None:
    """The tool's path through the axes' positions: the first against the second axis, and against the third if
    there is one; start, each set-point and the end marked. Unused panels of ``row`` are hidden."""
    traces = list(result.axes.values())
    pairs = [(0, 1)] + ([(0, 2)] if len(traces) >= 3 else [])
    for ax, (i, j) in zip(row, pairs, strict=False):
        xi, xj = np.asarray(traces[i].position, dtype=float), np.asarray(traces[j].position, dtype=float)
        ax.plot(xi, xj, color=_POSITION, lw=1.2, label="tool path")
        ax.plot(xi[:1], xj[:1], "o", color=_POSITION, ms=5, label="start")
        ri, rj = np.asarray(traces[i].reference, dtype=float), np.asarray(traces[j].reference, dtype=float)
        change = np.flatnonzero((np.diff(ri) != 0.0) | (np.diff(rj) != 0.0)) + 1
        keep = np.concatenate([[0], change])
        ax.plot(ri[keep], rj[keep], "*", color=_REFERENCE, ms=9, ls="none", label="set-point")
        ax.set_xlabel(f"{traces[i].name} [m]")
        ax.set_ylabel(f"{traces[j].name} [m]")
        ax.set_title(f"tool path: {traces[i].name}-{traces[j].name}", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=7, loc="best")
    for ax in row[len(pairs):]:
        ax.set_visible(False)


def phase_panel(ax, trace: AxisTrace, time: np.ndarray, *, title: str = "phase plane") -> None:
    """The path (x1, x2), and per planned move its switching curve through (target, 0), switch point and target."""
    x1 = np.asarray(trace.position, dtype=float)
    x2 = np.asarray(trace.velocity, dtype=float)
    ax.plot(x1, x2, color=_POSITION, lw=1.2, label="trajectory")
    ax.plot(x1[:1], x2[:1], "o", color=_POSITION, ms=5, label="start")
    labelled = False
    for move in trace.moves:
        mi = move_indices(time, move)
        if mi.size == 0 or move.plan is None:
            continue
        lab = {} if labelled else {"label": "switching curve"}
        for v in curve_velocities(trace, x2[mi]):
            pts = switching_curve(trace, move.target, v, move.executed.axis)
            ax.plot(pts[:, 0], pts[:, 1], color=_CURVE, lw=1.0, ls="--", **lab)
            lab = {}
        sw = move.executed.switch_state
        ax.plot([sw[0]], [sw[1]], "D", color=_SWITCH, ms=5, **({} if labelled else {"label": "switch (plan)"}))
        ax.plot([move.target], [0.0], "*", color=_REFERENCE, ms=9, **({} if labelled else {"label": "target"}))
        labelled = True
    lo, hi = _span(x2)
    ax.set_ylim(lo, hi)  # the curves run off toward the band's edges: frame the states the run visits
    ax.set_xlim(*_span(np.concatenate([x1, [m.target for m in trace.moves]])))
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("x1 [m]")
    ax.set_ylabel("x2 [m/s]")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="best")


def time_panels(axes, trace: AxisTrace, time: np.ndarray, move_metrics, name: str) -> None:
    """Position and reference, velocity, and the input with its bounds, against time; each move's planned switch
    (dotted) and measured arrival (solid grey) marked, and the disturbances shaded; every mark in the legend."""
    ax_x, ax_v, ax_u = axes
    ax_x.plot(time, trace.position, color=_POSITION, lw=1.2, label="x1")
    ax_x.step(time, trace.reference, where="post", color=_REFERENCE, lw=1.0, ls="--", label="reference")
    ax_x.set_ylabel("position [m]")
    ax_v.plot(time, trace.velocity, color=_VELOCITY, lw=1.2, label="x2")
    ax_v.set_ylabel("velocity [m/s]")
    # The input is held for a control period: drawn as steps, so bang-bang reads as bang-bang.
    ax_u.step(time, trace.control, where="post", color=_CONTROL, lw=1.0, label="u")
    for k, bound in enumerate((trace.model.u_min, trace.model.u_max)):
        ax_u.axhline(bound, color="0.5", lw=0.7, ls=":", **({} if k else {"label": "bounds"}))
    ax_u.set_ylabel("input u [units of u]")
    for ax, what in ((ax_x, "position"), (ax_v, "velocity"), (ax_u, "input")):
        _mark_moves(ax, trace, move_metrics)
        _mark_disturbances(ax, trace, time)
        ax.set_xlabel("time [s]")
        ax.set_title(f"{name}: {what}", fontsize=10)
        ax.set_xlim(time[0], time[-1])
        ax.legend(fontsize=7, loc="best")


def _mark_moves(ax, trace: AxisTrace, move_metrics) -> None:
    switch, arrived = {"label": "switch (plan)"}, {"label": "arrival (measured)"}
    for move in trace.moves:
        ran = move.executed
        if ran is not None and 0.0 < ran.switch_time < ran.duration:
            ax.axvline(move.t_start + move.delay + ran.switch_time, color=_SWITCH, lw=0.7, ls=":", **switch)
            switch = {}
        arrival = move_metrics[move.index].arrival_time if move.index < len(move_metrics) else None
        if arrival is not None:
            ax.axvline(move.t_start + arrival, color="0.6", lw=0.7, **arrived)
            arrived = {}


def disturbance_intervals(trace: AxisTrace, time: np.ndarray) -> list[tuple[float, float]]:
    """The ``[start, stop)`` intervals [s] during which the axis's disturbance is nonzero (held per tick)."""
    on = np.asarray(trace.disturbance, dtype=float) != 0.0
    edges = np.flatnonzero(np.diff(np.concatenate([[False], on, [False]]).astype(int)))
    return [(float(time[a]), float(time[min(b, time.size - 1)])) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _mark_disturbances(ax, trace: AxisTrace, time: np.ndarray) -> None:
    label = {"label": "disturbance"}
    for start, stop in disturbance_intervals(trace, time):
        ax.axvspan(start, stop, color=_DISTURBANCE, alpha=0.15, lw=0, **label)
        label = {}


def _span(values: np.ndarray, pad: float = 0.08) -> tuple[float, float]:
    """Limits around the finite ``values`` with a margin (never an empty interval)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    lo, hi = (float(v.min()), float(v.max())) if v.size else (-1.0, 1.0)
    d = max(hi - lo, 1e-6 * max(1.0, abs(lo), abs(hi)))
    return lo - pad * d, hi + pad * d


def write_figure(result: RunResult, path: Path | str, metrics: dict | None = None, *, fmt: str | None = None,
                 title: str | None = None, tool_path: bool = False) -> Path:
    """:func:`run_figure` written to ``path``; the format from ``fmt`` or else the suffix of ``path``."""
    fmt = fmt or figure_format(path)
    return save(run_figure(result, metrics, title=title, tool_path=tool_path), path, fmt)


# --- the paper's figures, redrawn from runs of one axis (``reproduce``) ----------------------------------------------
# Each takes RunResults keyed by a legend label and draws their first axis; the caller chooses the runs, so these
# know nothing of the reproduction's study names.
_CYCLE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")


def _first_axis(result: RunResult) -> AxisTrace:
    return next(iter(result.axes.values()))


def _in_window(time: np.ndarray, window: tuple[float, float] | None) -> np.ndarray:
    """Mask of the samples in ``[start, stop)`` [s] (all if None): the tick at ``stop`` is the next move's first,
    where the reference and the input jump, so it is left out (1e-9 s of slack for the ticks' rounding)."""
    if window is None:
        return np.ones(time.shape, dtype=bool)
    return (time >= window[0] - 1e-9) & (time < window[1] - 1e-9)


def truncated_curve(trace: AxisTrace, target: float, v: np.ndarray) -> np.ndarray:
    """The series-truncated switching curve (the paper's eq. 21 for ``|a| << 1``) through ``(target, 0)``.

    Truncating ``log(1 + z)`` after its quadratic term leaves the curve of the same bounds with ``a = 0``, so it is
    the planner's curve at ``a = 0``: ``x1 = target + x2**2 / (2 A)``, ``A`` the braking acceleration of the branch.

    Returns:
        Points ``(x1 [m], x2 [m/s])``, shape (M, 2).
    """
    m = trace.model
    x1 = target + planner.curve_position(0.0, m.acc_pos, m.acc_neg, np.asarray(v, dtype=float))
    return np.stack([x1, np.asarray(v, dtype=float)], axis=-1)


def phase_portrait_figure(runs: dict[str, RunResult], *, window: tuple[float, float] | None = None,
                          title: str | None = None):
    """The paper's phase portrait (Fig. 6) with the exact and the series-truncated switching curves (Fig. 3, eq. 21).

    Left: each run's path (x1, x2) inside ``window``, both curves through the first move's target, the planned
    switch point, start and target. Right: the exact curve minus the truncated one against x2, the error the
    truncation introduces.

    Args:
        runs: legend label -> run; the first run's first move gives the curves, switch point and target.
        window: the time interval drawn [s] (default: the whole run).
        title: the figure's title.
    """
    Figure = figure_class()
    fig = Figure(figsize=(13.0, 5.2), layout="constrained")
    ax, ax_err = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.6, 1]})
    first = _first_axis(next(iter(runs.values())))
    move = first.moves[0]
    xs, vs = [], []
    for i, (color, (label, result)) in enumerate(zip(_CYCLE, runs.items(), strict=False)):
        trace = _first_axis(result)
        keep = _in_window(np.asarray(result.time, dtype=float), window)
        x1, x2 = np.asarray(trace.position)[keep], np.asarray(trace.velocity)[keep]
        # Laws that share the first arc overlap: the first run is drawn on top, the others dashed beneath it.
        ax.plot(x1, x2, color=color, lw=1.6 if i == 0 else 1.2, ls="-" if i == 0 else (0, (5, 2 + i)),
                zorder=3 if i == 0 else 2, label=label)
        xs.append(x1)
        vs.append(x2)
    v_all = np.concatenate(vs)
    for i, v in enumerate(curve_velocities(first, v_all)):
        exact = switching_curve(first, move.target, v)
        trunc = truncated_curve(first, move.target, v)
        ax.plot(exact[:, 0], exact[:, 1], color=_CURVE, lw=1.0, ls="--", **({"label": "exact curve (23)"}
                                                                             if i == 0 else {}))
        ax.plot(trunc[:, 0], trunc[:, 1], color="0.35", lw=1.0, ls=":", **({"label": "truncated series (21)"}
                                                                            if i == 0 else {}))
        # Over the velocities the runs visit only: toward the edge of an unstable axis's band the exact curve
        # runs off to infinity and the error with it.
        seen = (v >= v_all.min()) & (v <= v_all.max())
        ax_err.plot(v[seen], exact[seen, 0] - trunc[seen, 0], color=_CURVE, lw=1.2)
    ax.plot([move.x0[0]], [move.x0[1]], "o", color="k", ms=5, label="start")
    if move.plan is not None:
        sw = move.plan.switch_state
        ax.plot([sw[0]], [sw[1]], "D", color=_SWITCH, ms=5, label="switch (exact plan)")
    ax.plot([move.target], [0.0], "*", color=_REFERENCE, ms=10, label="target")
    ax.set_xlim(*_span(np.concatenate([*xs, [move.target]])))
    ax.set_ylim(*_span(np.concatenate(vs)))
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("x1 [m]")
    ax.set_ylabel("x2 [m/s]")
    ax.set_title("phase plane", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    ax_err.axhline(0.0, color="0.7", lw=0.6)
    ax_err.set_xlabel("x2 [m/s] (the velocities visited)")
    ax_err.set_ylabel("exact − truncated curve, x1 [m]")
    ax_err.set_title("error of the series truncation", fontsize=10)
    fig.suptitle(title or "phase portrait")
    return fig


def responses_figure(runs: dict[str, RunResult], *, window: tuple[float, float] | None = None,
                     title: str | None = None):
    """State and input responses (the paper's Figs. 4, 5 and 7): output with the reference, velocity, input u and
    switching function s against time, one line per run; the first run's planned minimum time is marked.

    Args:
        runs: legend label -> run (first axis of each).
        window: the time interval drawn [s] (default: the whole run).
        title: the figure's title.
    """
    Figure = figure_class()
    fig = Figure(figsize=(12.0, 10.0), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for i, (color, (label, result)) in enumerate(zip(_CYCLE, runs.items(), strict=False)):
        trace = _first_axis(result)
        t = np.asarray(result.time, dtype=float)
        keep = _in_window(t, window)
        if i == 0:
            axes[0].step(t[keep], np.asarray(trace.reference)[keep], where="post", color="0.4", lw=1.0, ls="--",
                         label="reference")
            move = trace.moves[0]
            if move.plan is not None:
                for ax in axes:
                    ax.axvline(move.t_start + move.plan.duration, color="0.6", lw=0.7, ls=":")
        axes[0].plot(t[keep], np.asarray(trace.position)[keep], color=color, lw=1.2, label=label)
        axes[1].plot(t[keep], np.asarray(trace.velocity)[keep], color=color, lw=1.2)
        axes[2].step(t[keep], np.asarray(trace.control)[keep], where="post", color=color, lw=1.0)
        axes[3].plot(t[keep], np.asarray(trace.switching)[keep], color=color, lw=1.0)
    for ax, label in zip(axes, ("output x1 [m]", "velocity x2 [m/s]", "input u [units of u]",
                                "switching function s [m]"), strict=True):
        ax.set_ylabel(label)
        ax.axhline(0.0, color="0.85", lw=0.6)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time [s]  (dotted: the exact minimum time of the first move)")
    fig.suptitle(title or "responses")
    return fig


def chattering_figure(runs: dict[str, dict[float, RunResult]], *, window: tuple[float, float] | None = None,
                      title: str | None = None):
    """The input u(t) of each law (rows) at each control period (columns), titled with its sign changes in
    ``window``: chattering reads as a filled band.

    Args:
        runs: law label -> {control period [s]: run}.
        window: the time interval drawn and counted [s] (default: the whole run).
        title: the figure's title.
    """
    Figure = figure_class()
    periods = sorted({p for by_period in runs.values() for p in by_period})
    fig = Figure(figsize=(4.3 * len(periods), 1.55 * len(runs) + 0.8), layout="constrained")
    grid = fig.subplots(len(runs), len(periods), squeeze=False, sharex=True, sharey=True)
    for row, (label, by_period) in zip(grid, runs.items(), strict=True):
        for ax, period in zip(row, periods, strict=True):
            result = by_period.get(period)
            if result is None:
                ax.set_visible(False)
                continue
            trace = _first_axis(result)
            t = np.asarray(result.time, dtype=float)
            # The last sample is the final time, not a held input (as in the tables' counts).
            keep = _in_window(t, window) & (np.arange(t.size) < t.size - 1)
            u = np.asarray(trace.control)[keep]
            ax.step(t[keep], u, where="post", color=_CONTROL, lw=0.6)
            ax.set_title(f"{label}, {period * 1e3:g} ms: {sign_changes(u)} sign changes", fontsize=8)
    for ax in grid[:, 0]:
        ax.set_ylabel("u")
    for ax in grid[-1, :]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title or "chattering")
    return fig


def robustness_figure(groups: dict[str, dict[str, RunResult]], *, shade: tuple[float, float] | None = None,
                      window: tuple[float, float] | None = None, title: str | None = None):
    """Output and input under disturbance and model error (the paper's Figs. 8 and 9): one column per law, one
    line per case, the disturbance interval shaded.

    Args:
        groups: law label -> {case label: run}; the first two cases are drawn solid, the others dashed.
        shade: the interval the disturbance acts on [s], or None.
        window: the time interval drawn [s] (default: the whole run).
        title: the figure's title.
    """
    Figure = figure_class()
    fig = Figure(figsize=(6.5 * len(groups), 7.0), layout="constrained")
    grid = fig.subplots(2, len(groups), squeeze=False, sharex=True)
    for col, (law, cases) in enumerate(groups.items()):
        ax_x, ax_u = grid[:, col]
        for i, (color, (case, result)) in enumerate(zip(_CYCLE, cases.items(), strict=False)):
            trace = _first_axis(result)
            t = np.asarray(result.time, dtype=float)
            keep = _in_window(t, window)
            if i == 0:
                ax_x.step(t[keep], np.asarray(trace.reference)[keep], where="post", color="0.4", lw=1.0, ls="--",
                          label="reference")
            # The first two cases solid on top, the others dashed beneath: where a case coincides with one of them
            # (a disturbance acting after arrival), the dashed line hides instead of the solid one.
            style = {"lw": 1.4, "zorder": 3} if i < 2 else {"lw": 1.0, "ls": (0, (4, 2)), "zorder": 2}
            ax_x.plot(t[keep], np.asarray(trace.position)[keep], color=color, label=case, **style)
            ax_u.step(t[keep], np.asarray(trace.control)[keep], where="post", color=color, label=case,
                      **{**style, "lw": style["lw"] * 0.7})
        for ax in (ax_x, ax_u):
            if shade is not None:
                ax.axvspan(*shade, color="0.9", zorder=0)
        ax_x.set_title(f"{law}: output", fontsize=10)
        ax_u.set_title(f"{law}: input", fontsize=10)
        ax_x.set_ylabel("output x1 [m]")
        ax_u.set_ylabel("input u [units of u]")
        ax_u.set_xlabel("time [s]" + ("  (grey: the disturbance)" if shade is not None else ""))
        ax_x.legend(fontsize=8, loc="best")
    fig.suptitle(title or "robustness")
    return fig
