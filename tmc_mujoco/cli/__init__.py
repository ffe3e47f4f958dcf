"""``tmc-mujoco``: plan | simulate | reproduce | bench | sweep | move.

exit codes: 0 done; 1 sweep: results written but no case succeeded; 2 bad input (scenario, model, flags, outputs),
nothing written; 3 the run failed (MuJoCo reported a warning, e.g. the state diverged and was reset, or a contact
or a joint limit acted on an axis), nothing written; 4 simulate, move: the run finished but some move did not
arrive (summary status "not_arrived"), table, summary and outputs written; 130 interrupted; 128+N terminated by
signal N.
"""

from __future__ import annotations

import _thread
import argparse
import re
import signal
import sys
import threading
import time

from ..errors import RunFailed, TmcError

# argparse takes "-1e-3" for a flag: its own test admits only plain decimals as negative numbers.
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.I)
# Help texts come partly from docstrings: their reST markup (``x``, :func:`~a.b`) is shown as plain text.
_RST_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")
_RST_LITERAL = re.compile(r"``([^`]+)``")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2), no usage dump, negative numbers in any float notation, no
    abbreviated flags (``--no`` is not taken for ``--no-rrd``), and help as plain text."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def format_help(self):
        return _RST_LITERAL.sub(r"\1", _RST_ROLE.sub(r"\1", super().format_help()))

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the program is so that every output's clean-up runs as for Ctrl-C."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, _frame):
    raise Terminated(signum)


def _handle_termination() -> None:
    for sig in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(sig) is signal.SIG_DFL:  # an embedding program's own handler stays
            signal.signal(sig, _raise_terminated)


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__
    from . import move, plan, simulate

    description, exit_codes = __doc__.strip().split("\n\n")
    p = _Parser(prog="tmc-mujoco", description=description, epilog=exit_codes)
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for module in (plan, simulate, *_extensions(), move):
        module.register(sub)
    return p


def _extensions():
    """Sub-commands defined next to their code (each module has ``register(subparsers)``); their heavy and optional
    imports happen when they run, not here."""
    from . import bench, reproduce, sweep

    return [reproduce, bench, sweep]


def _interrupt_later(unraisable) -> None:
    """A Ctrl-C that lands in a callback Python cannot raise from (an import's module-lock clean-up, a weakref
    callback) is passed on to the main thread as a new interrupt instead of being printed and ignored."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt):  # raised here it would be ignored too: from a thread,
        threading.Thread(target=_interrupt_main_soon, daemon=True).start()  # once the hook has returned
    else:
        sys.__unraisablehook__(unraisable)


def _interrupt_main_soon() -> None:
    time.sleep(0.01)
    _thread.interrupt_main()


def main(argv=None) -> int:
    _handle_termination()
    previous, sys.unraisablehook = sys.unraisablehook, _interrupt_later
    try:
        return _main(argv)
    finally:
        sys.unraisablehook = previous


def _main(argv) -> int:
    try:  # building the parser imports the sub-commands (numpy, ~0.3 s): a Ctrl-C there is an interrupt too
        from .common import connect_values

        args = build_parser().parse_args(connect_values(sys.argv[1:] if argv is None else argv))
        return args.func(args)
    except RunFailed as exc:  # the run itself went wrong, not its input: told apart by the exit code
        print(f"tmc-mujoco: error: {exc}", file=sys.stderr)
        return 3
    except TmcError as exc:
        print(f"tmc-mujoco: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): nothing to report to
        return 141
    except OSError as exc:  # an output that cannot be written: the path and the reason, not a traceback
        where = f" {exc.filename!r}" if exc.filename else ""
        print(f"tmc-mujoco: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except Terminated as exc:
        print(f"tmc-mujoco: terminated by {signal.Signals(exc.signum).name}; partial outputs removed", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("tmc-mujoco: interrupted", file=sys.stderr)
        return 130
    except ImportError as exc:  # a C extension (mujoco) interrupted while it initialises reports an ImportError
        if not _caused_by_interrupt(exc):
            raise
        print("tmc-mujoco: interrupted", file=sys.stderr)
        return 130


def _caused_by_interrupt(exc: BaseException) -> bool:
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


if __name__ == "__main__":
    sys.exit(main())
