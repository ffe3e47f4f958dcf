"""Trajectories as tables (CSV, NPZ, Parquet): a simulated run, or the open-loop plan of one axis.

Columns, one row per sample: ``time`` [s], then per axis ``{axis}.position`` [m], ``{axis}.velocity`` [m/s],
``{axis}.input`` [units of u, above the hold value], ``{axis}.reference`` [m] and ``{axis}.s`` [m] (the switching
function). A run has one row per control tick plus the final time; a plan (axis name ``x``) has the samples asked
for, from 0 to T* inclusive. CSV values are written with 17 significant digits, so they read back bitwise.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .core.axis import MinTimePlan
from .errors import InvalidParameter, MissingExtraError
from .result import RunResult

#: Suffix -> format.
FORMATS = {".csv": "csv", ".npz": "npz", ".parquet": "parquet"}
SIGNALS = ("position", "velocity", "input", "reference", "s")


def trajectory_format(path: Path | str) -> str:
    """The table format of ``path`` from its suffix.

    Raises:
        InvalidParameter: an unknown suffix (the message lists the known ones).
        MissingExtraError: ``.parquet`` without pandas and pyarrow (the ``sweep`` extra).
    """
    fmt = FORMATS.get(Path(path).suffix.lower())
    if fmt is None:
        raise InvalidParameter(f"trajectory {str(path)!r}: unknown format {Path(path).suffix or '(no suffix)'!r}; "
                               f"formats: {', '.join(FORMATS)}")
    if fmt == "parquet":
        _pandas()
    return fmt


def _pandas():
    try:
        import pandas
        import pyarrow  # noqa: F401  (pandas needs it for Parquet; fail here, before any run)
    except ImportError:
        raise MissingExtraError("Parquet needs pandas and pyarrow: pip install 'tmc_mujoco[sweep]'") from None
    return pandas


def run_columns(result: RunResult) -> dict[str, np.ndarray]:
    """The columns of a run (see the module docstring), each of shape (N,), in a fixed order."""
    cols = {"time": np.asarray(result.time, dtype=float)}
    for name, tr in result.axes.items():
        for signal, values in zip(SIGNALS, (tr.position, tr.velocity, tr.control, tr.reference, tr.switching),
                                  strict=True):
            cols[f"{name}.{signal}"] = np.asarray(values, dtype=float)
    return cols


def plan_columns(plan: MinTimePlan, samples: int, name: str = "x") -> dict[str, np.ndarray]:
    """``samples`` (>= 2) evenly spaced samples of the open-loop ``plan`` from 0 to its duration T* [s].

    Position and velocity are the plan's exact arcs (:meth:`MinTimePlan.state_at`), the input
    :meth:`MinTimePlan.control_at` (the hold input 0 at T*), ``s`` the axis's switching function there.

    Raises:
        InvalidParameter: ``samples`` < 2.
    """
    if int(samples) != samples or samples < 2:
        raise InvalidParameter(f"samples must be an integer >= 2, got {samples!r}")
    t = np.linspace(0.0, plan.duration, int(samples))
    state = plan.state_at(t)
    x1, x2 = state[:, 0], state[:, 1]
    return {
        "time": t,
        f"{name}.position": x1,
        f"{name}.velocity": x2,
        f"{name}.input": np.asarray(plan.control_at(t), dtype=float),
        f"{name}.reference": np.full_like(t, plan.target),
        f"{name}.s": np.asarray(plan.axis.switching_function(x1, x2, plan.target), dtype=float),
    }


def write_table(columns: dict[str, np.ndarray], path: Path | str, fmt: str | None = None) -> Path:
    """Write ``columns`` (name -> (N,) array) to ``path``; the format ``fmt`` or else from the suffix.

    ``fmt`` is given separately so a staged temporary name (whose suffix is not the output's) can be written.
    ``path`` is opened once, so it may be a FIFO.
    """
    fmt = fmt or trajectory_format(path)
    path = Path(path)
    if fmt == "csv":
        data = np.column_stack(list(columns.values()))
        # np.savetxt given a name opens it twice (an empty write first): a FIFO's reader would see only that.
        with open(path, "w") as f:
            np.savetxt(f, data, delimiter=",", fmt="%.17g", header=",".join(columns), comments="")
    elif fmt == "npz":
        buf = io.BytesIO()  # np.savez appends ".npz" to a name that lacks it: write through a buffer instead
        np.savez(buf, **columns)
        path.write_bytes(buf.getvalue())
    elif fmt == "parquet":
        _pandas().DataFrame(columns).to_parquet(path, engine="pyarrow", index=False)
    else:
        raise InvalidParameter(f"unknown trajectory format {fmt!r}; formats: {', '.join(FORMATS.values())}")
    return path
