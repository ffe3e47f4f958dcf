"""Dry friction with a model error inside the exact law (a or b x 0.5 ... 2), on the inline 3-slide gantry of
tests/sim/test_loads.py (implicitfast and RK4, 2 ms): three moves per axis, the first of each before the refit has two
inputs to tell a gain from a load. The measured table of the README's robustness section."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_loads import _gantry

from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.sim.run import run

REFERENCES = {"x": ((0.0, 0.0), (0.2, 0.3), (1.4, -0.25), (2.6, 0.05)),
              "y": ((0.0, 0.0), (0.2, -0.2), (1.4, 0.25), (2.6, 0.0)),
              "z": ((0.0, 0.0), (0.2, 0.15), (1.4, -0.2), (2.6, 0.1))}
GRID = [(a, 1.0) for a in (0.5, 0.8, 1.25, 2.0)] + [(1.0, b) for b in (0.5, 0.8, 1.25, 2.0)] + \
    [(a, b) for a in (0.5, 2.0) for b in (0.5, 2.0)]


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["implicitfast", "RK4"])
def test_friction_with_model_error_on_the_inline_gantry(tmp_path, integrator):
    """Measured (108 axis-moves per integrator): every move arrives, median 1.015 x T* (RK4 1.014), worst 1.67 x (y,
    a and b x 2; RK4 the same), none with a sign change after arrival; 4 handed to the final approach (RK4 none).
    Before the final approach took the friction of the push's sign in MuJoCo's band and a fitted friction law's
    axis could coast to rest within 1e-7 of the move's scale, one never arrived (z, a x 1.25: a limit cycle of the
    approach) and one took 2.53 x; before the load estimate, three never arrived. Gain errors alone: at most 1.65 x
    (1.64 with implicitfast)."""
    ratios, gain_only, after = [], [], []
    for mismatch in GRID:
        sc = _gantry(tmp_path, integrator, {}, duration=3.8)
        axes = {k: dataclasses.replace(v, reference=REFERENCES[k]) for k, v in sc.axes.items()}
        result = run(dataclasses.replace(sc, axes=axes, mismatch_a=mismatch[0], mismatch_b=mismatch[1]))
        for name, mms in run_metrics(result).items():
            for move, mm in zip(result.axes[name].moves[1:], mms[1:], strict=True):
                ratio = np.inf if mm.arrival_time is None else mm.arrival_time / move.plan.duration
                ratios.append(ratio)
                if mm.switches_after:
                    after.append((mismatch, name, move.index, mm.switches_after))
                if mismatch[0] == 1.0:
                    gain_only.append(ratio)
    ratios = np.array(ratios)
    assert len(ratios) == 108 and not after
    assert np.median(ratios) <= 1.02 and ratios.max() <= 1.7  # the goals: <= 1.1 and every move <= 2
    assert max(gain_only) <= 1.65
