"""A nominal capped move with dry friction on the inline 3-slide gantry of tests/sim/test_loads.py: x (12 kg, 10 N*s/m,
1.5 N of friction, a 0.3 m/s cap) from -0.1951 m at rest to -0.0519 m. It once arrived 5 ticks late with 7 sign
changes and the final approach engaged; on the plant it plans on the law reaches the discrete optimum instead."""

from __future__ import annotations

import pytest
from test_loads import FRICTION, PERIOD, XML

from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.scenario import from_dict
from tmc_mujoco.sim.run import run


@pytest.mark.parametrize("mode", ["callback", "batched"])
@pytest.mark.parametrize("integrator", ["RK4", "Euler", "implicit", "implicitfast"])
def test_a_capped_frictional_move_reaches_the_discrete_optimum(tmp_path, integrator, mode):
    path = tmp_path / "gantry3.xml"
    path.write_text(XML.format(integrator=integrator, **FRICTION))
    rest = {"initial": [0.0, 0.0], "reference": [[0.0, 0.0]]}
    sc = from_dict({"model": str(path), "duration": 1.2, "control_period": PERIOD, "controller": "exact",
                    "axes": {"x": {"initial": [-0.1951, 0.0], "reference": [[0.0, -0.1951], [0.2, -0.0519]],
                                   "v_max": 0.3}, "y": rest, "z": rest}})
    result = run(sc, mode=mode)
    mm = run_metrics(result)["x"][1]
    move = result.axes["x"].moves[1]
    t_star = move.plan.duration  # the planner's, checked against 50-digit references in tests/core
    assert move.plan.pieces[1].kind == "cruise"  # the cap is reached
    assert mm.arrival_time is not None and mm.arrival_time <= t_star + 2 * PERIOD + 1e-9, (mm.arrival_time, t_star)
    assert not move.final_approach and mm.switches <= 2 and mm.switches_after == 0
    assert abs(mm.final_error[0]) <= 1e-9
