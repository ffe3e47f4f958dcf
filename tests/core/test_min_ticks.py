"""The fewest ticks of a discrete plant, against a linear program over all input sequences (scipy's linprog:
feasibility of x_N = target with every u_k in the bounds), on random damped, undamped and unstable axes."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from tmc_mujoco import AxisModel
from tmc_mujoco.core.discrete import TickMap, min_ticks


def _lp_min_ticks(tm: TickMap, lo, hi, x0, target, n_max):
    a = np.array([[1.0, tm.alpha], [0.0, tm.beta]])
    b = np.array([tm.gamma, tm.delta])
    c = np.array([tm.c1, tm.c2])
    for n in range(1, n_max + 1):
        # x_N = A^N x0 + sum_k A^(N-1-k) (b u_k + c)
        powers = [np.linalg.matrix_power(a, n - 1 - k) for k in range(n)]
        free = np.linalg.matrix_power(a, n) @ np.array([x0[0] - target, x0[1]]) + sum(p @ c for p in powers)
        a_eq = np.column_stack([p @ b for p in powers])
        res = linprog(np.zeros(n), A_eq=a_eq, b_eq=-free, bounds=[(lo, hi)] * n, method="highs")
        if res.status == 0:
            # HiGHS meets equalities to its feasibility tolerance (~1e-8 here), not to rounding
            if np.max(np.abs(a_eq @ res.x + free)) <= 1e-6 * max(1.0, abs(x0[0] - target)):
                return n
    return None


@pytest.mark.parametrize("seed", range(12))
def test_min_ticks_is_the_linear_programs_minimum(seed):
    rng = np.random.default_rng(seed)
    a = rng.choice([-rng.uniform(0.1, 20.0), 0.0, rng.uniform(0.1, 3.0)])
    b = rng.uniform(0.5, 3.0) * rng.choice([-1.0, 1.0])
    u_max = rng.uniform(1.0, 3.0)
    u_min = -u_max * rng.uniform(0.3, 3.0)
    axis = AxisModel(a, b, u_max, u_min)
    h = 0.02
    tm = TickMap.zero_order_hold(a, b, h)
    if seed % 2:  # a semi-implicit Euler-like map: not a zero-order hold of any continuous axis
        tm = TickMap(h, h * tm.beta, tm.beta, h * tm.delta, tm.delta)
    lo_v, hi_v = axis.velocity_bounds
    v0 = rng.uniform(max(lo_v, -1.0), min(hi_v, 1.0)) * 0.5
    x0, target = (rng.uniform(-0.5, 0.5), v0), rng.uniform(-0.5, 0.5)
    plan = axis.plan(x0, target)
    n_guess = max(1, math.ceil(plan.duration / h))
    got = min_ticks(tm, u_min, u_max, x0, target, n_guess, int(plan.switch_time / h))
    want = _lp_min_ticks(tm, u_min, u_max, x0, target, n_guess + 8)
    assert got == want
