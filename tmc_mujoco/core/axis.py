"""One prismatic axis ``x1' = x2, x2' = a*x2 + b*u`` with ``u in [u_min, u_max]``."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleStateError, InvalidParameter
from . import arcs, planner


def _finite(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise InvalidParameter(f"{name} must be a finite number, got {x!r}")
    return x


@dataclass(frozen=True)
class AxisModel:
    """Parameters of one axis.

    Attributes:
        a: drift coefficient [1/s]; ``-c/m`` for a damped axis (a < 0), any finite value allowed.
        b: input gain [(m/s^2)/unit of u], nonzero, either sign.
        u_max: upper input bound (> 0).
        u_min: lower input bound (< 0); defaults to ``-u_max``. Asymmetric bounds model a gravity-loaded axis
            whose input is the force above the hold force.
    """

    a: float
    b: float
    u_max: float
    u_min: float | None = None

    def __post_init__(self):
        a = _finite("a", self.a)
        b = _finite("b", self.b)
        u_max = _finite("u_max", self.u_max)
        u_min = -u_max if self.u_min is None else _finite("u_min", self.u_min)
        if b == 0.0:
            raise InvalidParameter("b must be nonzero (the input must act on the axis), got 0.0")
        if u_max <= 0.0:
            raise InvalidParameter(f"u_max must be > 0, got {u_max!r}")
        if u_min >= 0.0:
            raise InvalidParameter(f"u_min must be < 0 (the hold input 0 must lie inside the bounds), got {u_min!r}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "u_max", u_max)
        object.__setattr__(self, "u_min", u_min)

    # --- accelerations -------------------------------------------------------------------------------------
    @property
    def acc_pos(self) -> float:
        """The positive extreme acceleration ``max(b*u_max, b*u_min)`` [m/s^2]."""
        return max(self.b * self.u_max, self.b * self.u_min)

    @property
    def acc_neg(self) -> float:
        """The negative extreme acceleration ``min(b*u_max, b*u_min)`` [m/s^2]."""
        return min(self.b * self.u_max, self.b * self.u_min)

    @property
    def velocity_bounds(self) -> tuple[float, float]:
        """Open interval ``(lo, hi)`` [m/s] of velocities from which the target is reachable."""
        return planner.velocity_band(self.a, self.acc_pos, self.acc_neg)

    def is_feasible(self, x2) -> np.ndarray:
        """Whether the target is reachable from velocity ``x2`` [m/s] (elementwise)."""
        return planner.in_band(self.a, self.acc_pos, self.acc_neg, np.asarray(x2, dtype=float))

    def scaled(self, a_scale: float = 1.0, b_scale: float = 1.0, bound_scale: float = 1.0) -> AxisModel:
        """A copy with ``a``, ``b`` and both bounds multiplied by the given factors."""
        return AxisModel(self.a * a_scale, self.b * b_scale, self.u_max * bound_scale, self.u_min * bound_scale)

    # --- the switching curve and the bang-bang law ---------------------------------------------------------
    def switching_function(self, x1, x2, target=0.0):
        """Paper eq. (23), generalized to asymmetric bounds; broadcasts over its inputs.

        ``s = (x1 - target) - Gamma(x2)``, where ``Gamma`` is the curve of states that reach the target with the
        extreme input of their branch (``x2 < 0``: the positive acceleration, ``x2 > 0``: the negative one). For
        symmetric bounds this is the paper's ``s`` for either sign of b. s > 0 right of the curve. Outside the
        feasible band (a > 0) s is -inf below it and +inf above it.
        """
        xi = np.asarray(x1, dtype=float) - np.asarray(target, dtype=float)
        return planner.switching_function(self.a, self.acc_pos, self.acc_neg, xi, x2)

    @property
    def u_pos(self) -> float:
        """The bound that gives :attr:`acc_pos` (u_max if b > 0, else u_min)."""
        return self.u_max if self.b > 0 else self.u_min

    @property
    def u_neg(self) -> float:
        """The bound that gives :attr:`acc_neg`."""
        return self.u_min if self.b > 0 else self.u_max

    def bang(self, acc: float) -> float:
        """The bound whose acceleration is ``acc`` (exactly the bound, not ``acc/b`` rounded)."""
        return self.u_pos if acc == self.acc_pos else self.u_neg

    def control(self, x1, x2, target=0.0):
        """Bang-bang law, paper eq. (24) generalized: the extreme input that decelerates toward the curve.

        ``s > 0``: the input giving ``A_neg``; ``s < 0``: ``A_pos``; on ``s == 0`` the input of the branch the state
        is on; 0 (the hold input) at the target.
        """
        x2 = np.asarray(x2, dtype=float)
        s = self.switching_function(x1, x2, target)
        u_pos, u_neg = self.u_pos, self.u_neg
        on = np.where(x2 > 0.0, u_neg, np.where(x2 < 0.0, u_pos, 0.0))
        return np.where(s > 0.0, u_neg, np.where(s < 0.0, u_pos, on))

    # --- minimum time -----------------------------------------------------------------------------------------
    def min_time(self, x1, x2, target=0.0):
        """Minimum time T* [s] to the target at rest, vectorized; inf where infeasible, nan where an input is nan."""
        xi = np.asarray(x1, dtype=float) - np.asarray(target, dtype=float)
        sol = planner.solve(self.a, self.acc_pos, self.acc_neg, xi, x2)
        return sol.duration

    def plan(self, x0, target=0.0) -> MinTimePlan:
        """The exact time-optimal plan from ``x0 = (x1, x2)`` to ``(target, 0)``.

        Raises:
            InvalidParameter: x0 or target is not finite, or x0 is not a pair.
            InfeasibleStateError: a > 0 and x2 is outside :attr:`velocity_bounds`.
        """
        try:
            x1, x2 = x0
        except (TypeError, ValueError):
            raise InvalidParameter(f"x0 must be a pair (x1, x2), got {x0!r}") from None
        x1 = _finite("x0[0]", x1)
        x2 = _finite("x0[1]", x2)
        target = _finite("target", target)
        if not planner.in_band(self.a, self.acc_pos, self.acc_neg, x2):
            lo, hi = self.velocity_bounds
            raise InfeasibleStateError(
                f"x0[1] = {x2!r} m/s is outside the feasible velocity band ({lo!r}, {hi!r}) "
                f"of an unstable axis (a = {self.a!r} > 0)"
            )
        t1, t2, acc1, acc2 = planner.solve_one(self.a, self.acc_pos, self.acc_neg, x1 - target, x2)
        plan = MinTimePlan(self, (x1, x2), target, t1, t2, acc1, acc2)
        if not (math.isfinite(plan.duration) and all(map(math.isfinite, plan.switch_state))):
            raise InvalidParameter(
                f"x0 = ({x1!r}, {x2!r}) with target {target!r} is too large to plan in double precision "
                "(squares of the state overflow)"
            )
        return plan


@dataclass(frozen=True)
class MinTimePlan:
    """A time-optimal plan: ``controls[0]`` for ``switch_time`` seconds, then ``controls[1]`` until ``duration``.

    Attributes:
        axis: the axis model.
        x0: initial state ([m], [m/s]).
        target: target position [m].
        switch_time: duration of the first arc [s] (0 if x0 is on the switching curve).
        final_time: duration of the final arc along the curve [s].
        acc1, acc2: accelerations of the two arcs [m/s^2].
    """

    axis: AxisModel
    x0: tuple[float, float]
    target: float
    switch_time: float
    final_time: float
    acc1: float
    acc2: float

    @property
    def duration(self) -> float:
        """T* [s]."""
        return self.switch_time + self.final_time

    @property
    def at_target(self) -> bool:
        return self.duration == 0.0

    @property
    def controls(self) -> tuple[float, float]:
        """(u before the switch, u after); (0, 0) if already at the target."""
        if self.at_target:
            return (0.0, 0.0)
        return (self.axis.bang(self.acc1), self.axis.bang(self.acc2))

    @property
    def switch_state(self) -> tuple[float, float]:
        """State at the switch ([m], [m/s]): on the switching curve, ``final_time`` from the target."""
        xi, v = arcs.arc_to_origin_f(self.axis.a, self.acc2, self.final_time)
        return (xi + self.target, v)

    def state_at(self, t):
        """State at time(s) ``t`` [s] from the plan's start; shape ``t.shape + (2,)``; the target after ``duration``."""
        t = np.asarray(t, dtype=float)
        a = self.axis.a
        x1_0, x2_0 = self.x0
        x_a, v_a = arcs.arc(a, self.acc1, x1_0 - self.target, x2_0, np.minimum(t, self.switch_time))
        # The final arc is evaluated backward from the target, so state_at(duration) is the target exactly.
        tau = np.clip(self.duration - t, 0.0, self.final_time)
        x_b, v_b = arcs.arc_to_origin(a, self.acc2, tau)
        first = t < self.switch_time
        x = np.where(first, x_a, x_b) + self.target
        v = np.where(first, v_a, v_b)
        return np.stack([x, v], axis=-1)

    def control_at(self, t):
        """Input at time(s) ``t`` [s]; the hold input 0 from ``duration`` on."""
        t = np.asarray(t, dtype=float)
        u1, u2 = self.controls
        return np.where(t < self.switch_time, u1, np.where(t < self.duration, u2, 0.0))
