"""``tmc-mujoco move X Y Z``: one synchronized point-to-point move of the bundled gantry."""

from __future__ import annotations

GANTRY_AXES = ("x", "y", "z")


def register(sub) -> None:
    p = sub.add_parser(
        "move",
        help="one synchronized point-to-point move of the gantry: all axes arrive together at the minimum common time",
        description="Plan and simulate one synchronized move of the bundled gantry (models/cartesian3.xml): every "
        "axis arrives at its target at T_sync = the slowest axis's minimum time; the others run the time-optimal "
        "plan of their bounds scaled down.",
    )
    for axis in GANTRY_AXES:
        p.add_argument(axis, type=float, help=f"target {axis} [m]")
    p.add_argument("--from", dest="start", type=float, nargs=3, metavar=("X", "Y", "Z"), default=None,
                   help="start position [m] at rest (default: home, 0 0 0)")
    p.add_argument("--rrd", help="recording path (default out/move.rrd)")
    p.add_argument("--no-rrd", action="store_true", help="do not write a recording")
    p.add_argument("--summary", help="JSON summary path, - for standard output (default out/move_summary.json)")
    p.set_defaults(func=_move)


def _move(args) -> int:
    from ..apps.move import move
    from ..apps.pipeline import print_written
    from .simulate import output_paths

    start = tuple(args.start) if args.start is not None else (0.0, 0.0, 0.0)
    rrd, summary = output_paths(args, "move")
    print_written(move(start, (args.x, args.y, args.z), rrd=rrd, summary=summary, labels=("--rrd", "--summary")))
    return 0
