"""Refitting an axis's one-tick map from the ticks a controller saw: a model error measured, not endured.

The exact law (:class:`~tmc_mujoco.control.exact.ExactSampled`) calls it once a re-plan follows a tick whose velocity
was not its map's prediction; see its ``_FIT_TICKS`` for when.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math

import numpy as np

from ..core.arcs import phi1_f
from ..core.discrete import TickMap
from ..errors import InvalidParameter

__all__ = ["refit_tick_map"]


def refit_tick_map(tm: TickMap, seen, min_ticks: int, tol: float, load: float = 0.0) -> tuple[TickMap, float] | None:
    """The map ``v+ = beta*v + delta*(u + load) + c2`` fitted (least squares) to ``seen`` [(v, u applied, v one tick
    later)], with alpha and gamma carried over as the effective arc implies, and the steady load it implies [units
    of u]; None if the ticks do not determine one map: fewer than ``min_ticks`` usable ticks, one input only (a gain
    error and a constant load look the same), or a residual above ``tol`` of the input's effect (a load that changed
    within the window, say). c2 is the map's own: the fitted constant beyond it is the load.

    With dry friction the sliding ticks (one velocity sign throughout, clear of the band where the simulator's
    friction is not saturated) are fitted with the friction as a third unknown, ``v+ = beta*v + delta*(u + load) -
    sigma*g + c2`` with ``load`` as estimated so far (a constant load and a friction error look the same while the
    sign holds). The simulator's friction law near standstill (``soft``) is carried over with the fitted drift, gain
    and friction."""
    if len(seen) < min_ticks:
        return None
    v, u, v_next = (np.array(c) for c in zip(*seen, strict=True))
    sigma = np.sign(v)
    if tm.coulomb:
        clear, top = 0.0, float(np.max(np.abs(u)))
        if tm.soft is not None:
            clear = 2.0 * max(abs(e) for w in (-top, top) for e in tm.soft.edges(w))
        sliding = (sigma != 0.0) & (sigma == np.sign(v_next)) & (np.abs(v) > clear) & (np.abs(v_next) > clear)
        v, u, v_next, sigma = v[sliding], u[sliding], v_next[sliding], sigma[sliding]
        if v.size < min_ticks:
            return None
    if not float(np.ptp(u)) > 1e-6 * float(np.max(np.abs(u))):
        return None
    one_sign = tm.coulomb and bool(np.all(sigma == sigma[0]))
    got = None
    if tm.coulomb and not (one_sign and load != 0.0):
        rows = np.column_stack([v, u + load, -sigma])
        (beta, delta, g), *_ = np.linalg.lstsq(rows, v_next - tm.c2, rcond=None)
        coulomb = float(g / delta) if delta * tm.delta > 0.0 else -1.0
        if beta > 0.0 and coulomb >= -tol * float(np.max(np.abs(u + load))):
            got = rows @ (beta, delta, g) + tm.c2, max(coulomb, 0.0)
        elif not one_sign:
            return None
        # else a negative friction under one velocity sign: the constant is a load the friction cannot explain
    if one_sign and got is None:
        # Under one velocity sign a load and a friction error look the same. Where a load has been seen, or the
        # friction fitted would be negative, the friction's deceleration is kept (a gain error changes the friction
        # in input units, not its effect) and the constant is the load
        drag = sigma * tm.delta * tm.friction_offset
        rows = np.column_stack([v, u, np.ones_like(v)])
        (beta, delta, c2), *_ = np.linalg.lstsq(rows, v_next + drag, rcond=None)
        if not (beta > 0.0 and delta * tm.delta > 0.0):
            return None
        fit, coulomb = rows @ (beta, delta, c2) - drag, float(tm.coulomb * tm.delta / delta)
        load = float((c2 - tm.c2) / delta)
    elif tm.coulomb:
        fit, coulomb = got
        u = u + load
    else:
        rows = np.column_stack([v, u, np.ones_like(v)])
        (beta, delta, c2), *_ = np.linalg.lstsq(rows, v_next, rcond=None)
        if not (beta > 0.0 and delta * tm.delta > 0.0):
            return None
        fit, coulomb = rows @ (beta, delta, c2), 0.0
        if abs(c2 - tm.c2 - delta * load) > tol * float(np.max(np.abs(delta * u))):
            load = float((c2 - tm.c2) / delta)  # else the load known so far, to the fit's resolution
    if float(np.max(np.abs(fit - v_next))) > tol * float(np.max(np.abs(delta * u))):
        return None
    beta, delta = float(beta), float(delta)
    lam0, lam = math.log(tm.beta), math.log(beta)
    ratio = delta / tm.delta
    fitted = TickMap(tm.period, tm.alpha * phi1_f(lam) / phi1_f(lam0), beta, tm.gamma * ratio, delta, tm.c1, tm.c2,
                     coulomb=coulomb, soft=_soft_on(tm, (lam - lam0) / tm.period, ratio, coulomb))
    return fitted, load


def _soft_on(tm: TickMap, drift: float, ratio: float, coulomb: float):
    """The simulator's friction law of ``tm`` on the fitted axis (drift added, gain scaled by ratio), or None."""
    if tm.soft is None or coulomb <= 0.0:
        return None
    p, q = tm.soft.p + drift, tm.soft.q * ratio
    den = 1.0 if tm.soft.rk4 else 1.0 - tm.soft.step * p  # Euler's implicit damping m/(m + h*c) = 1/den
    with contextlib.suppress(InvalidParameter):  # a fit no such law describes: Coulomb's to standstill
        k = tm.soft.k if tm.soft.rk4 else (1.0 / den if den > 0.0 else -1.0)
        return dataclasses.replace(tm.soft, p=p, q=q, friction=coulomb * abs(q), k=k)
    return None
