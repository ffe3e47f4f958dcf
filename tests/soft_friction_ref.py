"""The simulator's dry friction law written out for the tests: the friction is whatever keeps the acceleration nearest
the constraint's reference ``-REF*v``, up to its size; stepped substep by substep (RK4 or semi-implicit Euler), and
the tick map whose six numbers are probed from frictionless substeps (as identification does)."""

from __future__ import annotations

import numpy as np

from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.core.soft_friction import SoftFriction

# 2 kg + 0.1 kg armature, damping 1 N*s/m, gear 2, friction 1.5 N, MuJoCo's default friction reference 105/s
MASS, DAMP, GEAR, FRIC, REF = 2.1, 1.0, 2.0, 1.5, 2.0 / (0.95 * 0.02)
P, Q, FA = -DAMP / MASS, GEAR / MASS, FRIC / MASS


def law(v, u):
    """The friction force is whatever keeps the acceleration nearest the reference -REF*v, up to FRIC."""
    a0 = P * v + Q * u
    return float(np.median([a0 - FA, -REF * v, a0 + FA]))


def brute_step(x, v, u, h, rk4, k=1.0):
    if not rk4:
        v = v + h * k * law(v, u)
        return x + h * v, v
    k1 = law(v, u)
    k2 = law(v + h / 2 * k1, u)
    k3 = law(v + h / 2 * k2, u)
    k4 = law(v + h * k3, u)
    vs = (v, v + h / 2 * k1, v + h / 2 * k2, v + h * k3)
    return x + h * (vs[0] + 2 * vs[1] + 2 * vs[2] + vs[3]) / 6, v + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6


def soft_map(h, n_sub, rk4):
    """The tick map, its six numbers probed from the frictionless substeps written here (as identification does)."""
    k = MASS / (MASS + h * DAMP) if not rk4 else 1.0

    def frictionless(x, v, u):
        for _ in range(n_sub):
            if rk4:
                f = lambda w: P * w + Q * u  # noqa: E731
                k1, k2 = f(v), f(v + h / 2 * f(v))
                k3 = f(v + h / 2 * k2)
                k4 = f(v + h * k3)
                x += h * (v + 2 * (v + h / 2 * k1) + 2 * (v + h / 2 * k2) + (v + h * k3)) / 6
                v += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
            else:
                v = v + h * k * (P * v + Q * u)
                x = x + h * v
        return np.array([x, v])

    c = frictionless(0.0, 0.0, 0.0)
    col_v, col_u = frictionless(0.0, 1.0, 0.0) - c, frictionless(0.0, 0.0, 1.0) - c
    soft = SoftFriction(h, n_sub, rk4, P, Q, 0.0, FA, REF, k)
    return TickMap(h * n_sub, col_v[0], col_v[1], col_u[0], col_u[1], coulomb=FRIC / GEAR, soft=soft), k
