"""The constant-input arcs of a line profile (``s'' = a*s' + c``: times, distances and speeds in closed form) and
the Newton solves of the switch for the duration of the lingering arc (see :mod:`.line`)."""

from __future__ import annotations

import math

from . import roots
from .arcs import log1p_ratio_f, phi1_f, phi2_f

ACCELERATE, CRUISE, BRAKE = "accelerate", "cruise", "brake"
_EPS = roots.EPS


def arc_time(a: float, c: float, v_from: float, v_to: float) -> float:
    """Time [s] for ``v' = a*v + c`` to go from ``v_from`` to ``v_to`` (``a*v_from + c`` of the direction)."""
    rate = a * v_from + c
    dv = v_to - v_from
    if rate == 0.0 or math.isinf(dv):  # from an equilibrium speed, or to an unbounded one: never
        return math.inf if dv != 0.0 else 0.0
    w = a * dv / rate
    return math.inf if w <= -1.0 else dv / rate * log1p_ratio_f(w)


def dist_up(a: float, c: float, v_lo: float, t: float) -> float:
    """Distance [m] covered in ``t`` accelerating from ``v_lo`` (positive terms only)."""
    z = a * t
    return v_lo * t * phi1_f(z) + c * t * t * phi2_f(z)


def dist_down(a: float, c: float, v_lo: float, t: float) -> float:
    """Distance [m] covered in the last ``t`` of a braking arc that ends at ``v_lo`` (evaluated backward: both terms
    positive, since c < 0)."""
    z = -a * t
    return v_lo * t * phi1_f(z) - c * t * t * phi2_f(z)


def speed_up(a: float, c: float, v_lo: float, t: float) -> float:
    z = a * t
    return v_lo * math.exp(z) + c * t * phi1_f(z)


def speed_down(a: float, c: float, v_lo: float, t: float) -> float:
    """Speed ``t`` before the end of a braking arc that ends at ``v_lo``."""
    z = -a * t
    return v_lo * math.exp(z) - c * t * phi1_f(z)


def _guess(rest: float, rate: float, t_hi: float) -> float:
    """A start for the arc duration [s]: the double integrator's time over the distance left, inside the bracket."""
    t = math.sqrt(max(rest, 0.0) / rate) if rate > 0.0 else 1.0
    return min(t, 0.5 * t_hi) if t > 0.0 else 0.5 * t_hi if math.isfinite(t_hi) else 1.0


def switch_on_accel(pu, pd, w0, w1, base_up, base_dn, length) -> float:
    """Peak speed from the root in the accelerating arc's duration tau (from w0)."""
    _, _, au, cu, _ = pu
    _, _, ad, cd, _ = pd
    rate0 = au * w0 + cu
    # up to a terminal speed the arc never ends: a finite bracket from the rounded time would cut the root off
    t_hi = math.inf if au < 0.0 and w1 >= -cu / au else arc_time(au, cu, w0, w1)

    def fun(tau):
        v = speed_up(au, cu, w0, tau)
        sig = arc_time(ad, cd, v, w0) if v > w0 else 0.0
        r = base_up + dist_up(au, cu, w0, tau) + base_dn + dist_down(ad, cd, w0, sig) - length
        dv = rate0 * math.exp(au * tau)  # Up(v), exact near a terminal speed
        return r, v + dv * v / -(ad * v + cd)

    tau = roots.newton_f(fun, _guess(length - base_up - base_dn, rate0, t_hi), 0.0, t_hi,
                         rtol=2.0 * _EPS, final_small_step=True)
    tau = max(tau, 0.0)
    return min(speed_up(au, cu, w0, tau), w1), (ACCELERATE, w0, tau)


def switch_on_brake(pu, pd, w0, w1, base_up, base_dn, length) -> float:
    """Peak speed from the root in the braking arc's duration sigma (down to w0), below a brake-speed limit."""
    _, _, au, cu, _ = pu
    _, _, ad, cd, _ = pd
    rate0 = ad * w0 + cd
    t_hi = arc_time(ad, cd, w1, w0) if w1 < -cd / ad else math.inf

    def fun(sig):
        v = speed_down(ad, cd, w0, sig)
        tau = arc_time(au, cu, w0, v) if v > w0 else 0.0
        r = base_up + dist_up(au, cu, w0, tau) + base_dn + dist_down(ad, cd, w0, sig) - length
        dv = -rate0 * math.exp(-ad * sig)  # -Lo(v), exact near the brake-speed limit
        return r, v + dv * v / (au * v + cu)

    sig = roots.newton_f(fun, _guess(length - base_up - base_dn, -rate0, t_hi), 0.0, t_hi,
                         rtol=2.0 * _EPS, final_small_step=True)
    sig = max(sig, 0.0)
    return min(speed_down(ad, cd, w0, sig), w1), (BRAKE, w0, sig)
