"""PTOS: the proximate time-optimal servomechanism of hard-disk-drive practice, for ``x2' = a*x2 + b*u``.

Classic PTOS (Workman, for a double integrator with acceleration bound A) is ``u = sat(k2*(f(e) - x2))`` with
``e = target - x1``, ``f(e) = sgn(e)*(sqrt(2*alpha*A*|e|) - A/k2)`` outside a linear zone ``|e| <= y_l`` and
``f(e) = (k1/k2)*e`` inside it. Here it is generalized to a drift ``a`` (any sign) without changing its structure:

* the square-root curve is replaced by the exact switching curve of the axis with the extreme accelerations
  discounted by ``alpha < 1``: ``V_alpha(e)`` is the velocity on that curve at distance ``e`` from the target (for
  a = 0 it is exactly ``sqrt(2*alpha*A*|e|)``);
* the drift is compensated, ``b*u = k2*(f(e) - x2) - a*x2`` (then saturated to the bounds), so inside the bounds the
  closed loop is the classic double-integrator PTOS;
* the offset ``A/k2`` becomes ``(a*V + alpha*A_brake)/k2``, the acceleration needed to follow the discounted curve,
  divided by the velocity gain (for a = 0 it is ``alpha*A/k2``; Workman's ``A/k2`` is slightly more conservative);
* the linear zone is the tangent from the origin to the outer ``f``: ``y_l`` solves ``f(y) = y*f'(y)`` and
  ``k1 = k2*f'(y_l)``, so ``f`` is continuous with a continuous slope (for a = 0 this gives Workman's
  ``k1 = alpha*k2^2/2``, ``y_l = 2*A*alpha/k1``... with the offset above). Near the target the loop is
  ``xi'' + k2*xi' + k1*xi = 0``: damping ratio ``k2/(2*sqrt(k1))``.

The margin ``(1 - alpha)`` of the input is what absorbs model error and sampling; the price is a longer move.
"""

from __future__ import annotations

import math

from ..core import planner, roots
from ..errors import InvalidParameter
from .base import AxisController, Option

# Below this speed [m/s] a frictional axis counts as at rest for the friction feed-forward.
_REST_VELOCITY = 1e-9


