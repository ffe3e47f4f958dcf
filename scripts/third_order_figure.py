"""The third-order figure of docs/third-order.md, from the exact plans: ``python scripts/third_order_figure.py
[OUT_DIR]`` (default docs/). Needs the ``plot`` extra (matplotlib).

The axis: a 2 kg vertical carriage with 6 N*s/m of viscous damping, a +-40 N drive against gravity (the input is the
force above the hold force, so its bounds are asymmetric), a force slew of 400 N/s, and a cap of 0.5 m/s.
"""

from __future__ import annotations

import sys
from pathlib import Path

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.viz.third_order import write_third_order_figure

DOCS = Path(__file__).resolve().parent.parent / "docs"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else DOCS
    out.mkdir(parents=True, exist_ok=True)
    axis = AxisModel.from_physical(2.0, 6.0, force_max=40.0, gravity=-2.0 * 9.81)
    path = write_third_order_figure(out / "third_order.png", axis, (0.0, 0.0), 0.3, 400.0, v_max=0.5,
                                    title="a damped vertical axis (a = -3 1/s, u in [-59.6, 20.4] N above the hold "
                                          "force)\n0 -> 0.3 m, |du/dt| <= 400 N/s, |v| <= 0.5 m/s (rate panel, dashed: "
                                          "the second-order steps)")
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
