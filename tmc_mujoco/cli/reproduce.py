"""``tmc-mujoco reproduce``: the paper's Section IV (:mod:`tmc_mujoco.apps.reproduce`) from the command line."""

from __future__ import annotations

from pathlib import Path

from .common import add_progress_arg


def register(subparsers) -> None:
    """Add ``reproduce`` to the ``tmc-mujoco`` sub-commands."""
    from ..apps.reproduce import HORIZON, MAX_HORIZON
    from ..apps.reproduce.paper import MIN_HORIZON

    p = subparsers.add_parser("reproduce", help="the paper's Section IV (Tables 1-2), chattering and lookup-table "
                                                "studies in MuJoCo; writes report.md, report.json, figures/*.png "
                                                "and .rrd files",
                              epilog="exit codes: 0 done; 2 bad input (flags, outputs), nothing written; 3 a run "
                                     "failed, nothing written")
    p.add_argument("--out", default="out/reproduce", help="output folder (default out/reproduce/)")
    p.add_argument("--horizon", type=float, default=HORIZON,
                   help=f"simulated time [s], in [{MIN_HORIZON:g}, {MAX_HORIZON:g}] (the tables cover 0 < t < 8) "
                        "and a whole number of ticks of every control period the studies use (default 20, the "
                        "paper's)")
    p.add_argument("--no-rrd", action="store_true", help="do not write recordings")
    p.add_argument("--decimate", type=int, default=1,
                   help="keep every N-th tick in the recordings' plots (default 1; the tables and figures use "
                        "every tick)")
    p.add_argument("--no-figures", action="store_true",
                   help="do not draw figures/*.png (drawing them needs matplotlib, the plot extra)")
    p.add_argument("--no-chatter", action="store_true", help="skip the chattering study")
    add_progress_arg(p)
    p.set_defaults(func=_cmd)


def _cmd(args) -> int:
    from ..apps import reproduce as rp

    rp.require_control_extra()  # the missing extra is named first, whatever the flags
    if not args.no_figures:
        rp.require_plot_extra(skip="--no-figures")
    horizon = rp.check_horizon(args.horizon, name="--horizon")
    decimate = rp.check_decimate(args.decimate, name="--decimate")
    rep = rp.reproduce(args.out, horizon=horizon, rrd=not args.no_rrd, chatter=not args.no_chatter,
                       figures=not args.no_figures, decimate=decimate, progress=not args.no_progress)
    out = Path(args.out)
    ex = rep["exact"]
    print(f"T* = {ex['T_star']:.7f} s (paper {rp.PAPER_REPORTED['T_star']}), switch {ex['switch_time']:.7f} s, "
          f"peak {ex['peak_output']:.6f} m (paper {rp.PAPER_REPORTED['table1']['proposed']['peak_output']})")
    n_ok = sum(1 for c in rep["comparisons"] if c["agrees"])
    print(f"{n_ok}/{len(rep['comparisons'])} of the paper's numbers agree; see {out / 'report.md'}")
    print(f"report     {out / 'report.md'}\njson       {out / 'report.json'}")
    if not args.no_figures:
        print(f"figures    {out / 'figures'}")
    print(f"runs       {rep['runtime']['runs']} ({rep['runtime']['total_seconds']:.1f} s)")
    return 0
