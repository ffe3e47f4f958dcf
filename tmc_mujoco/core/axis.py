"""One prismatic axis ``x1' = x2, x2' = a*x2 + b*u`` with ``u in [u_min, u_max]``."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleStateError, InvalidParameter
from . import arcs, planner

# Representable ranges (the README's "Known limits"). Durations enter the solver squared (K(t2) ~ t2^2, T^2 ~ |xi|/|A|,
# (v/A)^2), so T* must lie between ~sqrt(DBL_MIN) and ~sqrt(DBL_MAX) (2^-8 of it, room for the O(1) factors); the
# axis's length scale |A|/a^2 must be a normal float. On an unstable axis e^(a*t) overflows beyond a*t = ln(DBL_MAX).
_TINY = sys.float_info.min
_T_MIN = math.sqrt(_TINY)
_T_MAX = math.sqrt(sys.float_info.max) * 2.0**-8
_T_MAX_SQ = _T_MAX * _T_MAX
_LOG_HUGE = math.log(sys.float_info.max)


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
        for name, u in (("u_max", u_max), ("u_min", u_min)):
            acc = abs(b * u)
            if not _TINY <= acc <= sys.float_info.max:
                raise InvalidParameter(
                    f"|b*{name}| = {acc!r} m/s^2 (b = {b!r}, {name} = {u!r}) "
                    f"{'overflows' if acc > 1.0 else 'underflows'}; |b*u_max| and |b*u_min| must lie in "
                    f"[{_TINY:.4g}, {sys.float_info.max:.4g}] m/s^2"
                )
        acc_min = min(abs(b * u_max), abs(b * u_min))
        if a != 0.0 and acc_min / abs(a) / abs(a) < _TINY:
            # the axis's length scale |b*u|/a^2 (every position in the arcs is a multiple of it) would be subnormal
            raise InvalidParameter(
                f"a = {a!r} 1/s is too large for |b*u| = {acc_min!r} m/s^2: the length scale |b*u|/a^2 underflows; "
                f"|a| must be at most {math.sqrt(acc_min) / math.sqrt(_TINY) * 0.999999:.6g} 1/s"
            )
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
        """Minimum time T* [s] to the target at rest, vectorized; inf where infeasible, nan where an input is nan.

        Raises:
            InvalidParameter: a finite state whose T* lies outside the representable range (see :meth:`plan`).
        """
        x1 = np.asarray(x1, dtype=float)
        target = np.asarray(target, dtype=float)
        xi = x1 - target
        xi_lo = None
        if np.any(target != 0.0):  # the rounding error of x1 - target (as arcs.two_sum), which counts next to the curve
            back = xi - x1
            xi_lo = (x1 - (xi - back)) + (-target - back)
        x2 = np.asarray(x2, dtype=float)
        xi_b, v_b = np.broadcast_arrays(xi, x2)
        finite = np.isfinite(xi_b) & np.isfinite(v_b)
        with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
            low, high = self._duration_scale(np.abs(xi_b), np.abs(v_b))
            sol = planner.solve(self.a, self.acc_pos, self.acc_neg, xi, x2, xi_lo)
            t = sol.duration
            at_target = (xi_b == 0.0) & (v_b == 0.0)
            bad = finite & sol.feasible & ~(((low >= _T_MIN) | at_target) & (high <= _T_MAX) & ~(t > _T_MAX))
        if bad.any():
            i = int(np.flatnonzero(bad.ravel())[0])
            self._refuse(f"state {i} ({float(xi_b.ravel()[i])!r} m from the target, {float(v_b.ravel()[i])!r} m/s)",
                         float(low.ravel()[i]), max(float(high.ravel()[i]), float(np.ravel(t)[i])))
        return t

    def plan(self, x0, target=0.0) -> MinTimePlan:
        """The exact time-optimal plan from ``x0 = (x1, x2)`` to ``(target, 0)``.

        Representable: T* between ~1.5e-154 s and ~5e151 s (durations enter the solver squared). On an unstable
        axis a plan with ``a*T* > 709.78`` is exact but cannot be run forward in double precision (see
        :meth:`check_horizon`).

        Raises:
            InvalidParameter: x0 or target is not finite, x0 is not a pair, or T* is outside the representable range.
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
        xi, xi_lo = arcs.two_sum(x1, -target)
        axi, av = abs(xi), abs(x2)
        p, n = self.acc_pos, -self.acc_neg
        lo, hi = (p, n) if p <= n else (n, p)
        # the sizes of _duration_scale, inline: plan() is on the per-tick path
        if not ((axi / hi >= _TINY or av / hi >= _T_MIN or (axi == 0.0 and av == 0.0))
                and axi / lo <= _T_MAX_SQ and av / lo <= _T_MAX and abs(self.a) * axi / lo <= _T_MAX):
            self._refuse(f"x0 = ({x1!r}, {x2!r}) with target {target!r}", *self._duration_scale(axi, av))
        t1, t2, acc1, acc2 = planner.solve_one(self.a, self.acc_pos, self.acc_neg, xi, x2, xi_lo)
        plan = MinTimePlan(self, (x1, x2), target, t1, t2, acc1, acc2)
        if not (plan.duration <= _T_MAX and all(map(math.isfinite, plan.switch_state))):
            self._refuse(f"x0 = ({x1!r}, {x2!r}) with target {target!r}", 0.0, plan.duration)
        return plan

    @property
    def horizon(self) -> float:
        """Longest time [s] over which the arcs can be run forward in double precision: ``ln(DBL_MAX)/a`` on an
        unstable axis (``e^(a*t)`` overflows beyond it), inf otherwise."""
        return _LOG_HUGE / self.a if self.a > 0.0 else math.inf

    def check_horizon(self, duration: float, what: str = "T*") -> None:
        """Refuse running this axis forward for ``duration`` [s] when ``e^(a*duration)`` overflows (a > 0).

        A plan is exact beyond that (it is evaluated backward from the target), but a simulation or a controller
        that propagates the state forward over it overflows.

        Raises:
            InvalidParameter: ``a*duration > ln(DBL_MAX) = 709.78``; the message names ``what``.
        """
        if self.a > 0.0 and not self.a * duration <= _LOG_HUGE:
            raise InvalidParameter(
                f"a*{what} = {self.a * duration:.6g} ({what} = {duration:.6g} s, a = {self.a!r} 1/s) exceeds "
                f"ln(DBL_MAX) = {_LOG_HUGE:.2f}: the unstable axis's e^(a*t) overflows double precision when run "
                f"forward; at most {self.horizon:.6g} s (a nearer target, or less negative damping)"
            )

    def _duration_scale(self, xi, v):
        """``(low, high)`` [s]: the sizes T* enters the solver with, for ``|xi|`` [m] and ``|v|`` [m/s] (floats or
        arrays): ``sqrt(|xi|/|A|)``, ``|v|/|A|`` and (cruise, hover) ``|a|*|xi|/|A|``, for the larger and the
        smaller acceleration magnitude ``|A|``."""
        p, n = self.acc_pos, -self.acc_neg
        lo, hi = (p, n) if p <= n else (n, p)
        low = np.maximum((xi / hi) ** 0.5, v / hi) if isinstance(xi, np.ndarray) else max((xi / hi) ** 0.5, v / hi)
        high_parts = ((xi / lo) ** 0.5, v / lo, abs(self.a) * (xi / lo))
        high = np.maximum.reduce(high_parts) if isinstance(xi, np.ndarray) else max(high_parts)
        return low, high

    def _refuse(self, what: str, low: float, high: float):
        found = f"T* ~ {high:.3g} s, too large" if not high <= _T_MAX else f"T* ~ {low:.3g} s, too small"
        raise InvalidParameter(
            f"{what}: {found} to plan in double precision (durations from {_T_MIN:.2g} s to {_T_MAX:.2g} s are "
            "representable: they enter the solver squared)"
        )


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
