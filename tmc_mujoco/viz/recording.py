"""RunResult -> Rerun recording (.rrd): the stream, the atomic write, and the order in which the parts are logged.

What each entity holds: :mod:`tmc_mujoco.viz.entities` (the layout), :mod:`tmc_mujoco.viz.world` (``world/...``),
:mod:`tmc_mujoco.viz.blueprint` (the default blueprint shipped in the same file).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import warnings
from pathlib import Path

import numpy as np
import rerun as rr
from rerun.error_utils import RerunWarning

from ..atomic import atomic_path
from ..metrics import MoveMetrics, run_metrics
from ..result import RunResult
from .blueprint import default_blueprint
from .entities import decimated_indices, log_events, log_phase, log_plots
from .world import log_camera, log_world


def write_rrd(
    result: RunResult,
    path,
    *,
    decimate: int = 1,
    camera_frames: tuple[np.ndarray, np.ndarray] | None = None,
    application_id: str = "tmc_mujoco",
    recording_id: str | None = None,
    tool_path: bool = False,
    metrics: dict | None = None,
) -> Path:
    """Write ``result`` as a Rerun recording with a default blueprint; layout in :mod:`tmc_mujoco.viz.entities`.

    The recording shows what ``result`` and ``metrics`` hold and draws the switching curves from each move's plan;
    it neither steps the model nor measures the run again. The file appears atomically
    (:func:`~tmc_mujoco.atomic.atomic_path`): the temporary file beside ``path`` is created before anything is
    logged, synced to disk and renamed over ``path`` once complete; on any error it is removed and an existing
    ``path`` is left untouched.

    Args:
        result: the finished run. Read: ``time`` (N,) [s]; per axis of ``axes``, the signals ``position`` [m],
            ``reference`` [m], ``velocity`` [m/s], ``control`` [ctrl units above the hold value] and
            ``switching`` [m], each (N,), the axis ``model`` and the ``moves`` with their plans; ``body_names``,
            ``body_parents``, ``body_pos`` (N, nbody, 3) [m], ``body_quat`` (N, nbody, 4) w-x-y-z and ``geoms``;
            ``control_period`` [s]; and ``scenario``, ``model_path``, ``controller``, ``timestep``,
            ``control_period``, ``duration``, stored as the recording's ``run`` property.
        path: output file (str or path-like, ``.rrd`` by convention); missing parent folders are created. A
            stream such as ``/dev/null`` is written in place.
        decimate: keep every ``decimate``-th control tick in the plots and the phase plane (the last tick is
            always kept); an integer >= 1. Body poses are sent at about 100 Hz whatever ``decimate`` is.
        camera_frames: optional ``(times (K,) [s], images (K, H, W, 3) uint8 RGB)``, logged at ``world/camera``.
        application_id: Rerun application id.
        recording_id: Rerun recording id; random if None.
        tool_path: also log the tool's 3D path as a line strip (``world/gantry/tool_path``).
        metrics: the run's :func:`~tmc_mujoco.metrics.run_metrics`: axis name -> list of
            :class:`~tmc_mujoco.metrics.MoveMetrics` indexed by ``Move.index``, for every axis of ``result.axes``.
            Only ``arrival_time`` is read, so the events show the same arrivals as the table and the summary. If
            None, ``run_metrics(result)`` with its default tolerances.

    Returns:
        ``Path(path)``.

    Raises:
        ValueError: ``decimate`` < 1; camera frames of the wrong shape or dtype; ``metrics`` missing an axis or a
            move; a geom with a malformed size, pose or color; ``body_parents`` not a tree.
        RerunWarning: Rerun rejected a value (raised rather than written as a recording that lacks data).
        OSError: the output cannot be created, written (a full disk: ENOSPC) or replaced (the message names
            ``path``); nothing is left at ``path``.
    """
    decimate = int(decimate)
    if decimate < 1:
        raise ValueError(f"decimate must be >= 1, got {decimate}")
    camera_frames = checked_frames(camera_frames)
    if metrics is None:
        metrics = run_metrics(result)
    check_metrics(result, metrics)
    path = Path(path)
    with atomic_path(path) as tmp, _sink_errors(path, tmp):
        rec = rr.RecordingStream(application_id, recording_id=recording_id)
        try:
            rec.save(tmp)
            with warnings.catch_warnings():
                # Outside strict mode Rerun turns bad input into a warning and logs a partial archetype; a recording
                # that silently lacks data is a half-written file too, so make those warnings errors.
                warnings.simplefilter("error", RerunWarning)
                log_run(rec, result, metrics, decimate, camera_frames, tool_path)
            rec.flush()
        except BaseException:
            # Close the file sink before atomic_path removes the file, so nothing writes to it afterwards.
            with contextlib.suppress(Exception):  # the original error matters, not a failure to close
                rec.disconnect()
            raise
        # Closing the sink writes the footer; the file is complete only after this.
        rec.disconnect()
    return path


# Rerun reports a failed write as a RuntimeError: "... (os error 28)" when it sees the OS error, "File-writer thread
# shut down prematurely" when its writer thread died (a full disk mid-recording) and only the thread's end is seen.
_OS_ERROR = re.compile(r"os error (\d+)")
_WRITER_DIED = "File-writer thread"


@contextlib.contextmanager
def _sink_errors(path: Path, tmp: Path):
    """Rerun's file-sink failures as the OSError they are, naming ``path`` (the CLI prints one line for it)."""
    try:
        yield
    except RuntimeError as exc:
        msg = str(exc)
        m = _OS_ERROR.search(msg)
        if m:
            code = int(m.group(1))
        elif _WRITER_DIED in msg:
            code = errno.ENOSPC if _nearly_full(tmp) else errno.EIO
        else:
            raise
        raise OSError(code, os.strerror(code), str(path)) from exc


