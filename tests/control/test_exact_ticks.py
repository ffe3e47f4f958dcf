"""The exact law on the map it plans on lands in the fewest ticks any input sequence needs (core.discrete.min_ticks,
itself checked against a linear program in tests/core/test_min_ticks.py), from random states of axes with every sign
of a and b and asymmetric bounds; the map is stepped here by its six numbers, without MuJoCo.

This also settles whether the first switch tick may be taken one later (``k1 + 1`` for ``k1 = floor(t1/h)``, the
continuous switch time over the period): it may not. Measured on 300 such states: with
``k1 = floor(t1/h) + 1`` (so the candidates n1 = k1 - 1, k1, k1 + 1 move up by one) 2 of them land a tick late,
where the discrete switch is two ticks before the continuous one's; with the first candidate at k1 + 1 instead of k1
(so n1 = k1 is never tried) 283 do, by up to 3 ticks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmc_mujoco.control.exact import ExactSampled
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap, min_ticks


def _cases(seed: int, count: int):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        a, b = float(rng.choice([-3.0, -0.5, 0.0, 0.4])), float(rng.choice([1.0, -2.0]))
        model = AxisModel(a, b, float(rng.uniform(0.5, 3.0)), -float(rng.uniform(0.5, 3.0)))
        h = float(rng.choice([0.01, 0.05]))
        x0 = (float(rng.uniform(-1.0, 1.0)), float(rng.uniform(-0.3, 0.3)))
        if not model.is_feasible(x0[1]):  # a > 0: outside the band no input stops the axis
            continue
        plan = model.plan(x0, 0.0)
        if plan.duration <= 20.0:
            out.append((model, h, x0, plan))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_exact_law_lands_in_the_fewest_ticks(seed):
    for model, h, x0, plan in _cases(seed, 100):
        tm = TickMap.zero_order_hold(model.a, model.b, h)
        law = ExactSampled(model, h, tick_map=tm)
        law.set_target(0.0)
        fewest = min_ticks(tm, model.u_min, model.u_max, x0, 0.0, max(1, math.ceil(plan.duration / h)),
                           int(plan.switch_time / h))
        x, v = x0
        inside = []
        for _ in range(fewest + 20):
            u = law(x, v)
            assert model.u_min <= u <= model.u_max
            x, v = x + tm.alpha * v + tm.gamma * u, tm.beta * v + tm.delta * u
            inside.append(abs(x) <= 1e-9 and abs(v) <= 1e-9)
        # inside from tick `fewest` on, and not before
        assert all(inside[fewest - 1:]) and not inside[fewest - 2], (model, h, x0, fewest, inside.index(True) + 1)
