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


SLIDE = (MASS, DAMP, GEAR, FRIC)  # another slide: the same four numbers, the same reference


def law(v, u, slide=SLIDE):
    """The friction force is whatever keeps the acceleration nearest the reference -REF*v, up to FRIC."""
    mass, damp, gear, fric = slide
    a0 = -damp / mass * v + gear / mass * u
    return float(np.median([a0 - fric / mass, -REF * v, a0 + fric / mass]))


def brute_step(x, v, u, h, rk4, k=1.0, slide=SLIDE):
    if not rk4:
        v = v + h * k * law(v, u, slide)
        return x + h * v, v
    k1 = law(v, u, slide)
    k2 = law(v + h / 2 * k1, u, slide)
    k3 = law(v + h / 2 * k2, u, slide)
    k4 = law(v + h * k3, u, slide)
    vs = (v, v + h / 2 * k1, v + h / 2 * k2, v + h * k3)
    return x + h * (vs[0] + 2 * vs[1] + 2 * vs[2] + vs[3]) / 6, v + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6


def soft_map(h, n_sub, rk4, slide=SLIDE):
    """The tick map, its six numbers probed from the frictionless substeps written here (as identification does)."""
    mass, damp, gear, fric = slide
    p, q = -damp / mass, gear / mass
    k = mass / (mass + h * damp) if not rk4 else 1.0

    def frictionless(x, v, u):
        for _ in range(n_sub):
            if rk4:
                f = lambda w: p * w + q * u  # noqa: E731
                k1, k2 = f(v), f(v + h / 2 * f(v))
                k3 = f(v + h / 2 * k2)
                k4 = f(v + h * k3)
                x += h * (v + 2 * (v + h / 2 * k1) + 2 * (v + h / 2 * k2) + (v + h * k3)) / 6
                v += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
            else:
                v = v + h * k * (p * v + q * u)
                x = x + h * v
        return np.array([x, v])

    c = frictionless(0.0, 0.0, 0.0)
    col_v, col_u = frictionless(0.0, 1.0, 0.0) - c, frictionless(0.0, 0.0, 1.0) - c
    soft = SoftFriction(h, n_sub, rk4, p, q, 0.0, fric / mass, REF, k)
    return TickMap(h * n_sub, col_v[0], col_v[1], col_u[0], col_u[1], coulomb=fric / gear, soft=soft), k
