"""Dry friction as a velocity-level soft constraint steps it: the exact law near zero velocity.

A simulator that models dry friction as a constraint on the velocity (MuJoCo's ``frictionloss``, solved without
regularization by its noslip pass) picks, at every evaluation of the dynamics, the friction force within
``|force| <= F`` that brings the acceleration closest to the constraint's reference ``-r*v``. The acceleration is
therefore the reference clipped to the band the friction can reach::

    f(v, u) = clip(-r*v, a0 - F', a0 + F'),      a0 = p*v + q*u + s,   F' = F/m

with ``a0`` the frictionless acceleration. Three regimes follow, with edges that are fixed velocities under a
constant input (``r + p > 0``)::

    v >= v_fwd = (F' - q*u - s)/(r + p)     f = a0 - F'    sliding forward: Coulomb's law
    v <= v_bwd = -(F' + q*u + s)/(r + p)    f = a0 + F'    sliding backward: Coulomb's law
    in between                              f = -r*v       unsaturated: e^(-r t) decay, whatever the input

Coulomb's law is the limit r -> inf. For a finite r the two differ only within ``F'/(r + p)`` of the velocity
``-(q*u + s)/(r + p)``: where the input exceeds the friction (``|q*u + s| > F'``) the unsaturated band lies on the
far side of v = 0 and the friction already opposes the velocity the axis is about to have (a brake near standstill is
weakened by F'); where it does not, the band holds 0 and the axis comes to rest in it exponentially, then sticks
(``f = 0`` at v = 0). With MuJoCo's defaults (timeconst 0.02 s, dmax 0.95: r = 105/s) the band is ~0.05 m/s wide
for accelerations of a few m/s^2, the last few milliseconds of every stop.

:class:`SoftFriction` steps that law with the simulator's integrator: classical RK4, or the semi-implicit Euler
family (``v+ = v + h*k*f(v, u)``, ``x+ = x + h*v+``, where ``k = m/(m + h*c)`` is the implicit damping factor of
MuJoCo's Euler, implicit and implicitfast on a damped slide). The substeps are what the simulator computes, to
rounding; :class:`~tmc_mujoco.core.discrete.TickMap` uses them where a period touches the unsaturated band and its
closed form elsewhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InvalidParameter


@dataclass(frozen=True)
class SoftFriction:
    """The per-substep law of a slide axis with velocity-level dry friction (see the module docstring).

    Attributes:
        step: the substep h [s] (the simulator's timestep).
        n_sub: substeps per control period.
        rk4: classical RK4 if True, else semi-implicit Euler with the implicit damping factor ``k``.
        p: d(a0)/dv [1/s] (minus damping over mass).
        q: d(a0)/du [m/s^2 per unit of input].
        s: the input-independent acceleration [m/s^2] (rounding of the gravity hold, say).
        friction: F' = friction force over mass [m/s^2], > 0.
        ref: r, the constraint's reference damping [1/s], with r + p > 0.
        k: the implicit damping factor (1 for RK4).
    """

    step: float
    n_sub: int
    rk4: bool
    p: float
    q: float
    s: float
    friction: float
    ref: float
    k: float = 1.0

    def __post_init__(self):
        for name in ("step", "p", "q", "s", "friction", "ref", "k"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InvalidParameter(f"soft friction {name} must be a finite number, got {value!r}")
        if not (self.step > 0.0 and self.n_sub >= 1 and self.friction > 0.0 and self.q != 0.0 and self.k > 0.0):
            raise InvalidParameter(
                f"soft friction needs step > 0, n_sub >= 1, friction > 0, q != 0 and k > 0, got step={self.step!r}, "
                f"n_sub={self.n_sub!r}, friction={self.friction!r}, q={self.q!r}, k={self.k!r}")
        if not self.ref + self.p > 0.0:
            raise InvalidParameter(
                f"soft friction reference damping {self.ref!r} 1/s must exceed the axis's own drift {self.p!r} 1/s")

    def acceleration(self, v: float, u: float) -> float:
        """f(v, u): the reference -r*v clipped to the band a0 -+ F'."""
        a0 = self.p * v + self.q * u + self.s
        return min(max(-self.ref * v, a0 - self.friction), a0 + self.friction)

    def edges(self, u: float) -> tuple[float, float]:
        """(v_bwd, v_fwd): at or below v_bwd the axis slides backward, at or above v_fwd forward, under input u."""
        w = self.q * u + self.s
        return -(self.friction + w) / (self.ref + self.p), (self.friction - w) / (self.ref + self.p)

    def margin(self, v: float, u: float) -> float:
        """A bound on how far the velocity (and any RK4 stage of it) moves in one period from v under input u while
        sliding."""
        w = abs(self.p * v) + abs(self.q * u + self.s) + self.friction
        return 2.0 * self.n_sub * self.step * self.k * w

    def substep(self, x: float, v: float, u: float) -> tuple[float, float]:
        h, f = self.step, self.acceleration
        if not self.rk4:
            v_next = v + h * self.k * f(v, u)
            return x + h * v_next, v_next
        k1 = f(v, u)
        v2 = v + 0.5 * h * k1
        k2 = f(v2, u)
        v3 = v + 0.5 * h * k2
        k3 = f(v3, u)
        v4 = v + h * k3
        k4 = f(v4, u)
        return x + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4), v + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def period(self, x: float, v: float, u: float) -> tuple[float, float]:
        """One control period (n_sub substeps) under input u."""
        for _ in range(self.n_sub):
            x, v = self.substep(x, v, u)
        return x, v


__all__ = ["SoftFriction"]
