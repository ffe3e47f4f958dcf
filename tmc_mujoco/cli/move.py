"""``tmc-mujoco move X Y Z``: one synchronized point-to-point move of a gantry (the bundled one, or a scenario's
machine with ``--scenario``), or with ``--line`` (``--via``) one straight-line (waypoint) move."""

from __future__ import annotations

import os

from .common import add_run_args, check_decimate, finished, live_sink


def register(sub) -> None:
    from ..apps.gantry import GANTRY_AXES
    from ..apps.move import SYNC_CONTROLLERS

    p = sub.add_parser(
        "move",
        help="one synchronized point-to-point move of the gantry: all axes arrive together at the minimum common time",
        description="Plan and simulate one synchronized move of a gantry (default: the bundled gantry scenario, "
        "models/cartesian3.xml with its drives' speed caps): every axis arrives at its target at T_sync = the "
        "slowest axis's minimum time; the others run the time-optimal plan of their bounds scaled down.",
        epilog="exit codes: 0 done, every move arrived; 2 bad input (scenario, model, flags, outputs, an unreachable "
               "live viewer), nothing written; 3 the run failed (a MuJoCo warning, a contact or a joint limit on an "
               "axis), nothing written; 4 the run finished but some move did not arrive, every output written",
    )
    for axis, which in zip(GANTRY_AXES, ("first", "second", "third"), strict=True):
        p.add_argument(axis, type=float, help=f"target [m] of the {which} axis ({axis} on the bundled gantry)")
    p.add_argument("--scenario", metavar="FILE|NAME", default=None,
                   help="the machine to move: a scenario file or a bundled scenario's name (default gantry); its "
                        "model, keyframe, joints, caps, control period and initial state, its three axes in the "
                        "order of its [axes] tables; its set-points, duration and controller are not used")
    p.add_argument("--from", dest="start", type=float, nargs=3, metavar=("X", "Y", "Z"), default=None,
                   help="start position [m] at rest (default: the scenario's initial state; the bundled gantry's "
                        "is home, 0 0 0)")
    p.add_argument("--line", action="store_true",
                   help="move along the straight line instead (exact minimum time along it, every axis tracking "
                        "the line)")
    p.add_argument("--via", type=float, nargs=3, metavar=("X", "Y", "Z"), action="append", default=None,
                   help="a waypoint [m] the line move passes through at rest, in order; repeatable (implies --line)")
    p.add_argument("--controller", choices=SYNC_CONTROLLERS, default=None,
                   help="the controllers that arrive at T_sync (default exact; not with --line, which tracks the "
                        "path with its own controller)")
    add_run_args(p, "move")
    p.set_defaults(func=_move)


def _move(args) -> int:
    if args.camera:  # MuJoCo picks its GL backend when first imported
        os.environ.setdefault("MUJOCO_GL", "egl")
    from ..apps.move import move
    from ..apps.pipeline import print_written
    from ..errors import InvalidParameter
    from .simulate import LABELS, output_paths

    start = tuple(args.start) if args.start is not None else None
    check_decimate(args.decimate)
    line = args.line or args.via is not None
    if line and args.controller is not None:
        raise InvalidParameter("--controller does not apply to --line: the path controller tracks the line")
    rrd, summary = output_paths(args, "move")
    common = dict(rrd=rrd, summary=summary, mode=args.mode, labels=LABELS, scenario=args.scenario,
                  decimate=args.decimate, camera=args.camera, plot=args.plot, trajectory=args.trajectory,
                  live=live_sink(args), progress=not args.no_progress)
    if line:
        from ..apps.line_move import line_move

        outcome = line_move([start, *map(tuple, args.via or ()), (args.x, args.y, args.z)], **common)
    else:
        outcome = move(start, (args.x, args.y, args.z), controller=args.controller or "exact", **common)
    print_written(outcome)
    return finished(outcome)
