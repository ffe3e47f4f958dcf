"""One run-and-write sequence for every command: stage the outputs, run, compute the metrics once, print the
table, write the recording and the summary from those same metrics, rename the outputs into place."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..atomic import json_text, staged
from ..metrics import run_metrics
from ..result import RunResult
from ..scenario import Scenario
from ..summary import summary as default_summary
from ..summary import table as default_table


@dataclass(frozen=True)
class Outcome:
    """What a pipeline run produced: the run, its metrics (the ones the recording and summary show), the outputs
    written (None where not asked for) and the simulated run's wall time [s]."""

    result: RunResult
    metrics: dict
    rrd: Path | None
    summary: Path | None
    sim_seconds: float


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
) -> Outcome:
    """Run ``scenario`` and write its outputs; a run that fails, or cannot write one output, leaves none.

    Args:
        scenario: the run.
        rrd: recording path, or None for none.
        summary: JSON summary path, or None for none.
        mode: ``callback`` or ``batched`` (see :func:`tmc_mujoco.sim.run.run`).
        decimate: plot decimation of the recording.
        camera: add offscreen camera frames to the recording.
        tool_path: log the tool's 3D path in the recording.
        metric_options: arrival tolerances for :func:`~tmc_mujoco.metrics.run_metrics` (``tol_pos``, ``tol_vel``).
        make_table: the printed table from (result, metrics), or None to print none.
        make_summary: the summary dict from (result, metrics).
        out: text stream for the table (default stdout).
    """
    from ..sim.run import run

    out = sys.stdout if out is None else out
    rrd = None if rrd is None else Path(rrd)
    summary = None if summary is None else Path(summary)
    with staged(rrd, summary) as (rrd_tmp, summary_tmp):
        t0 = time.perf_counter()
        result = run(scenario, mode=mode)
        sim_seconds = time.perf_counter() - t0
        metrics = run_metrics(result, **(metric_options or {}))
        if make_table is not None:
            print(make_table(result, metrics), file=out)
        if rrd_tmp is not None:
            from ..viz.recording import write_rrd

            frames = None
            if camera:
                from ..sim.camera import render_frames

                frames = render_frames(result)
            write_rrd(result, rrd_tmp, metrics=metrics, decimate=decimate, camera_frames=frames, tool_path=tool_path)
        if summary_tmp is not None:
            summary_tmp.write_text(json_text(make_summary(result, metrics)))
    return Outcome(result, metrics, rrd, summary, sim_seconds)


def print_written(outcome: Outcome, out=None) -> None:
    """The closing lines naming what was written."""
    out = sys.stdout if out is None else out
    if outcome.rrd is not None:
        print(f"recording  {outcome.rrd}  ({outcome.rrd.stat().st_size / 1e6:.1f} MB)", file=out)
    if outcome.summary is not None:
        print(f"summary    {outcome.summary}", file=out)
