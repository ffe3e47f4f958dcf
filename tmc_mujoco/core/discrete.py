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

Coulomb friction. A dry friction force of ``coulomb`` input units (the friction force over the actuator's gain) acts
like the input offset ``-sigma*friction_offset`` while the velocity keeps its sign sigma (``friction_offset`` has the
sign of delta, so it always opposes the motion): each tick is still the affine map above, with ``u - sigma*offset``
in place of u (:meth:`TickMap.sliding`). :meth:`TickMap.advance` follows the sign: where the velocity reaches 0 within
the horizon it stops there (the crossing instant from the effective arc, exact for the zero-order hold of the
continuous axis), sticks if ``|u| <= coulomb``, and otherwise slides on with the other sign.

A simulator's dry friction is Coulomb's law only while its friction constraint saturates: near zero velocity it
follows a regularized law (:mod:`.soft_friction`). A map that carries that law (``soft``) steps it substep by substep
wherever a period can touch the unsaturated band, and uses the closed form above everywhere else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from .arcs import arc, arc_f, log1p_ratio_f, phi1_f, phi2_f
from .soft_friction import SoftFriction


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
        coulomb: dry friction in input units (>= 0), not part of the six numbers above (see the module docstring).
        soft: the simulator's law near zero velocity, substep by substep (None: Coulomb's law down to v = 0).
    """

    period: float
    alpha: float
    beta: float
    gamma: float
    delta: float
    c1: float = 0.0
    c2: float = 0.0
    coulomb: float = 0.0
    soft: SoftFriction | None = None

    def __post_init__(self):
        for name in ("period", "alpha", "beta", "gamma", "delta", "c1", "c2", "coulomb"):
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
        if self.coulomb < 0.0:
            raise InvalidParameter(f"tick map coulomb must be >= 0 (input units), got {self.coulomb!r}")
        if self.soft is not None and (self.coulomb == 0.0 or abs(self.soft.n_sub * self.soft.step - self.period)
                                      > 1e-12 * self.period):
            raise InvalidParameter("tick map soft friction needs coulomb > 0 and n_sub*step equal to the period")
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
    def zero_order_hold(cls, a: float, b: float, period: float, coulomb: float = 0.0) -> TickMap:
        """The exact map of the continuous axis ``x2' = a*x2 + b*u`` under a zero-order hold of ``period`` [s].

        Its n-period form is the continuous arc itself (a' = a, A' = b*u, kappa = 1, no drift term), written so
        rather than recovered from the six numbers: on an unstable axis the round trip ``log(exp(a*h))/h`` would
        cost an ulp of a, amplified like e^(a*t) along a long arc.
        """
        z = a * period
        p1, p2 = phi1_f(z), phi2_f(z)
        tm = cls(period, period * p1, math.exp(z), b * period * period * p2, b * period * p1, coulomb=coulomb)
        tm._set(a_eff=a, acc_u=b, acc_c=0.0, kappa=1.0, pos_u=0.0, pos_c=0.0)
        return tm

    @property
    def effective_drift(self) -> float:
        """a' = log(beta)/h [1/s]: the drift of the continuous axis whose velocity decays as this map's does."""
        return self._a_eff

    @property
    def lead(self) -> float:
        """L [s]: how far this map's positions run ahead of its effective arc per unit of velocity gained under a
        constant input (``x_n ~ x_eff(t_n) + L*(v_n - v_0)``): 0 for the exact zero-order hold and RK4 (to O(h^5)),
        ~h/2 for semi-implicit Euler, which moves the position with the new velocity."""
        return self._pos_u / (self.period * self._acc_u)

    @property
    def friction_offset(self) -> float:
        """The friction as an input offset, with delta's sign: sliding with velocity sign sigma, the input acts as
        ``u - sigma*friction_offset``."""
        return math.copysign(self.coulomb, self.delta)

    def advance(self, x: float, v: float, u: float, n: int) -> tuple[float, float]:
        """The state after ``n`` >= 0 periods of constant input ``u`` from ``(x, v)`` (see the module docstring);
        with friction the velocity's sign is followed through 0."""
        if n == 0:
            return x, v
        if self.soft is not None:
            return self._advance_soft(x, v, u, n)
        if self.coulomb != 0.0:
            return self._advance_friction(x, v, u, float(n))
        dx, v_n = arc_f(self._a_eff, self._acc_u * u + self._acc_c, 0.0, v, n * self.period)
        return x + self._kappa * dx + n * (self._pos_u * u + self._pos_c), v_n

    def sliding(self, x: float, v: float, u: float, n, sigma: float) -> tuple[float, float]:
        """The affine map of ``n`` periods while sliding with velocity sign ``sigma`` (no check that it does)."""
        ue = u - sigma * self.friction_offset
        dx, v_n = arc_f(self._a_eff, self._acc_u * ue + self._acc_c, 0.0, v, n * self.period)
        return x + self._kappa * dx + n * (self._pos_u * ue + self._pos_c), v_n

    def _advance_friction(self, x: float, v: float, u: float, n: float) -> tuple[float, float]:
        for _ in range(3):  # at most: slide to rest, then slide on (constant input: v is monotone in between)
            if v == 0.0:
                if abs(u) <= self.coulomb:
                    return x, 0.0  # stuck: the friction takes the input
                sigma = math.copysign(1.0, self.delta * u)
            else:
                sigma = math.copysign(1.0, v)
            x_n, v_n = self.sliding(x, v, u, n, sigma)
            if v_n * sigma >= 0.0:
                return x_n, v_n
            acc = self._acc_u * (u - sigma * self.friction_offset) + self._acc_c
            den = acc + self._a_eff * v
            tau = -v / den * log1p_ratio_f(-self._a_eff * v / den)  # the instant v reaches 0 on the effective arc
            n0 = min(tau / self.period, n)
            x, _ = self.sliding(x, v, u, n0, sigma)
            v, n = 0.0, n - n0
        return x, v

    def _advance_soft(self, x: float, v: float, u: float, n: int) -> tuple[float, float]:
        soft = self.soft
        v_bwd, v_fwd = soft.edges(u)
        stuck = v_bwd <= 0.0 <= v_fwd  # the friction can hold the axis at rest under u
        while n > 0:
            if v == 0.0 and stuck:
                return x, 0.0
            margin = soft.margin(v, u)
            if v >= v_fwd + margin or v <= v_bwd - margin:  # sliding clear of the band: the closed form
                sigma = 1.0 if v >= v_fwd + margin else -1.0  # the regime, not v's sign: v_fwd < 0 under a push
                edge = v_fwd + margin if sigma > 0.0 else v_bwd - margin
                x_n, v_n = self.sliding(x, v, u, n, sigma)
                if sigma * (v_n - edge) >= 0.0:
                    return x_n, v_n
                k = int(min(n, self._time_to(v, edge, u, sigma) / self.period))
                while k > 0:  # the last whole period clear of the band (rounding may put k one too far)
                    x_k, v_k = self.sliding(x, v, u, k, sigma)
                    if sigma * (v_k - edge) >= 0.0:
                        x, v, n = x_k, v_k, n - k
                        break
                    k -= 1
                if k > 0:
                    continue
            x, v = soft.period(x, v, u)
            n -= 1
        return x, v

    def _time_to(self, v: float, edge: float, u: float, sigma: float) -> float:
        """The instant the effective arc sliding with sign sigma from velocity v reaches ``edge`` (inf: never)."""
        den = self._acc_u * (u - sigma * self.friction_offset) + self._acc_c + self._a_eff * v
        d = edge - v
        ratio = self._a_eff * d / den if den != 0.0 else -math.inf
        if den == 0.0 or ratio <= -1.0 or d / den < 0.0:
            return math.inf
        return d / den * log1p_ratio_f(ratio)

    def hold_input(self, v: float) -> float:
        """The input that keeps the velocity ``v`` for one period (a cruise): ``((1 - beta)*v - c2)/delta``, plus
        the friction offset of v's sign."""
        sigma = (v > 0.0) - (v < 0.0)
        return ((1.0 - self.beta) * v - self.c2) / self.delta + sigma * self.friction_offset

    def advance_many(self, x: float, v: float, u: float, n) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`advance` for an array ``n`` of period counts [shape (K,)]: the states along one constant input."""
        n = np.asarray(n, dtype=float)
        if self.coulomb != 0.0:  # the sign is followed state by state
            states = np.array([self.advance(x, v, u, k) for k in n.tolist()]).reshape(n.shape + (2,))
            return states[..., 0], states[..., 1]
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




def min_ticks(tm: TickMap, u_min: float, u_max: float, x0: tuple[float, float], target: float,
              n_guess: int, k1_guess: int | None = None, extra: int = 8, scan_limit: int = 5000) -> int | None:
    """The fewest periods N in which some inputs u_k in [u_min, u_max] take ``x0`` exactly to ``(target, 0)``.

    A state difference of a 2-dimensional map reached in N periods is met by inputs of which at most two are not at a
    bound (a vertex of the feasible set in input space has at least N - 2 active bounds); the optimum is bang-bang with
    one switch, so the candidates are ``n1`` periods of one bound, a free input, ``N - 2 - n1`` periods of the other
    bound and a free input, for either order of the bounds. ``n1`` is searched next to ``k1_guess`` (within 3) over
    the whole range of N first, and over all values only if that finds nothing.

    Args:
        tm: the plant's one-period map.
        u_min, u_max: the input bounds.
        x0: the start ([m], [m/s]).
        target: the set-point [m].
        n_guess: where to start looking (e.g. ceil(T*/h) of the continuous axis); N is searched from
            ``n_guess - extra`` to ``n_guess + extra``.
        k1_guess: the switch period to try first (e.g. the continuous switch time / h).
        extra: the half-width of the search in N.
        scan_limit: the full scan over n1 is skipped for N beyond this (its cost grows like N).

    Returns:
        N, or None if none in the searched range lands.
    """
    xi, v = x0[0] - target, x0[1]
    if xi == 0.0 and v == 0.0:
        return 0
    gp, gv = tm.input_response(1)
    slack = 1e-9 * max(abs(u_min), abs(u_max))

    def lands(first, n1, second, n):
        n2 = n - 2 - n1
        x, w = tm.advance(xi, v, first, n1)
        x, w = tm.advance(x, w, 0.0, 1)
        x, w = tm.advance(x, w, second, n2)
        fx, fv = tm.advance(x, w, 0.0, 1)
        ga_x, ga_v = tm.propagate(gp, gv, n2 + 1)
        det = ga_x * gv - ga_v * gp
        if det == 0.0:
            return False
        u_a = (-fx * gv + fv * gp) / det
        u_b = (-ga_x * fv + ga_v * fx) / det
        return u_min - slack <= u_a <= u_max + slack and u_min - slack <= u_b <= u_max + slack

    def n1_range(n, near):
        if not near:
            return range(0, n - 1)
        return range(max(0, k1_guess - 3), min(n - 2, k1_guess + 3) + 1) if k1_guess is not None else range(0)

    for near in (True, False):  # next to the continuous switch first: the full scan is the rare case
        if not near and n_guess > scan_limit:
            break
        for n in range(max(1, n_guess - extra), n_guess + extra + 1):
            if n == 1:
                u = -tm.advance(xi, v, 0.0, 1)[1] / gv
                x_end = tm.advance(xi, v, u, 1)[0]
                if u_min - slack <= u <= u_max + slack and abs(x_end) <= 1e-12 * max(1.0, abs(xi)):
                    return 1
                continue
            for first, second in ((u_max, u_min), (u_min, u_max)):
                if any(lands(first, n1, second, n) for n1 in n1_range(n, near)):
                    return n
    return None


__all__ = ["TickMap", "min_ticks"]
