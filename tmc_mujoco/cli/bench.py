"""``tmc-mujoco bench [--json PATH] [--quick]``: one run, one table, every figure a median over repeats with its
spread, next to what it is compared with.

``--quick`` shrinks every size (10^5 states, 10^3 plan calls, 30 Ruckig cases, 3 OCP cases, 3 repeats, no scaling)
to run in seconds.
``--json`` writes the figures (schema in :func:`tmc_mujoco.apps.bench.run_bench`) atomically; the file is opened
before the benchmark runs, so a path that cannot be written is a one-line error (exit 2) without minutes of
benchmarking first. ``--seed`` must be an integer >= 0 (exit 2 otherwise). The rows are described in
:mod:`tmc_mujoco.apps.bench`.
"""

from __future__ import annotations

import argparse

from .common import add_progress_arg


def _seed(text: str) -> int:
    """argparse type of ``--seed``: an integer >= 0 (numpy's ``default_rng`` refuses negative seeds)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def register(subparsers) -> None:
    p = subparsers.add_parser("bench", help="benchmarks with ratios: plan latency, min_time, controllers, sim, "
                              "Ruckig, OCP",
                              description=__doc__.split("\n\n")[0],
                              epilog="exit codes: 0 done; 2 bad input (flags, outputs), nothing written")
    p.add_argument("--json", help="write the figures to this JSON file")
    p.add_argument("--quick", action="store_true", help="small sizes, 3 repeats, no scaling (seconds)")
    p.add_argument("--seed", type=_seed, default=0, help="seed of the random states, an integer >= 0 (default 0)")
    p.add_argument("--no-casadi", action="store_true", help="skip the CasADi OCP comparison")
    p.add_argument("--no-scaling", action="store_true", help="skip the 2-vs-1 worker sweep scaling")
    add_progress_arg(p)
    p.set_defaults(func=_bench)


def _bench(args) -> int:
    from ..apps import bench as app  # looked up when run: tests replace app.run_bench
    from ..atomic import check_outputs
    from ..progress import bar
    from ..resources import bundled_scenarios
    from ..scenario import bundled_models

    # The benchmark reads bundled scenarios and models (in a checkout, the repository's own files).
    read = {f"bundled {kind} {p.name}": p for kind, files in (("scenario", bundled_scenarios()),
                                                              ("model", bundled_models())) for p in files.values()}
    check_outputs({"--json": args.json}, read)

    with bar(None, "bench", enabled=not args.no_progress, unit="section") as shown:
        def log(msg):
            shown.set_postfix_str(msg)
            shown.update()

        app.bench(args.json, quick=args.quick, seed=args.seed, casadi=not args.no_casadi,
                  scaling=False if args.no_scaling else None, log=log)
    return 0
