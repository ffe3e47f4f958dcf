"""``tmc.make_controller`` at the top level: the per-tick controllers without MuJoCo or Rerun, named refusals."""

import subprocess
import sys

import pytest

import tmc_mujoco as tmc


def test_controller_loop_loads_neither_mujoco_nor_rerun():
    code = ("import sys, tmc_mujoco as tmc\n"
            "axis = tmc.AxisModel.from_physical(mass=2.0, damping=1.0, force_max=4.0)\n"
            "c = tmc.make_controller('exact', axis, 0.01)\n"
            "c.set_target(0.1)\n"
            "c(0.0, 0.0)\n"
            "print('mujoco' in sys.modules, 'rerun' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_every_named_controller_runs_a_tick_and_unknown_names_are_refused():
    axis = tmc.AxisModel(0.0, 1.0, 1.0)
    for name in tmc.CONTROLLERS:
        if name == "lqr":
            pytest.importorskip("scipy")
        ctrl = tmc.make_controller(name, axis, 0.01)
        ctrl.set_target(1.0)
        # far below the target at rest, every law pushes toward it with the full bound
        assert ctrl(0.0, 0.0) == pytest.approx(1.0), name
    with pytest.raises(tmc.InvalidParameter, match="unknown controller 'fast'; controllers: exact, paper"):
        tmc.make_controller("fast", axis, 0.01)
