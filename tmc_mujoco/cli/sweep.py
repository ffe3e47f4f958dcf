"""``tmc-mujoco sweep SPEC.toml [--workers N [--oversubscribe]] [--scheduler ADDRESS] [--out PATH] [--case-timeout S]
[--case K [--rrd PATH] [--spawn | --connect [URL] | --serve-web]]``.

The Monte-Carlo sweep of :mod:`tmc_mujoco.apps.sweep` (the SPEC schema, the seeding and the row columns are in its
docstring) from the command line.

Exit codes: 0 when the results are written and at least one case has an ``ok`` row (a mix of ok and failed cases is a
result, listed in the summary); 1 when the results are written but no case has an ``ok`` row (every case failed: the
summary is printed, then a one-line error); 2 for bad input (SPEC, options, an output path that cannot be written),
with a one-line error and nothing written. ``--out`` must end in ``.csv`` or ``.parquet``; the output file is created
(as a temporary file beside it) before the first case runs. The flags of the whole sweep (``--out``, ``--workers``,
``--oversubscribe``, ``--scheduler``, ``--case-timeout``, ``--scaling``) are refused with ``--case``, and those of
one case (``--rrd``, the live-viewing flags) without it.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..atomic import check_file_path, check_outputs
from ..errors import InvalidParameter
from .common import add_live_args, live_sink

#: The flags of the whole sweep (dest, flag), which ``--case K`` (one case, in this process) would ignore.
SWEEP_ONLY = (("out", "--out"), ("workers", "--workers"), ("oversubscribe", "--oversubscribe"),
              ("scheduler", "--scheduler"), ("case_timeout", "--case-timeout"), ("scaling", "--scaling"))


def register(subparsers) -> None:
    """Add ``sweep`` to the ``tmc-mujoco`` sub-commands."""
    from ..apps import sweep

    p = subparsers.add_parser("sweep", help="Monte-Carlo sweep of perturbed runs (process pool or Dask cluster)",
                              description=sweep.__doc__.split("\n\n")[0],
                              epilog="exit codes: 0 done; 1 the results were written but no case succeeded; 2 bad "
                                     "input (SPEC, flags, outputs), nothing written")
    p.add_argument("spec", help="sweep SPEC TOML file (schema: python -m pydoc tmc_mujoco.apps.sweep)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes, at most the CPU count (default: the CPU count)")
    p.add_argument("--oversubscribe", action="store_true", help="allow --workers above the CPU count")
    p.add_argument("--case-timeout", type=float, default=None, metavar="S",
                   help=f"wall time [s] after which a case is a 'timeout' row (default: the SPEC's case_timeout, "
                        f"else {sweep.CASE_TIMEOUT:g})")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (workers: --nthreads 1)")
    p.add_argument("--out", help="per-case results, .csv or .parquet (default out/SPEC_cases.csv)")
    p.add_argument("--case", type=int, help="re-run only case K in this process and print its table")
    p.add_argument("--rrd", help="with --case: write the case's recording here")
    add_live_args(p)  # with --case: stream the case's recording, as simulate does
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--scaling", action="store_true", help="also measure 2 workers vs 1 on up to 32 cases")
    p.set_defaults(func=_cmd)


def _cmd(args) -> int:
    from ..apps import sweep

    spec = sweep.load_spec(sweep.resolve_spec(args.spec))
    _check_case_flags(args)
    sweep.check_workers(args.workers, args.oversubscribe, name="--workers", override="--oversubscribe")
    if args.case_timeout is not None and not (math.isfinite(args.case_timeout) and args.case_timeout > 0):
        raise InvalidParameter(f"--case-timeout must be a finite number of seconds > 0, got {args.case_timeout!r}")
    if args.case is not None:
        return _one_case(sweep, spec, args)
    out = check_file_path(args.out, "--out") if args.out else Path("out") / f"{spec.name}_cases.csv"
    check_outputs({"--out": out}, sweep.spec_inputs(spec))
    sweep.output_format(out, name="--out")
    if args.scheduler is not None:
        sweep.check_scheduler(args.scheduler, name="--scheduler")
    res = sweep.sweep_to_file(spec, out, workers=args.workers, scheduler=args.scheduler,
                              progress=not args.no_progress, case_timeout=args.case_timeout,
                              oversubscribe=args.oversubscribe)
    print(sweep.summary_text(res, args.spec, out))
    if not any(r["status"] == "ok" for r in res.rows):
        statuses = sorted({r["status"] for r in res.rows})
        print(f"tmc-mujoco: error: every one of the {spec.n_cases} cases failed ({', '.join(statuses)}); "
              f"results in {out}", file=sys.stderr)
        return 1
    if args.scaling:
        rate = sweep.scaling(spec, cases=range(min(spec.n_cases, 32)))
        print(f"scaling: 1 worker {rate[1]:.2f} cases/s, 2 workers {rate[2]:.2f} cases/s, "
              f"2 vs 1 = {rate[2] / rate[1]:.2f}x")
    return 0


def _check_case_flags(args) -> None:
    """Refuse, in one line, the flags of the whole sweep with ``--case`` and those of one case without it."""
    if args.case is not None:
        # "is not": --workers 0 is given (and == False)
        given = [flag for dest, flag in SWEEP_ONLY if getattr(args, dest) is not None and getattr(args, dest)
                 is not False]
        if given:
            raise InvalidParameter(f"{', '.join(given)} {'applies' if len(given) == 1 else 'apply'} to the whole "
                                   "sweep, not to --case K (one case, in this process); leave "
                                   f"{'it' if len(given) == 1 else 'them'} out")
        return
    if args.rrd:
        raise InvalidParameter("--rrd writes the recording of one case: give --case K too")
    live = next((f for f, on in (("--spawn", args.spawn), ("--connect", args.connect is not None),
                                 ("--serve-web", args.serve_web)) if on), None)
    if live is not None:
        raise InvalidParameter(f"{live} streams the recording of one case: give --case K too")


def _one_case(sweep, spec, args) -> int:
    """``--case K [--rrd PATH] [live flags]``: case K alone, in this process."""
    sweep.check_case(spec, args.case, name="--case")
    sweep.replay_case(spec, args.case, rrd=args.rrd, live=live_sink(args), label="--rrd")
    if args.rrd:
        print(f"recording  {args.rrd}")
    return 0
