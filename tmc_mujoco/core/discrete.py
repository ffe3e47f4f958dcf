"""One control period of an axis as the simulator actually steps it: an exact affine map.

A sampled controller holds its input for one period h. The continuous axis ``x1' = x2, x2' = a*x2 + b*u`` then
moves by its zero-order-hold map, but a simulator steps a slightly different discrete plant: MuJoCo's Euler
integrator (semi-implicit, damping implicit), ``implicit`` and ``implicitfast`` differ from the continuous map by
O(h) per period, RK4 by O(h^5). For a linear axis without position feedback (no springs, no coupling) every one of
them is affine in the state and the input, with the same shape as the continuous map::

    x+ = x + alpha*v + gamma*u + c1
    v+ =     beta*v  + delta*u + c2

so planning on these six numbers, read off the compiled model (see :mod:`tmc_mujoco.sim.plant`), lands exactly where
the simulator does, whatever the integrator.

n periods under a constant input, in closed form. With ``lambda = log(beta)`` (beta > 0) and ``w = delta*u + c2``,
``S_n = sum_{k<n} beta^k = n*phi1(n*lambda)/phi1(lambda)`` and ``sum_{k<n} S_k = n*(n*phi2(n*lambda) -
phi2(lambda))/phi1(lambda)**2``, so, with ``t = n*h``::

    v_n = e^(a' t)*v + A'*t*phi1(a' t)                       a' = lambda/h,  A' = w/(h*phi1(lambda))
    x_n = x + kappa*(v*t*phi1(a' t) + A'*t^2*phi2(a' t)) + n*(p - alpha*w*phi2(lambda)/phi1(lambda)**2)

where ``kappa = alpha/(h*phi1(lambda))`` and ``p = gamma*u + c1``: a continuous arc of an *effective* drift a' and
acceleration A', its displacement scaled by kappa, plus a constant drift per period. For the exact zero-order hold
(``beta = e^(ah)``, ``alpha = h*phi1(ah)``, ``delta = b*h*phi1(ah)``, ``gamma = b*h^2*phi2(ah)``) kappa = 1, a' = a,
A' = b*u and the drift term vanishes: the continuous arc. The series of phi1 and phi2 keep beta -> 1 (a -> 0) on the
same code path without cancellation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from .arcs import arc, arc_f, phi1_f, phi2_f


@dataclass(frozen=True)
class TickMap:
    """The exact one-period map of an axis: ``x+ = x + alpha*v + gamma*u + c1``, ``v+ = beta*v + delta*u + c2``.

    Attributes:
        period: the control period h [s].
        alpha: dx+/dv [s].
        beta: dv+/dv, > 0.
        gamma: dx+/du [m per unit of u].
        delta: dv+/du [m/s per unit of u], nonzero.
        c1, c2: the state-independent part [m], [m/s] (rounding of the gravity hold, say).
    """

    period: float
    alpha: float
    beta: float
    gamma: float
    delta: float
    c1: float = 0.0
    c2: float = 0.0

    def __post_init__(self):
        for name in ("period", "alpha", "beta", "gamma", "delta", "c1", "c2"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InvalidParameter(f"tick map {name} must be a finite number, got {value!r}")
        if self.period <= 0.0:
            raise InvalidParameter(f"tick map period must be > 0 s, got {self.period!r}")
        if self.beta <= 0.0:
            raise InvalidParameter(
                f"tick map beta = dv+/dv must be > 0, got {self.beta!r}: the period is too long for this axis's "
                "damping (the integrator reverses the velocity within one period)"
            )
        if self.delta == 0.0:
            raise InvalidParameter("tick map delta = dv+/du must be nonzero: the input does not move the axis")
        lam = math.log(self.beta)
        p1, p2 = phi1_f(lam), phi2_f(lam)
        h = self.period
        drift_per_w = self.alpha * p2 / (p1 * p1)
        self._set(a_eff=lam / h, acc_u=self.delta / (h * p1), acc_c=self.c2 / (h * p1), kappa=self.alpha / (h * p1),
                  pos_u=self.gamma - self.delta * drift_per_w, pos_c=self.c1 - self.c2 * drift_per_w)

    def _set(self, **coefficients):
        for name, value in coefficients.items():
            object.__setattr__(self, f"_{name}", value)

    @classmethod
    def zero_order_hold(cls, a: float, b: float, period: float) -> TickMap:
        """The exact map of the continuous axis ``x2' = a*x2 + b*u`` under a zero-order hold of ``period`` [s].

        Its n-period form is the continuous arc itself (a' = a, A' = b*u, kappa = 1, no drift term), written so
        rather than recovered from the six numbers: on an unstable axis the round trip ``log(exp(a*h))/h`` would
        cost an ulp of a, amplified like e^(a*t) along a long arc.
        """
        z = a * period
        p1, p2 = phi1_f(z), phi2_f(z)
        tm = cls(period, period * p1, math.exp(z), b * period * period * p2, b * period * p1)
        tm._set(a_eff=a, acc_u=b, acc_c=0.0, kappa=1.0, pos_u=0.0, pos_c=0.0)
        return tm

    @property
    def effective_drift(self) -> float:
        """a' = log(beta)/h [1/s]: the drift of the continuous axis whose velocity decays as this map's does."""
        return self._a_eff

    def advance(self, x: float, v: float, u: float, n: int) -> tuple[float, float]:
        """The state after ``n`` >= 0 periods of constant input ``u`` from ``(x, v)`` (see the module docstring)."""
        if n == 0:
            return x, v
        dx, v_n = arc_f(self._a_eff, self._acc_u * u + self._acc_c, 0.0, v, n * self.period)
        return x + self._kappa * dx + n * (self._pos_u * u + self._pos_c), v_n

    def advance_many(self, x: float, v: float, u: float, n) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`advance` for an array ``n`` of period counts [shape (K,)]: the states along one constant input."""
        n = np.asarray(n, dtype=float)
        dx, v_n = arc(self._a_eff, self._acc_u * u + self._acc_c, 0.0, v, n * self.period)
        return x + self._kappa * dx + n * (self._pos_u * u + self._pos_c), v_n

    def propagate(self, x: float, v: float, n: int) -> tuple[float, float]:
        """The linear part alone (no input, no constant term): how a state difference evolves over ``n`` periods."""
        if n == 0:
            return x, v
        dx, v_n = arc_f(self._a_eff, 0.0, 0.0, v, n * self.period)
        return x + self._kappa * dx, v_n

    def input_response(self, n: int) -> tuple[float, float]:
        """d(state after n periods)/du: the effect of one unit of input held for ``n`` periods, from rest."""
        if n == 0:
            return 0.0, 0.0
        dx, v_n = arc_f(self._a_eff, self._acc_u, 0.0, 0.0, n * self.period)
        return self._kappa * dx + n * self._pos_u, v_n


__all__ = ["TickMap"]
