#!/usr/bin/env python3
"""Run a scenario headless in MuJoCo and write a .rrd and a JSON summary.

The same code path as ``tmc-mujoco simulate``; it takes the same arguments, e.g.

    python scripts/simulate_headless.py                      # the gantry demo
    python scripts/simulate_headless.py --scenario paper --rrd out/paper.rrd
"""

import sys

from tmc_mujoco.cli import main

if __name__ == "__main__":
    sys.exit(main(["simulate", *sys.argv[1:]]))