def _nearly_full(tmp: Path) -> bool:
    """True if the file system holding ``tmp`` has less than 1 MiB free (a writer dies before it is at 0)."""
    try:
        st = os.statvfs(tmp.parent)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < 2**20


def checked_frames(camera_frames) -> tuple[np.ndarray, np.ndarray] | None:
    """``(times (K,) float [s], images (K, H, W, 3) uint8)``, or None; a ValueError names what is wrong."""
    if camera_frames is None:
        return None
    cam_t, cam_img = (np.asarray(x) for x in camera_frames)
    if cam_img.ndim != 4 or cam_img.shape[-1] != 3 or cam_t.shape != cam_img.shape[:1]:
        raise ValueError(
            f"camera_frames must be (times (K,), images (K, H, W, 3)), got shapes {cam_t.shape} and {cam_img.shape}"
        )
    if cam_img.dtype != np.uint8:
        raise ValueError(f"camera images must be uint8 RGB, got dtype {cam_img.dtype}")
    return cam_t.astype(float), cam_img


def check_metrics(result: RunResult, metrics: dict[str, list[MoveMetrics]]) -> None:
    """Fail before any file is made if ``metrics`` lacks an axis or a move of ``result``."""
    for name, trace in result.axes.items():
        if name not in metrics:
            raise ValueError(f"metrics has no axis {name!r}; axes in metrics: {', '.join(map(str, metrics)) or 'none'}")
        n = len(metrics[name])
        missing = [m.index for m in trace.moves if not 0 <= m.index < n]
        if missing:
            raise ValueError(f"metrics of axis {name!r} have {n} moves, not moves {missing} of the result")


def log_run(
    rec: rr.RecordingStream, result: RunResult, metrics: dict, decimate: int, camera_frames, tool_path: bool
) -> None:
    """Everything in one stream: run properties, per axis the plots, phase plane and events, the world, the camera,
    and last the blueprint (made active and default, so a viewer opens on it)."""
    rec.send_recording_name(result.scenario or "tmc_mujoco run")
    rec.send_property(
        "run",
        rr.AnyValues(
            scenario=result.scenario,
            model_path=result.model_path,
            controller=result.controller,
            timestep=result.timestep,
            control_period=result.control_period,
            duration=result.duration,
        ),
    )
    time = np.asarray(result.time, dtype=float)
    idx = decimated_indices(time.size, decimate)
    for name, trace in result.axes.items():
        log_plots(rec, name, trace, time, idx)
        log_phase(rec, name, trace, time, idx)
        log_events(rec, name, trace, metrics[name])
    log_world(rec, result, tool_path)
    if result.path is not None:
        from .path import log_path

        log_path(rec, result, decimate)
    if camera_frames is not None:
        log_camera(rec, *camera_frames)
    rec.send_blueprint(default_blueprint(result, camera_frames is not None), make_active=True, make_default=True)
