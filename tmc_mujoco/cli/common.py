"""Flags shared by the commands that run a scenario: outputs, figures, trajectory tables, live viewing, progress."""

from __future__ import annotations

import re
import sys

from ..errors import TmcError

MODES = ("callback", "batched")


def add_run_args(p, stem: str) -> None:
    """The outputs and how the run steps: ``--rrd/--no-rrd``, ``--summary``, ``--decimate``, ``--camera``,
    ``--mode``, then the figure, live and progress flags; ``stem`` names the default outputs in the help."""
    p.add_argument("--rrd", help=f"recording path (default out/{stem}.rrd)")
    p.add_argument("--no-rrd", action="store_true", help="do not write a recording")
    p.add_argument("--summary", help=f"JSON summary path, - for standard output (default out/{stem}_summary.json)")
    p.add_argument("--decimate", type=int, default=1, help="keep every N-th tick in the plots (default 1)")
    p.add_argument("--camera", action="store_true", help="add offscreen camera frames (MUJOCO_GL=egl)")
    p.add_argument("--mode", choices=MODES, default="callback",
                   help="callback: every tick from the MuJoCo control callback (default); batched: the same run "
                        "with held-input stretches stepped in C")
    add_figure_args(p)
    add_live_args(p)
    add_progress_arg(p)


def add_figure_args(p) -> None:
    """``--plot PATH`` and ``--trajectory PATH``."""
    p.add_argument("--plot", metavar="PATH",
                   help="also write a figure (.png, .svg or .pdf): per axis the phase plane with the switching "
                        "curves, position, velocity and input; needs the plot extra (matplotlib)")
    p.add_argument("--trajectory", metavar="PATH",
                   help="also write the trajectory table (.csv, .npz or .parquet): time and per axis position, "
                        "velocity, input, reference and switching function s, one row per tick")


def add_live_args(p) -> None:
    """``--spawn``, ``--connect [URL]``, ``--serve-web`` (at most one), as in rerun's example scripts."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--spawn", action="store_true", help="start a Rerun viewer and stream the run to it")
    g.add_argument("--connect", nargs="?", const="", default=None, metavar="PORT|URL",
                   help="stream the run to a running Rerun viewer: a port or rerun+http://HOST:PORT/proxy "
                        "(default: the local viewer, rerun+http://127.0.0.1:9876/proxy); the next argument is taken "
                        "as the viewer only if it is a port number or a URL (--connect=VALUE always is); "
                        "refused before the run when nothing listens there")
    g.add_argument("--serve-web", action="store_true",
                   help="serve the run to a web viewer from this process (http://localhost:9090) until Ctrl-C")


def add_progress_arg(p) -> None:
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar on standard error (there is none either when it is not a terminal)")


def live_sink(args):
    """The :class:`~tmc_mujoco.viz.live.LiveSink` the live flags ask for, or None."""
    if not (args.spawn or args.serve_web or args.connect is not None):
        return None
    from ..viz.live import LiveSink, proxy_url

    if args.spawn:
        sink = LiveSink("spawn")
    elif args.serve_web:
        sink = LiveSink("serve-web")
    else:
        sink = LiveSink("connect", url=proxy_url(args.connect or None))
    sink.check()
    return sink


_VIEWER = re.compile(r"^(\d+|[A-Za-z][\w+.-]*://.*)$")  # a port, or a URL (proxy_url refuses other schemes)


def connect_values(argv: list[str]) -> list[str]:
    """``argv`` with a bare ``--connect`` that is followed by anything but a port number or a URL written
    ``--connect=``, so that argparse does not take a positional (``move --connect 0.1 0.1 0.1``) for the URL."""
    out = list(argv)
    for i, arg in enumerate(out):
        if arg == "--":
            break
        if arg == "--connect" and (i + 1 == len(out) or not _VIEWER.match(out[i + 1])):
            out[i] = "--connect="
    return out


#: A run that finished, its outputs written, with some move that did not arrive (summary status "not_arrived").
NOT_ARRIVED = 4


def finished(outcome) -> int:
    """The exit code of a run whose outputs are written: 0, or :data:`NOT_ARRIVED` with one line on standard error
    naming the moves that did not arrive (a script reads the same from the summary's ``status``)."""
    from ..metrics import not_arrived

    missed = not_arrived(outcome.metrics)
    if not missed:
        return 0
    listed = ", ".join(f"axis {name!r} move {index}" for name, index in missed)
    print(f"tmc-mujoco: not arrived: {listed} (status not_arrived; outputs written)", file=sys.stderr)
    return NOT_ARRIVED


def check_decimate(n: int) -> int:
    from ..scenario import MAX_TICKS

    if not 1 <= n <= MAX_TICKS:  # beyond the most ticks a run holds every value keeps the same ticks
        raise TmcError(f"--decimate must be between 1 and {MAX_TICKS}, got {n}")
    return n
