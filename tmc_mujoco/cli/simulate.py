"""``tmc-mujoco simulate``: run a scenario headless in MuJoCo, write a .rrd and a JSON summary."""

from __future__ import annotations

import os
import re
from pathlib import Path

from ..atomic import check_file_path
from ..errors import TmcError
from .common import add_run_args, check_decimate, finished, live_sink

#: How errors name the outputs: the flags.
LABELS = ("--rrd", "--summary", "--plot", "--trajectory")


def register(sub) -> None:
    p = sub.add_parser("simulate", help="run a scenario headless in MuJoCo, write a .rrd and a JSON summary",
                       epilog="exit codes: 0 done, every move arrived; 2 bad input (scenario, model, flags), nothing "
                              "written; 3 the run failed (a MuJoCo warning: the state diverged and was reset; a "
                              "contact or a joint limit on an axis), nothing written; 4 the run finished but some move "
                              "did not arrive (summary status not_arrived), every output written")
    p.add_argument("scenario", nargs="?", help="scenario TOML file (default: the bundled gantry demo)")
    p.add_argument("--scenario", dest="scenario_name", help="a bundled scenario by name (gantry, paper, ...)")
    p.add_argument("--controller", help="override the scenario's controller: exact | paper | paper-tanh | lqr | "
                                        "paper-band | paper-sat | ptos | lut")
    add_run_args(p, "SCENARIO")
    p.set_defaults(func=_simulate)


def file_name(name: str) -> str:
    """A scenario's name as one safe file name under out/: no folder separators, no "..", no control characters."""
    safe = re.sub(r"[^\w.+-]+", "_", name).strip("._") or "scenario"
    return safe[:120]


def output_paths(args, stem: str) -> tuple[Path | None, Path | str]:
    """``--rrd``/``--no-rrd`` and ``--summary`` to paths (defaults under out/); ``-`` for the summary is stdout."""
    if args.rrd is not None and args.no_rrd:
        raise TmcError("give --rrd PATH or --no-rrd, not both")
    if args.rrd == "-":
        raise TmcError("--rrd -: a recording is written to a file; give a path (or --no-rrd)")
    # check_file_path before Path(), which would drop a trailing '/' (and "notes.txt/" would replace notes.txt)
    rrd = None if args.no_rrd else check_file_path(args.rrd or Path("out") / f"{stem}.rrd", "--rrd")
    summary = args.summary if args.summary == "-" else check_file_path(
        args.summary or Path("out") / f"{stem}_summary.json", "--summary")
    return rrd, summary


def _simulate(args) -> int:
    if args.camera:  # MuJoCo picks its GL backend when first imported
        os.environ.setdefault("MUJOCO_GL", "egl")
    from .. import scenario as scen
    from ..apps.pipeline import print_written, simulate_and_write

    if args.scenario and args.scenario_name:
        raise TmcError("give a scenario file or --scenario NAME, not both")
    scenario = scen.load(scen.resolve(args.scenario or args.scenario_name))
    if args.controller:
        scenario = scenario.with_controller(args.controller)
    check_decimate(args.decimate)
    rrd, summary = output_paths(args, file_name(scenario.name))
    outcome = simulate_and_write(scenario, rrd=rrd, summary=summary, mode=args.mode, decimate=args.decimate,
                                 camera=args.camera, labels=LABELS, plot=args.plot, trajectory=args.trajectory,
                                 live=live_sink(args), progress=not args.no_progress)
    print_written(outcome)
    return finished(outcome)
