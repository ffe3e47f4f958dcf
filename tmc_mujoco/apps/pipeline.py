"""One run-and-write sequence for every command: stage the outputs, run, compute the metrics once, print the
table, write the recording and the summary from those same metrics, rename the outputs into place."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..atomic import check_outputs, json_text, staged
from ..errors import InvalidParameter
from ..metrics import run_metrics
from ..result import RunResult
from ..scenario import Scenario
from ..summary import summary as default_summary
from ..summary import table as default_table

_LABELS = ("recording", "summary", "plot", "trajectory")


@dataclass(frozen=True)
class Outcome:
    """What a pipeline run produced: the run, its metrics (the ones the recording and summary show), the outputs
    written (None where not asked for), the simulated run's wall time [s], and whether the summary went to standard
    output."""

    result: RunResult
    metrics: dict
    rrd: Path | None
    summary: Path | None
    sim_seconds: float
    summary_on_stdout: bool = False
    plot: Path | None = None
    trajectory: Path | None = None


def simulate_and_write(
    scenario: Scenario,
    *,
    rrd: Path | str | None = None,
    summary: Path | str | None = None,
    mode: str = "callback",
    decimate: int = 1,
    camera: bool = False,
    tool_path: bool = False,
    metric_options: dict | None = None,
    make_table: Callable[[RunResult, dict], str] | None = default_table,
    make_summary: Callable[[RunResult, dict], dict] = default_summary,
    out=None,
    labels: tuple[str, ...] = _LABELS,
    plot: Path | str | None = None,
    trajectory: Path | str | None = None,
    live=None,
    progress: bool = False,
    inputs: dict | None = None,
    run: Callable[..., RunResult] | None = None,
) -> Outcome:
    """Run ``scenario`` and write its outputs; a run that fails, or cannot write one output, leaves none.

    Args:
        scenario: the run.
        rrd: recording path, or None for none.
        summary: JSON summary path, ``"-"`` for standard output (the table then goes to standard error), or None.
        mode: ``callback`` or ``batched`` (see :func:`tmc_mujoco.sim.run.run`).
        decimate: plot decimation of the recording.
        camera: add offscreen camera frames to the recording.
        tool_path: log the tool's 3D path in the recording.
        metric_options: arrival tolerances for :func:`~tmc_mujoco.metrics.run_metrics` (``tol_pos``, ``tol_vel``).
        make_table: the printed table from (result, metrics), or None to print none.
        make_summary: the summary dict from (result, metrics).
        out: text stream for the table (default stdout).
        labels: how errors name the outputs (the CLI passes its flags): recording, summary, and optionally
            plot and trajectory.
        plot: figure path (``.png``, ``.svg``, ``.pdf``; :mod:`tmc_mujoco.viz.figures`, the ``plot`` extra), or
            None.
        trajectory: trajectory table path (``.csv``, ``.npz``, ``.parquet``; :mod:`tmc_mujoco.export`), or None.
        live: a :class:`~tmc_mujoco.viz.live.LiveSink` the recording is also streamed to, once the outputs are
            written, or None.
        progress: show a progress bar on standard error for the camera frames (if it is a terminal).
        inputs: other files the run was made from (label -> path, e.g. a sweep's SPEC), which no output may be.
        run: ``run(scenario, mode=MODE)`` -> the :class:`RunResult` (default: :func:`tmc_mujoco.sim.run.run`).

    Raises:
        OutputConflict: two outputs are the same file, or one is the scenario, its model or one of ``inputs``,
            before anything runs.
        InvalidParameter: an output path ending in a separator (it names a folder), before anything runs.
        MissingExtraError: a figure without matplotlib, Parquet without pandas/pyarrow, before anything runs.
        InvalidParameter: a figure or trajectory path of an unknown format, before anything runs.
    """
    if run is None:
        from ..sim.run import run

    to_stdout = summary is not None and str(summary) == "-"
    out = (sys.stderr if to_stdout else sys.stdout) if out is None else out
    read = {"model": scenario.model}
    if Path(scenario.source).is_file():
        read["scenario"] = scenario.source
    names = (*labels, *_LABELS[len(labels):])
    # The paths as given: Path() would drop a trailing '/' and let "notes.txt/" replace notes.txt.
    check_outputs(dict(zip(names, (rrd, summary, plot, trajectory), strict=True)), {**read, **(inputs or {})})
    rrd = None if rrd is None else Path(rrd)
    summary = None if summary is None or to_stdout else Path(summary)
    plot = None if plot is None else Path(plot)
    trajectory = None if trajectory is None else Path(trajectory)
    plot_fmt, table_fmt = _formats(plot, trajectory)
    with staged(rrd, summary, plot, trajectory) as (rrd_tmp, summary_tmp, plot_tmp, trajectory_tmp):
        t0 = time.perf_counter()
        result = run(scenario, mode=mode)
        sim_seconds = time.perf_counter() - t0
        metrics = run_metrics(result, **(metric_options or {}))
        frames = _camera_frames(result, camera, progress)
        if make_table is not None:
            print(make_table(result, metrics), file=out)
        _write_files(result, metrics, (rrd_tmp, plot_tmp, trajectory_tmp), (plot_fmt, table_fmt),
                     dict(decimate=decimate, camera_frames=frames, tool_path=tool_path))
        summary_text = json_text(make_summary(result, metrics)) if to_stdout or summary_tmp is not None else None
        if summary_tmp is not None:
            summary_tmp.write_text(summary_text)
    if to_stdout:
        sys.stdout.write(summary_text)
        sys.stdout.flush()
    if live is not None:  # after the files are in place: a web viewer serves until Ctrl-C
        live.send(result, metrics, decimate=decimate, camera_frames=frames(), tool_path=tool_path)
    return Outcome(result, metrics, rrd, summary, sim_seconds, to_stdout, plot, trajectory)


def _write_files(result: RunResult, metrics: dict, paths: tuple, formats: tuple, rec: dict) -> None:
    """The recording, the figure and the trajectory table, each where its (staged) path is not None."""
    rrd, plot, trajectory = paths
    if rrd is not None:
        from ..viz.recording import write_rrd

        write_rrd(result, rrd, metrics=metrics, decimate=rec["decimate"], camera_frames=rec["camera_frames"](),
                  tool_path=rec["tool_path"])
    if plot is not None:
        from ..viz.figures import write_figure

        write_figure(result, plot, metrics, fmt=formats[0], tool_path=rec["tool_path"])
    if trajectory is not None:
        from ..export import run_columns, write_table

        write_table(run_columns(result), trajectory, formats[1])


def _formats(plot: Path | None, trajectory: Path | None) -> tuple[str | None, str | None]:
    """The figure and table formats from the suffixes; a missing extra or an unknown suffix fails here, before
    the run."""
    plot_fmt = table_fmt = None
    if plot is not None:
        from ..viz.figures import figure_class, figure_format

        try:
            plot_fmt = figure_format(plot)
        except ValueError as exc:
            raise InvalidParameter(str(exc)) from None
        figure_class()
    if trajectory is not None:
        from ..export import trajectory_format

        table_fmt = trajectory_format(trajectory)
    return plot_fmt, table_fmt


def _camera_frames(result: RunResult, enabled: bool, progress: bool) -> Callable[[], tuple | None]:
    """The camera frames, rendered on first use only (the recording and the live stream share them)."""
    cache: list = []

    def frames():
        if not enabled:
            return None
        if not cache:
            from ..sim.camera import render_frames

            cache.append(render_frames(result, progress=progress))
        return cache[0]

    return frames


def print_written(outcome: Outcome, out=None) -> None:
    """The closing lines naming what was written (on standard error when the summary went to standard output)."""
    if out is None:
        out = sys.stderr if outcome.summary_on_stdout else sys.stdout
    if outcome.rrd is not None:
        print(f"recording  {outcome.rrd}  ({outcome.rrd.stat().st_size / 1e6:.1f} MB)", file=out)
    if outcome.summary is not None:
        print(f"summary    {outcome.summary}", file=out)
    if outcome.plot is not None:
        print(f"figure     {outcome.plot}", file=out)
    if outcome.trajectory is not None:
        print(f"trajectory {outcome.trajectory}", file=out)
