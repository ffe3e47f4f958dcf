"""Helper processes that die with the sweep: a parent-death signal for the forkserver and every pool worker.

A process pool's workers are forked by the forkserver, not by the sweep, and the forkserver does not exit when the
sweep is killed (SIGKILL leaves no chance to shut the pool down). On Linux each gets ``PR_SET_PDEATHSIG``: the
kernel sends it SIGKILL when its parent exits. The forkserver's parent is the sweep, a worker's is the forkserver,
so killing the sweep takes down the forkserver, then the workers; the resource tracker then reads end-of-file from
every one of them and exits too. Elsewhere this is a no-op (the pool is still shut down on every exit Python sees).

This module is preloaded by the forkserver (:data:`~.scheduler.PRELOAD`): importing it there arms the forkserver.
The signal is tied to the thread that started the process: the forkserver must be started from a thread that
lives as long as the pool (the sweep's own thread does).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent() -> bool:
    """Ask the kernel to SIGKILL this process when its parent exits; True if armed (Linux only)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):  # no prctl in this libc: the pool is still shut down on a clean exit
        return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def worker_init(sweep_pid: int) -> None:
    """Pool initializer: die with the forkserver, and exit now if the sweep is already gone (it may have died
    between the fork and the arming, when no signal would come any more)."""
    die_with_parent()
    if not _alive(sweep_pid):
        os._exit(1)


def _in_forkserver() -> bool:
    """True while the forkserver's main function imports its preload list (this module among them)."""
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_code.co_name == "main" and frame.f_globals.get("__name__") == "multiprocessing.forkserver":
            return True
        frame = frame.f_back
    return False


if _in_forkserver():
    die_with_parent()
