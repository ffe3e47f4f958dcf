"""``tmc-mujoco``: plan | simulate | reproduce | bench | sweep | move."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ..errors import TmcError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2), no usage dump."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _plan(args) -> int:
    from ..core.axis import AxisModel

    axis = AxisModel(args.a, args.b, args.u_max, args.u_min)
    plan = axis.plan(tuple(args.x0), args.target)
    out = {
        "a": axis.a, "b": axis.b, "u_min": axis.u_min, "u_max": axis.u_max,
        "x0": list(plan.x0), "target": plan.target,
        "T_star": plan.duration, "switch_time": plan.switch_time,
        "switch_state": list(plan.switch_state), "controls": list(plan.controls),
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"T*           {plan.duration:.12g} s")
        print(f"switch time  {plan.switch_time:.12g} s")
        print(f"switch state x1 = {plan.switch_state[0]:.12g} m, x2 = {plan.switch_state[1]:.12g} m/s")
        print(f"controls     u = {plan.controls[0]:.12g} then u = {plan.controls[1]:.12g}")
    return 0


def _simulate(args) -> int:
    if args.camera:  # MuJoCo picks its GL backend when first imported
        os.environ.setdefault("MUJOCO_GL", "egl")
    from .. import scenario as scen
    from ..atomic import json_text, staged
    from ..metrics import run_metrics
    from ..sim.run import run
    from ..summary import summary, table

    if args.scenario and args.scenario_name:
        raise TmcError("give a scenario file or --scenario NAME, not both")
    path = scen.resolve(args.scenario or args.scenario_name)
    scenario = scen.load(path)
    if args.controller:
        scenario = scenario.with_controller(args.controller)
    if args.decimate < 1:
        raise TmcError(f"--decimate must be >= 1, got {args.decimate}")
    out_dir = Path("out")
    rrd = None if args.no_rrd else Path(args.rrd or out_dir / f"{scenario.name}.rrd")
    summary_path = Path(args.summary or out_dir / f"{scenario.name}_summary.json")
    with staged(rrd, summary_path) as (rrd_tmp, summary_tmp):
        result = run(scenario, mode=args.mode)
        metrics = run_metrics(result)
        print(table(result, metrics))
        if rrd_tmp is not None:
            from ..viz.recording import write_rrd

            frames = None
            if args.camera:
                from ..sim.camera import render_frames

                frames = render_frames(result)
            write_rrd(result, rrd_tmp, decimate=args.decimate, camera_frames=frames)
        summary_tmp.write_text(json_text(summary(result, metrics)))
    if rrd is not None:
        print(f"recording  {rrd}  ({rrd.stat().st_size / 1e6:.1f} MB)")
    print(f"summary    {summary_path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="tmc-mujoco", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    pl = sub.add_parser("plan", help="exact minimum-time plan of one axis")
    pl.add_argument("--a", type=float, required=True, help="drift a [1/s]")
    pl.add_argument("--b", type=float, required=True, help="input gain b")
    pl.add_argument("--u-max", type=float, required=True, help="upper input bound (> 0)")
    pl.add_argument("--u-min", type=float, default=None, help="lower input bound (< 0; default -u_max)")
    pl.add_argument("--x0", type=float, nargs=2, required=True, metavar=("X1", "X2"), help="initial [m] [m/s]")
    pl.add_argument("--target", type=float, default=0.0, help="target position [m]")
    pl.add_argument("--json", action="store_true", help="print JSON")
    pl.set_defaults(func=_plan)

    sm = sub.add_parser("simulate", help="run a scenario headless in MuJoCo, write a .rrd and a JSON summary")
    sm.add_argument("scenario", nargs="?", help="scenario TOML file (default: the bundled gantry demo)")
    sm.add_argument("--scenario", dest="scenario_name", help="a bundled scenario by name (gantry, paper, ...)")
    sm.add_argument("--controller", help="override the scenario's controller: exact | paper | paper-tanh | lqr | "
                                         "paper-band | paper-sat | ptos | lut")
    sm.add_argument("--rrd", help="recording path (default out/SCENARIO.rrd)")
    sm.add_argument("--no-rrd", action="store_true", help="do not write a recording")
    sm.add_argument("--summary", help="JSON summary path (default out/SCENARIO_summary.json)")
    sm.add_argument("--decimate", type=int, default=1, help="keep every N-th tick in the plots (default 1)")
    sm.add_argument("--camera", action="store_true", help="add offscreen camera frames (MUJOCO_GL=egl)")
    sm.add_argument("--mode", choices=("callback", "batched"), default="callback",
                    help="callback: every tick from the MuJoCo control callback (default); batched: the same run "
                         "with held-input stretches stepped in C")
    sm.set_defaults(func=_simulate)

    for register in _extensions():
        register(sub)
    return p


def _extensions():
    """Sub-commands defined next to their code (each module has ``register(subparsers)``); their heavy and optional
    imports happen when they run, not here."""
    from ..apps import bench, reproduce, sweep
    from ..core import sync

    return [module.register for module in (reproduce, bench, sweep, sync)]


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
