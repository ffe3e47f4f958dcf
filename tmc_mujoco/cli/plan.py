"""``tmc-mujoco plan``: the exact minimum-time plan of one axis."""

from __future__ import annotations

import json
import math

from ..errors import TmcError

DEFAULT_SAMPLES = 1001
#: Most samples of ``--trajectory``: 10^6 rows write an 82 MB CSV in ~7 s with ~150 MB resident (measured);
#: 10^8 wrote 4.8 GB and 10^9 did not fit in memory.
MAX_SAMPLES = 10**6


def register(sub) -> None:
    p = sub.add_parser("plan", help="exact minimum-time plan of one axis",
                       description="The exact minimum-time plan of one axis x1' = x2, x2' = a*x2 + b*u - "
                                   "|b|*coulomb*sgn(x2), u in [u_min, u_max], |x2| <= v_max, from --x0 to --target "
                                   "at rest: T*, the switch time and state, the inputs; no simulation.",
                       epilog="exit codes: 0 done; 2 bad input (an axis or a state out of range, an infeasible "
                              "state, an output that cannot be written), nothing written")
    p.add_argument("--a", type=float, required=True, help="drift a [1/s]")
    p.add_argument("--b", type=float, required=True, help="input gain b")
    p.add_argument("--u-max", type=float, required=True, help="upper input bound (> 0)")
    p.add_argument("--u-min", type=float, default=None, help="lower input bound (< 0; default -u_max)")
    p.add_argument("--v-max", type=float, default=None, metavar="V",
                   help="velocity cap [m/s] (> 0; default: none); the plan then cruises at it where it is reached")
    p.add_argument("--coulomb", type=float, default=0.0, metavar="C",
                   help="dry friction in units of u (>= 0, below |u_min| and u_max; default 0): the term "
                        "-|b|*C*sgn(x2)")
    p.add_argument("--x0", type=float, nargs=2, required=True, metavar=("X1", "X2"), help="initial [m] [m/s]")
    p.add_argument("--target", type=float, default=0.0, help="target position [m]")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--trajectory", metavar="PATH",
                   help="also write the open-loop plan as a table (.csv, .npz or .parquet): time, position, "
                        "velocity, input, reference and switching function s, from 0 to T*")
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help=f"samples of --trajectory, evenly spaced in [0, T*]: 2 to {MAX_SAMPLES} "
                        f"(default {DEFAULT_SAMPLES})")
    p.set_defaults(func=_plan)


def _plan(args) -> int:
    from ..core.axis import AxisModel

    if args.samples is not None and args.trajectory is None:
        raise TmcError("--samples N needs --trajectory PATH")
    samples = DEFAULT_SAMPLES if args.samples is None else args.samples
    if not 2 <= samples <= MAX_SAMPLES:
        raise TmcError(f"--samples must be between 2 and {MAX_SAMPLES}, got {samples}")
    v_max = math.inf if args.v_max is None else args.v_max
    axis = AxisModel(args.a, args.b, args.u_max, args.u_min, v_max=v_max, coulomb=args.coulomb)
    if args.trajectory is not None:
        from ..atomic import check_outputs
        from ..export import trajectory_format

        check_outputs({"--trajectory": args.trajectory})
        fmt = trajectory_format(args.trajectory)  # an unknown suffix or a missing extra fails before the work
    plan = axis.plan(tuple(args.x0), args.target)
    out = {
        "a": axis.a, "b": axis.b, "u_min": axis.u_min, "u_max": axis.u_max,
        "v_max": None if math.isinf(axis.v_max) else axis.v_max, "coulomb": axis.coulomb,
        "x0": list(plan.x0), "target": plan.target,
        "T_star": plan.duration, "switch_time": plan.switch_time,
        "switch_state": list(plan.switch_state), "controls": list(plan.controls),
    }
    if axis.limited:  # a cap or friction: more than the two arcs (a cruise, a split where friction changes sign)
        out["pieces"] = [{"kind": q.kind, "start": q.start, "duration": q.duration, "u": q.u, "x0": list(q.x0)}
                         for q in plan.pieces]
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"T*           {plan.duration:.12g} s")
        print(f"switch time  {plan.switch_time:.12g} s")
        print(f"switch state x1 = {plan.switch_state[0]:.12g} m, x2 = {plan.switch_state[1]:.12g} m/s")
        print(f"controls     u = {plan.controls[0]:.12g} then u = {plan.controls[1]:.12g}")
        for q in plan.pieces if axis.limited else ():
            print(f"piece        {q.kind:<7} from t = {q.start:.12g} s for {q.duration:.12g} s at u = {q.u:.12g}")
    if args.trajectory is not None:
        from ..atomic import atomic_path
        from ..export import plan_columns, write_table

        with atomic_path(args.trajectory) as tmp:
            write_table(plan_columns(plan, samples), tmp, fmt)
        if not args.json:  # --json keeps standard output one JSON document
            print(f"trajectory   {args.trajectory}  ({samples} samples)")
    return 0
