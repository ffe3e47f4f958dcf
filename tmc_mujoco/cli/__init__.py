"""``tmc-mujoco``: plan | simulate | reproduce | bench | sweep | move."""

from __future__ import annotations

import argparse
import re
import signal
import sys

from ..errors import TmcError

# argparse takes "-1e-3" for a flag: its own test admits only plain decimals as negative numbers.
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.I)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2), no usage dump, and negative numbers in any float notation."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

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
    from . import move, plan, simulate

    p = _Parser(prog="tmc-mujoco", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for module in (plan, simulate, *_extensions(), move):
        module.register(sub)
    return p


def _extensions():
    """Sub-commands defined next to their code (each module has ``register(subparsers)``); their heavy and optional
    imports happen when they run, not here."""
    from . import bench, reproduce, sweep

    return [reproduce, bench, sweep]


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _handle_termination()
    try:
        return args.func(args)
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


if __name__ == "__main__":
    sys.exit(main())