class PTOS(AxisController):
    """Proximate time-optimal servomechanism.

    Args:
        model, period: as for every controller.
        alpha: acceleration discount of the switching curve, 0 < alpha < 1.
        k2: velocity-loop gain [1/s] (the acceleration commanded per m/s of velocity error).
        band: a simulator's friction band near standstill [m/s], where its friction is a stiff damper rather than
            Coulomb's constant (0: none). Moving away from the target inside it, the feed-forward takes the friction
            of the push's sign: the velocity's would push on with the whole friction while the band's damping
            resists only as much as it is pushed.
    """

    name = "ptos"
    options = {
        "ptos_alpha": Option("alpha", "number", "acceleration discount of the switching curve, in (0, 1) [-]"),
        "ptos_k2": Option("k2", "number", "velocity-loop gain [1/s]"),
    }

    def __init__(self, model, period, alpha: float = 0.9, k2: float = 20.0, band: float = 0.0):
        super().__init__(model, period)
        self.band = float(band)
        if not 0.0 < alpha < 1.0:
            raise InvalidParameter(f"PTOS alpha must be in (0, 1), got {alpha!r}")
        if not k2 > max(model.a, 0.0):
            raise InvalidParameter(f"PTOS k2 must be > max(a, 0) = {max(model.a, 0.0)!r} 1/s, got {k2!r}")
        self.alpha = float(alpha)
        self.k2 = float(k2)
        self._zones = {}
        self._zone = self._zone_for(model)

    # --- the discounted curve ------------------------------------------------------------------------------
    def _acc(self, m, sign):
        """Discounted braking acceleration of the branch toward a target at distance sign*|e|."""
        return self.alpha * (m.acc_neg if sign > 0 else m.acc_pos)

    def velocity_on_curve(self, e: float, m=None) -> float:
        """``V_alpha(e)`` [m/s]: velocity on the discounted curve at position error ``e = target - x1`` [m]."""
        m = m or self.model
        if e == 0.0:
            return 0.0
        sign = 1.0 if e > 0.0 else -1.0
        acc = self._acc(m, sign)  # brake: opposite sign to e
        ap, an = self.alpha * m.acc_pos, self.alpha * m.acc_neg
        edge = abs(acc) / m.a if m.a > 0.0 else math.inf  # |V| stays below the discounted band edge
        target = -e  # curve position xi = x1 - target

        def fun(v):
            # g(v) = sign*(Gamma(sign*v) + e): |e| at v = 0, decreasing to -inf at the edge; g' = Gamma'(sign*v).
            # Newton wants an increasing function: -g and -g' (negation is exact).
            g = sign * (planner.curve_position_f(m.a, ap, an, sign * v) - target)
            w = m.a * sign * v + acc
            slope = sign * v / w if w != 0.0 else 0.0
            return -g, -slope

        v = roots.newton_f(
            fun, min(math.sqrt(2.0 * abs(acc) * abs(e)), 0.5 * edge), 0.0, edge, inclusive=True,
            stop=lambda v, new, lo, hi: abs(new - v) <= 1e-15 * max(1.0, v),
        )
        return sign * v

    def _outer(self, e, m):
        """Outer-zone f(e) and its slope f'(e)."""
        sign = 1.0 if e > 0.0 else -1.0
        acc = self._acc(m, sign)
        vel = self.velocity_on_curve(e, m)
        need = m.a * vel + acc  # acceleration along the discounted curve (braking)
        f = vel + need / self.k2
        dv_de = -need / vel if vel != 0.0 else math.inf  # along the curve: d(xi)/dv = v/(a v + A), e = -xi
        return f, dv_de * (1.0 + m.a / self.k2)

    def _zone_for(self, m):
        key = (m.a, m.acc_pos, m.acc_neg)
        if key in self._zones:
            return self._zones[key]
        zone = {}
        for sign in (1.0, -1.0):
            acc = abs(self._acc(m, sign))
            # bracket y with g(y) = |f(y)| - y*|f'(y)| < 0 at lo and > 0 at hi
            lo = 1e-12 * max(1.0, acc / self.k2**2)
            hi = max(1.0, 4.0 * acc / self.k2**2)
            for _ in range(200):
                f, df = self._outer(sign * hi, m)
                if sign * f - hi * df > 0.0:
                    break
                hi *= 2.0
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                f, df = self._outer(sign * mid, m)
                if sign * f - mid * df > 0.0:
                    hi = mid
                else:
                    lo = mid
                if hi - lo <= 1e-14 * hi:
                    break
            y_l = hi
            f, df = self._outer(sign * y_l, m)
            zone[sign] = (y_l, self.k2 * (sign * f) / y_l)  # (y_l, k1)
        self._zones[key] = zone
        return zone

    @property
    def linear_zone(self) -> dict:
        """``{"y_l_pos", "k1_pos", "y_l_neg", "k1_neg"}``: zone half-widths [m] and position gains [1/s^2]."""
        z = self._zone
        return {"y_l_pos": z[1.0][0], "k1_pos": z[1.0][1], "y_l_neg": z[-1.0][0], "k1_neg": z[-1.0][1]}

    def set_target(self, target, bound_scale=1.0):
        super().set_target(target, bound_scale)
        self._zone = self._zone_for(self.model)

    def f(self, e: float) -> float:
        """The velocity reference ``f(e)`` [m/s]."""
        if e == 0.0:
            return 0.0
        sign = 1.0 if e > 0.0 else -1.0
        y_l, k1 = self._zone[sign]
        if abs(e) <= y_l:
            return k1 / self.k2 * e
        return self._outer(e, self.model)[0]

    def __call__(self, x1, x2):
        m = self.model
        e = self.target - x1
        acc_cmd = self.k2 * (self.f(e) - x2) - m.a * x2
        u = acc_cmd / m.b
        if m.coulomb and u != 0.0:
            # Coulomb feed-forward: the friction of the velocity's sign, or of the push's at rest (where a residue
            # of the friction law's decay, ~1e-20 m/s, has no direction)
            rest = abs(x2) <= _REST_VELOCITY or (abs(x2) <= self.band and x2 * e < 0.0)
            u += math.copysign(m.coulomb, u if rest else x2)
        return self._clip(u)
