"""``tmc-mujoco``: plan | simulate | reproduce | bench | sweep | move."""

from __future__ import annotations

import argparse
import sys

from ..errors import TmcError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2), no usage dump."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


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
    from ..apps import bench, reproduce, sweep

    return [reproduce, bench, sweep]


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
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
    except KeyboardInterrupt:
        print("tmc-mujoco: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
