"""The figures shown in the README, regenerated from runs: ``python scripts/figures.py [OUT_DIR]`` (default docs/).

- ``paper_exact.png``: the paper's Section IV example under the exact law (phase plane, responses);
- ``gantry_move.png``: one synchronized gantry move, all three axes arriving at T_sync.

Needs the ``plot`` extra (matplotlib).
"""

from __future__ import annotations

import sys
from pathlib import Path

from tmc_mujoco import load_scenario, run, run_metrics
from tmc_mujoco.apps.move import move
from tmc_mujoco.viz.figures import write_figure

DOCS = Path(__file__).resolve().parent.parent / "docs"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else DOCS
    out.mkdir(parents=True, exist_ok=True)
    result = run(load_scenario("paper"))
    write_figure(result, out / "paper_exact.png", run_metrics(result),
                 title="the paper's example (a = 1, b = 2, u_max = 3, x0 = (-3, 5)) under the exact law, 1 ms")
    move((0.0, 0.0, 0.0), (0.3, -0.2, 0.15), rrd=None, summary=None, plot=out / "gantry_move.png")
    for name in ("paper_exact.png", "gantry_move.png"):
        print(out / name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
