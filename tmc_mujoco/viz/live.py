"""Live viewing: the same recording :func:`~tmc_mujoco.viz.recording.write_rrd` writes, streamed to a Rerun viewer.

Three sinks, as in rerun's own example scripts (``rr.script_add_args``): ``spawn`` starts a native viewer and
streams to it, ``connect`` streams to a running viewer or gRPC proxy (``rerun+http://HOST:PORT/proxy``, default
the local viewer), ``serve-web`` hosts a gRPC server and a web viewer in this process, which serves until Ctrl-C.

The run is streamed once it is finished, not from inside the control callback: one stream of whole columns
(``send_columns``) costs far less than a ``log`` call per signal per tick, and the callback stays as cheap as a run
without a viewer (measured in the README, section "Live viewing").
"""

from __future__ import annotations

import os
import shutil
import socket
import sys
import time
import warnings
from dataclasses import dataclass
from urllib.parse import urlsplit

import rerun as rr
from rerun.error_utils import RerunWarning

from ..errors import InvalidParameter, TmcError
from ..result import RunResult
from .recording import check_metrics, checked_frames, log_run

#: The sink kinds.
KINDS = ("spawn", "connect", "serve-web")
#: The local viewer's default gRPC proxy (``rerun`` listens on port 9876).
DEFAULT_URL = "rerun+http://127.0.0.1:9876/proxy"
_URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


def proxy_url(url: str | int | None) -> str:
    """A viewer's gRPC proxy address from a URL, a port number, or None (the local default viewer).

    Raises:
        InvalidParameter: a URL of another scheme, or a port outside 1..65535.
    """
    if url is None:
        return DEFAULT_URL
    text = str(url).strip()
    if text.isdigit():
        port = int(text)
        if not 0 < port < 65536:
            raise InvalidParameter(f"viewer port must be in 1..65535, got {port}")
        return f"rerun+http://127.0.0.1:{port}/proxy"
    if not text.startswith(_URL_SCHEMES):
        raise InvalidParameter(f"viewer URL {text!r} must start with {', '.join(_URL_SCHEMES)} (or be a port number)")
    return text


def viewer_address(url: str) -> tuple[str, int]:
    """The ``(host, port)`` of a viewer's proxy URL (:func:`proxy_url`); port 9876 where the URL names none."""
    parts = urlsplit("http://" + proxy_url(url).split("://", 1)[1])
    try:
        port = parts.port
    except ValueError:
        raise InvalidParameter(f"viewer URL {url!r} has no valid port") from None
    return parts.hostname or "127.0.0.1", port or 9876


@dataclass(frozen=True)
class LiveSink:
    """Where :meth:`send` streams a run.

    Attributes:
        kind: one of :data:`KINDS`.
        url: for ``connect``, the viewer's proxy (see :func:`proxy_url`); ignored otherwise.
        port: for ``spawn``, the viewer's port.
        flush_timeout: how long [s] to wait for the data to leave this process before closing the stream.
        serve_forever: for ``serve-web``, block until Ctrl-C after sending (False in tests).
    """

    kind: str
    url: str | None = None
    port: int = 9876
    flush_timeout: float = 30.0
    serve_forever: bool = True

    def __post_init__(self):
        if self.kind not in KINDS:
            raise InvalidParameter(f"unknown live sink {self.kind!r}; sinks: {', '.join(KINDS)}")

    def check(self, timeout: float = 2.0) -> None:
        """Refuse a sink that cannot work, before anything runs: ``connect`` to a host and port where nothing
        accepts a connection (a TCP connect of at most ``timeout`` seconds), ``spawn`` without the ``rerun`` viewer
        on the PATH or, on Linux, without a display. Rerun itself would retry for seconds, print its own log lines,
        then fail after the run.

        Raises:
            InvalidParameter: the sink cannot reach a viewer; the message says what is missing.
        """
        if self.kind == "spawn":
            if shutil.which("rerun") is None:
                raise InvalidParameter("spawning a viewer needs the 'rerun' executable on the PATH (rerun-sdk installs "
                                       "it next to Python); write a recording (--rrd) or use --serve-web")
            display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
            if sys.platform.startswith("linux") and not display:
                raise InvalidParameter("spawning a viewer needs a display (neither DISPLAY nor WAYLAND_DISPLAY is "
                                       "set); write a recording (--rrd) or use --serve-web")
        elif self.kind == "connect":
            url = proxy_url(self.url)
            host, port = viewer_address(url)
            try:
                socket.create_connection((host, port), timeout=timeout).close()
            except OSError as exc:
                raise InvalidParameter(f"no Rerun viewer at {url} ({exc.strerror or exc}): start one (rerun) or "
                                       "give its address") from None

    def send(self, result: RunResult, metrics: dict, *, decimate: int = 1, camera_frames=None,
             tool_path: bool = False, application_id: str = "tmc_mujoco", out=None) -> None:
        """Stream ``result`` (and its ``metrics``) to the sink with the recording's layout and blueprint.

        Args: as :func:`~tmc_mujoco.viz.recording.write_rrd`; ``out`` receives the line naming where the web
        viewer is served (default standard error).

        Raises:
            ValueError: as ``write_rrd`` (checked before anything is sent).
            RerunWarning: Rerun rejected a value.
            TmcError: the stream failed (the viewer went away, or never started).
        """
        decimate = int(decimate)
        if decimate < 1:
            raise ValueError(f"decimate must be >= 1, got {decimate}")
        camera_frames = checked_frames(camera_frames)
        check_metrics(result, metrics)
        rec = rr.RecordingStream(application_id)
        try:
            try:
                served = self._open(rec)
                with warnings.catch_warnings():
                    warnings.simplefilter("error", RerunWarning)
                    log_run(rec, result, metrics, decimate, camera_frames, tool_path)
                rec.flush(timeout_sec=self.flush_timeout)
            except RuntimeError as exc:  # the viewer went away after check(), or never started
                raise TmcError(f"streaming to the viewer failed: {str(exc).splitlines()[0]}") from None
            if served is not None:
                print(f"web viewer  {served}  (Ctrl-C to stop serving)", file=out or sys.stderr, flush=True)
                if self.serve_forever:
                    _wait_for_interrupt()
        finally:
            rec.disconnect()

    def _open(self, rec: rr.RecordingStream) -> str | None:
        """Attach the sink to ``rec``; for ``serve-web``, the web viewer's address."""
        if self.kind == "spawn":
            rec.spawn(port=self.port, connect=True)
            return None
        if self.kind == "connect":
            rec.connect_grpc(proxy_url(self.url))
            return None
        grpc = rec.serve_grpc()
        rr.serve_web_viewer(open_browser=False, connect_to=grpc)
        return f"http://localhost:9090/?url={grpc}"


def _wait_for_interrupt() -> None:
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
