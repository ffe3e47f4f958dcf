"""One prismatic axis ``x1' = x2, x2' = a*x2 + b*u - |b|*coulomb*sgn(x2)`` with ``u in [u_min, u_max]``,
``|x2| <= v_max``.

Without a cap and friction (the defaults) the plans are the two-arc solutions of :mod:`.planner`, unchanged; with
either, :mod:`.limits` gives the plan as its ordered pieces (accelerate, cruise, brake; a split where friction
changes sign).
"""

from __future__ import annotations

import math
import sys
from dataclasses import KW_ONLY, dataclass

import numpy as np

from ..errors import InfeasibleStateError, InvalidParameter
from . import arcs, limits, planner
from .checks import _LOG_HUGE, _T_MAX, _T_MAX_SQ, _T_MIN, _TINY, _finite, _finite_array


@dataclass(frozen=True)
class AxisModel:
    """Parameters of one axis.

    Attributes:
        a: drift coefficient [1/s]; ``-c/m`` for a damped axis (a < 0), any finite value allowed.
        b: input gain [(m/s^2)/unit of u], nonzero, either sign.
        u_max: upper input bound (> 0).
        u_min: lower input bound (< 0); defaults to ``-u_max``. Asymmetric bounds model a gravity-loaded axis
            whose input is the force above the hold force.
        v_max: velocity cap [m/s] (> 0, keyword only); inf (the default) is no cap.
        coulomb: dry friction in units of u (>= 0, keyword only): the friction force over the actuator gain, the
            term ``-|b|*coulomb*sgn(x2)``; at rest the axis sticks while ``|u| <= coulomb``. Both bounds must move
            the axis: ``u_max > coulomb`` and ``-u_min > coulomb``.
    """

    a: float
    b: float
    u_max: float
    u_min: float | None = None
    _: KW_ONLY
    v_max: float = math.inf
    coulomb: float = 0.0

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
        v_max, coulomb = self._limits(u_max, u_min)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "u_max", u_max)
        object.__setattr__(self, "u_min", u_min)
        object.__setattr__(self, "v_max", v_max)
        object.__setattr__(self, "coulomb", coulomb)

    @classmethod
    def from_physical(cls, mass: float, damping: float = 0.0, *, force_max: float, force_min: float | None = None,
                      frictionloss: float = 0.0, v_max: float | None = None, gravity: float = 0.0) -> AxisModel:
        """The axis ``mass*y'' + damping*y' = F + gravity - frictionloss*sgn(y')`` in units of force.

        The input u is the drive force above the hold force ``-gravity`` [N], so ``b = 1/mass`` and the bounds are
        ``force_max + gravity`` and ``force_min + gravity``; ``coulomb`` is ``frictionloss`` [N].

        Args:
            mass: the mass the drive moves [kg] (carried bodies plus reflected rotor inertia), > 0.
            damping: viscous damping [N*s/m] (``a = -damping/mass``; negative values give an unstable axis).
            force_max: the largest drive force [N], along the axis's positive direction.
            force_min: the most negative drive force [N]; defaults to ``-force_max``.
            frictionloss: dry (Coulomb) friction force [N], >= 0.
            v_max: speed limit [m/s]; None: no cap.
            gravity: constant load along the axis [N], e.g. ``-mass*9.81`` on an axis pointing up.

        Raises:
            InvalidParameter: a value out of range, or bounds that cannot hold the axis at rest against the load
                (``force_min < -gravity < force_max`` is needed) or move it against the friction.
        """
        m = _finite("mass", mass)
        if not m > 0.0:
            raise InvalidParameter(f"mass must be > 0 kg, got {m!r}")
        c = _finite("damping", damping)
        f_hi = _finite("force_max", force_max)
        f_lo = -f_hi if force_min is None else _finite("force_min", force_min)
        g = _finite("gravity", gravity)
        if not f_lo < -g < f_hi:
            raise InvalidParameter(
                f"the hold force {-g!r} N (against gravity = {g!r} N) must lie strictly inside "
                f"[force_min, force_max] = [{f_lo!r}, {f_hi!r}] N"
            )
        return cls(-c / m, 1.0 / m, f_hi + g, f_lo + g, v_max=math.inf if v_max is None else v_max,
                   coulomb=frictionloss)

    def _limits(self, u_max: float, u_min: float) -> tuple[float, float]:
        """The validated ``(v_max, coulomb)``."""
        try:
            v_max = float(self.v_max)
        except (TypeError, ValueError):
            raise InvalidParameter(f"v_max must be a number > 0 (inf: no cap), got {self.v_max!r}") from None
        if not v_max > 0.0:
            raise InvalidParameter(f"v_max must be > 0 m/s (inf: no cap), got {v_max!r}")
        coulomb = _finite("coulomb", self.coulomb)
        if coulomb < 0.0:
            raise InvalidParameter(f"coulomb must be >= 0 (units of u), got {coulomb!r}")
        if not (u_max > coulomb and -u_min > coulomb and abs(self.b) * min(u_max, -u_min) > abs(self.b) * coulomb):
            raise InvalidParameter(
                f"coulomb = {coulomb!r} must be below both bounds' magnitudes (u_max = {u_max!r}, u_min = {u_min!r}) "
                "so that each extreme input moves the axis"
            )
        return v_max, coulomb + 0.0

    @property
    def limited(self) -> bool:
        """Whether the axis has a velocity cap or friction (its plans then come from :mod:`.limits`)."""
        return self.coulomb != 0.0 or self.v_max != math.inf

    @property
    def friction_acc(self) -> float:
        """The friction deceleration ``|b|*coulomb`` [m/s^2]."""
        return abs(self.b) * self.coulomb

    def _lim(self) -> limits._Axis:
        return limits._Axis(self.a, self.acc_pos, self.acc_neg, self.u_pos, self.u_neg, self.friction_acc,
                            self.v_max)

    @property
    def braking_accelerations(self) -> tuple[float, float]:
        """The switching curve's braking accelerations ``(A_pos + F, A_neg - F)`` [m/s^2] (branches v < 0, v > 0)."""
        return limits.braking_accelerations(self.acc_pos, self.acc_neg, self.friction_acc)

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
        """Open interval ``(lo, hi)`` [m/s] of velocities from which the target is reachable.

        On an unstable axis the band of the braking accelerations, which friction widens; the cap does not narrow
        it (a state beyond the cap is braked back to it, see :meth:`plan`).
        """
        return planner.velocity_band(self.a, *self.braking_accelerations)

    def is_feasible(self, x2) -> np.ndarray:
        """Whether the target is reachable from velocity ``x2`` [m/s] (elementwise)."""
        return planner.in_band(self.a, *self.braking_accelerations, np.asarray(x2, dtype=float))

    def scaled(self, a_scale: float = 1.0, b_scale: float = 1.0, bound_scale: float = 1.0) -> AxisModel:
        """A copy with ``a``, ``b`` and both bounds multiplied by the given factors (the cap and the friction kept:
        the friction is a force, in units of u)."""
        extra = {"v_max": self.v_max, "coulomb": self.coulomb} if self.limited else {}
        return AxisModel(self.a * a_scale, self.b * b_scale, self.u_max * bound_scale, self.u_min * bound_scale,
                         **extra)

    # --- the switching curve and the bang-bang law ---------------------------------------------------------
    def switching_function(self, x1, x2, target=0.0):
        """Paper eq. (23), generalized to asymmetric bounds; broadcasts over its inputs.

        ``s = (x1 - target) - Gamma(x2)``, where ``Gamma`` is the curve of states that reach the target with the
        extreme input of their branch (``x2 < 0``: the positive acceleration, ``x2 > 0``: the negative one). For
        symmetric bounds this is the paper's ``s`` for either sign of b. s > 0 right of the curve. Outside the
        feasible band (a > 0) s is -inf below it and +inf above it. With friction the branches brake with
        ``A_pos + F`` (x2 < 0) and ``A_neg - F`` (x2 > 0), F = |b|*coulomb; the cap does not move the curve.
        """
        xi = np.asarray(x1, dtype=float) - np.asarray(target, dtype=float)
        if self.limited:
            return limits.switching_function(self._lim(), xi, x2)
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
        is on; 0 (the hold input) at the target. With a cap: the hold input at the cap while the bang would
        exceed it, braking beyond it (:func:`.limits.control`).
        """
        if self.limited:
            return limits.control(self._lim(), np.asarray(x1, dtype=float) - np.asarray(target, dtype=float), x2)
        x2 = np.asarray(x2, dtype=float)
        s = self.switching_function(x1, x2, target)
        u_pos, u_neg = self.u_pos, self.u_neg
        on = np.where(x2 > 0.0, u_neg, np.where(x2 < 0.0, u_pos, 0.0))
        return np.where(s > 0.0, u_neg, np.where(s < 0.0, u_pos, on))

    # --- minimum time -----------------------------------------------------------------------------------------
    def min_time(self, x1, x2, target=0.0):
        """Minimum time T* [s] to the target at rest, vectorized over broadcastable ``x1`` [m], ``x2`` [m/s] and
        ``target`` [m]; inf where infeasible.

        Raises:
            InvalidParameter: an input that is not numbers, not finite, or shapes that do not broadcast; a state whose
                T* lies outside the representable range (see :meth:`plan`).
        """
        x1, x2, target = (_finite_array(name, value) for name, value in (("x1", x1), ("x2", x2), ("target", target)))
        try:
            np.broadcast_shapes(x1.shape, x2.shape, target.shape)
        except ValueError:
            raise InvalidParameter(f"x1, x2 and target must broadcast to one shape, got shapes {x1.shape}, "
                                   f"{x2.shape} and {target.shape}") from None
        with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
            xi = x1 - target
            xi_lo = None
            # the rounding error of x1 - target (as arcs.two_sum), which counts next to the curve
            if np.any(target != 0.0):
                back = xi - x1
                xi_lo = (x1 - (xi - back)) + (-target - back)
            xi_b, v_b = np.broadcast_arrays(xi, x2)
            overflow = ~np.isfinite(xi_b)  # finite x1 and target, their difference beyond DBL_MAX: too large
            low, high = self._duration_scale(np.abs(xi_b), np.abs(v_b))
            if self.limited:
                t = limits.min_time(self._lim(), xi, x2, xi_lo)
                feasible = np.isfinite(t)
            else:
                sol = planner.solve(self.a, self.acc_pos, self.acc_neg, xi, x2, xi_lo)
                t, feasible = sol.duration, sol.feasible
            at_target = (xi_b == 0.0) & (v_b == 0.0)
            bad = overflow | feasible & ~(((low >= _T_MIN) | at_target) & (high <= _T_MAX) & ~(t > _T_MAX))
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

        With a cap, a state faster than it (``|x2| > v_max``, after a disturbance) is braked back to the cap with the
        extreme input (the fastest return into the constraint) and planned optimally from there; if it cannot stop
        before the target anyway, it brakes to rest and returns (:mod:`.limits`).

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
        if not self.is_feasible(x2):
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
        if self.limited:
            plan = _limited_plan(self, (x1, x2), target, xi, xi_lo)
        else:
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


def _limited_plan(axis: AxisModel, x0: tuple[float, float], target: float, xi: float, xi_lo: float) -> MinTimePlan:
    """The plan of an axis with a cap or friction, from its pieces (:func:`.limits.build`)."""
    pieces = limits.build(axis._lim(), x0, target, xi, xi_lo)
    if not pieces:
        return MinTimePlan(axis, x0, target, 0.0, 0.0, axis.acc_pos, axis.acc_neg)
    final = pieces[-1]
    return MinTimePlan(axis, x0, target, final.start, final.duration, pieces[0].acc, final.acc, pieces)


@dataclass(frozen=True)
class MinTimePlan:
    """A time-optimal plan: ``controls[0]`` for ``switch_time`` seconds, then ``controls[1]`` until ``duration``.

    With a velocity cap or friction the plan has more pieces (:attr:`arcs`: accelerate, cruise at the cap with the
    hold input, brake; a piece boundary where the velocity passes through 0); ``switch_time`` is then the start of
    the final arc (the braking arc along the switching curve), ``controls`` the first piece's input and the final
    arc's, ``switch_state`` the state where the final arc begins.

    Attributes:
        axis: the axis model.
        x0: initial state ([m], [m/s]).
        target: target position [m].
        switch_time: start of the final arc [s] (0 if x0 is on the switching curve); without a cap and friction the
            duration of the first arc.
        final_time: duration of the final arc along the curve [s].
        acc1, acc2: accelerations of the first and the final arc [m/s^2] (friction included).
        pieces: the ordered pieces of a plan with a cap or friction; empty for the two-arc plan (see :attr:`arcs`).
    """

    axis: AxisModel
    x0: tuple[float, float]
    target: float
    switch_time: float
    final_time: float
    acc1: float
    acc2: float
    pieces: tuple[limits.Piece, ...] = ()

    @property
    def arcs(self) -> tuple[limits.Piece, ...]:
        """The ordered pieces (start time, duration, input, start state, acceleration, kind) of the plan."""
        if self.pieces or self.at_target:
            return self.pieces
        u1, u2 = self.controls
        final = limits.Piece(self.switch_time, self.final_time, u2, self.switch_state, self.acc2, "final")
        if self.switch_time == 0.0:
            return (final,)
        return (limits.Piece(0.0, self.switch_time, u1, self.x0, self.acc1, "bang"), final)

    @property
    def first_change(self) -> float:
        """Time [s] of the first change of the input (the end of the first run of equal inputs); the switch time of
        a two-arc plan that has a first arc."""
        if not self.pieces:
            return self.switch_time
        for p in self.pieces[1:]:
            if p.u != self.pieces[0].u:
                return p.start
        return self.duration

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
        if self.pieces:
            return (self.pieces[0].u, self.pieces[-1].u)
        return (self.axis.bang(self.acc1), self.axis.bang(self.acc2))

    @property
    def switch_state(self) -> tuple[float, float]:
        """State at the switch ([m], [m/s]): on the switching curve, ``final_time`` from the target."""
        if self.pieces:
            return self.pieces[-1].x0
        xi, v = arcs.arc_to_origin_f(self.axis.a, self.acc2, self.final_time)
        return (xi + self.target, v)

    def state_at(self, t):
        """State at time(s) ``t`` [s] from the plan's start; shape ``t.shape + (2,)``; the target after ``duration``."""
        t = np.asarray(t, dtype=float)
        if self.pieces:
            return limits.state_at(self.axis.a, self.pieces, self.target, t)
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

    def acceleration_at(self, t):
        """Acceleration [m/s^2] at time(s) ``t`` [s] from the plan's start, ``a*x2 + b*u - |b|*coulomb*sgn(x2)``
        on the arc that runs then (0 on a cruise and from ``duration`` on); shape ``t.shape``. At a switch it is the
        next arc's."""
        t = np.asarray(t, dtype=float)
        v = self.state_at(t)[..., 1]
        if self.pieces:
            acc = np.zeros(t.shape)
            for p in self.pieces:
                sel = (t >= p.start) & (t < p.end)
                if p.kind != "cruise":
                    acc = np.where(sel, self.axis.a * v + p.acc, acc)
            return acc
        acc = np.where(t < self.switch_time, self.acc1, self.acc2)
        return np.where(t < self.duration, self.axis.a * v + acc, 0.0)

    def control_at(self, t):
        """Input at time(s) ``t`` [s]; the hold input 0 from ``duration`` on."""
        t = np.asarray(t, dtype=float)
        if self.pieces:
            return limits.control_at(self.pieces, t)
        u1, u2 = self.controls
        return np.where(t < self.switch_time, u1, np.where(t < self.duration, u2, 0.0))
