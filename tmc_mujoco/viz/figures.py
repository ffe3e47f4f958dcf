"""Static figures of a run (PNG, SVG, PDF): per axis the phase plane and the time responses. The only matplotlib
importer of the package; matplotlib is the optional ``plot`` extra.

matplotlib is used through its object-oriented API (``Figure`` with the Agg canvas), never through ``pyplot``: no
global figure state, no GUI backend chosen behind the caller's back, safe in worker processes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import MissingExtraError
from ..metrics import run_metrics
from ..result import AxisTrace, RunResult
from .curves import curve_velocities, move_indices, switching_curve

#: The file formats a figure is written in, by suffix (matplotlib's Agg, SVG and PDF backends).
FORMATS = ("png", "svg", "pdf")
_EXTRA = "pip install 'tmc_mujoco[plot]'"

# One color per signal, the same as the recording's plots (tab10).
_POSITION, _REFERENCE, _VELOCITY, _CONTROL, _CURVE, _SWITCH = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#d62728")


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


def run_figure(result: RunResult, metrics: dict | None = None, *, title: str | None = None):
    """One row per axis: the phase plane, position and reference, velocity, input.

    Args:
        result: the run; read are ``time`` (N,) [s] and per axis ``position`` [m], ``reference`` [m],
            ``velocity`` [m/s], ``control`` [units of u], the axis model and each move's plan.
        metrics: the run's :func:`~tmc_mujoco.metrics.run_metrics`; the measured arrival of each move is marked.
            If None, computed with the default tolerances.
        title: the figure's title (default: scenario and controller).

    Returns:
        A matplotlib ``Figure`` (not attached to pyplot).
    """
    Figure = figure_class()
    metrics = run_metrics(result) if metrics is None else metrics
    names = list(result.axes)
    fig = Figure(figsize=(15.0, 3.1 * len(names) + 0.6), layout="constrained")
    grid = fig.subplots(len(names), 4, squeeze=False, gridspec_kw={"width_ratios": [1.25, 1, 1, 1]})
    time = np.asarray(result.time, dtype=float)
    for row, name in zip(grid, names, strict=True):
        trace = result.axes[name]
        phase_panel(row[0], trace, time, title=f"{name}: phase plane")
        time_panels(row[1:], trace, time, metrics.get(name, []), name)
    fig.suptitle(title or f"{result.scenario}  (controller {result.controller}, "
                          f"control period {result.control_period * 1e3:g} ms)")
    return fig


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
            pts = switching_curve(trace, move.target, v)
            ax.plot(pts[:, 0], pts[:, 1], color=_CURVE, lw=1.0, ls="--", **lab)
            lab = {}
        sw = move.plan.switch_state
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
    (dotted) and measured arrival (solid grey) marked."""
    ax_x, ax_v, ax_u = axes
    ax_x.plot(time, trace.position, color=_POSITION, lw=1.2, label="x1")
    ax_x.step(time, trace.reference, where="post", color=_REFERENCE, lw=1.0, ls="--", label="reference")
    ax_x.set_ylabel("position [m]")
    ax_x.legend(fontsize=7, loc="best")
    ax_v.plot(time, trace.velocity, color=_VELOCITY, lw=1.2)
    ax_v.set_ylabel("velocity [m/s]")
    # The input is held for a control period: drawn as steps, so bang-bang reads as bang-bang.
    ax_u.step(time, trace.control, where="post", color=_CONTROL, lw=1.0)
    for bound in (trace.model.u_min, trace.model.u_max):
        ax_u.axhline(bound, color="0.5", lw=0.7, ls=":")
    ax_u.set_ylabel("input u [units of u]")
    for ax, what in ((ax_x, "position"), (ax_v, "velocity"), (ax_u, "input")):
        _mark_moves(ax, trace, move_metrics)
        ax.set_xlabel("time [s]")
        ax.set_title(f"{name}: {what}", fontsize=10)
        ax.set_xlim(time[0], time[-1])


def _mark_moves(ax, trace: AxisTrace, move_metrics) -> None:
    for move in trace.moves:
        if move.plan is not None and 0.0 < move.plan.switch_time < move.plan.duration:
            ax.axvline(move.t_start + move.plan.switch_time, color=_SWITCH, lw=0.7, ls=":")
        arrival = move_metrics[move.index].arrival_time if move.index < len(move_metrics) else None
        if arrival is not None:
            ax.axvline(move.t_start + arrival, color="0.6", lw=0.7)


def _span(values: np.ndarray, pad: float = 0.08) -> tuple[float, float]:
    """Limits around the finite ``values`` with a margin (never an empty interval)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    lo, hi = (float(v.min()), float(v.max())) if v.size else (-1.0, 1.0)
    d = max(hi - lo, 1e-6 * max(1.0, abs(lo), abs(hi)))
    return lo - pad * d, hi + pad * d


def write_figure(result: RunResult, path: Path | str, metrics: dict | None = None, *, fmt: str | None = None,
                 title: str | None = None) -> Path:
    """:func:`run_figure` written to ``path``; the format from ``fmt`` or else the suffix of ``path``."""
    fmt = fmt or figure_format(path)
    return save(run_figure(result, metrics, title=title), path, fmt)
