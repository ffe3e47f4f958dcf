"""One prismatic axis ``x1' = x2, x2' = a*x2 + b*u - |b|*coulomb*sgn(x2)`` with ``u in [u_min, u_max]``,
``|x2| <= v_max``.

Every plan is a :class:`.axis_plan.MinTimePlan`, its ordered pieces (accelerate, cruise, brake; a split where
friction changes sign) from :mod:`.limits`. Without a cap and friction (the defaults) they are the two arcs of
:mod:`.planner`, solved on plain floats and turned into pieces only when asked for.
"""

from __future__ import annotations

import math
import sys
from dataclasses import KW_ONLY, dataclass

import numpy as np

from ..errors import InfeasibleStateError, InvalidParameter
from . import arcs, limits, planner
from .axis_plan import MinTimePlan, from_raw_pieces
from .checks import LOG_HUGE, T_MAX, T_MAX_SQ, T_MIN, TINY, finite, finite_array


def _derived(a: float, b: float, u_max: float, u_min: float, v_max: float, coulomb: float) -> dict:
    """What plan() needs on every call, derived once per axis (its fields are frozen): the extreme accelerations,
    the friction-shifted braking ones, the sizes of the representable-range test, and the piece planner's view of
    the axis (``_pieces_axis`` None: the two-arc plan)."""
    acc_pos, acc_neg = max(b * u_max, b * u_min), min(b * u_max, b * u_min)
    fric = abs(b) * coulomb
    u_pos, u_neg = (u_max, u_min) if b > 0 else (u_min, u_max)
    lim = limits.LimitAxis(a, acc_pos, acc_neg, u_pos, u_neg, fric, v_max)
    return {"_acc_pos": acc_pos, "_acc_neg": acc_neg, "_acc_lo": min(acc_pos, -acc_neg),
            "_acc_hi": max(acc_pos, -acc_neg), "_brake": limits.braking_accelerations(acc_pos, acc_neg, fric),
            "_lim_axis": lim, "_pieces_axis": lim if coulomb != 0.0 or v_max != math.inf else None}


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
    u_rate: float | None = None

    def __post_init__(self):
        a = finite("a", self.a)
        b = finite("b", self.b)
        u_max = finite("u_max", self.u_max)
        u_min = -u_max if self.u_min is None else finite("u_min", self.u_min)
        if b == 0.0:
            raise InvalidParameter("b must be nonzero (the input must act on the axis), got 0.0")
        if u_max <= 0.0:
            raise InvalidParameter(f"u_max must be > 0, got {u_max!r}")
        if u_min >= 0.0:
            raise InvalidParameter(f"u_min must be < 0 (the hold input 0 must lie inside the bounds), got {u_min!r}")
        for name, u in (("u_max", u_max), ("u_min", u_min)):
            acc = abs(b * u)
            if not TINY <= acc <= sys.float_info.max:
                raise InvalidParameter(
                    f"|b*{name}| = {acc!r} m/s^2 (b = {b!r}, {name} = {u!r}) "
                    f"{'overflows' if acc > 1.0 else 'underflows'}; |b*u_max| and |b*u_min| must lie in "
                    f"[{TINY:.4g}, {sys.float_info.max:.4g}] m/s^2"
                )
        acc_min = min(abs(b * u_max), abs(b * u_min))
        if a != 0.0 and acc_min / abs(a) / abs(a) < TINY:
            # the axis's length scale |b*u|/a^2 (every position in the arcs is a multiple of it) would be subnormal
            raise InvalidParameter(
                f"a = {a!r} 1/s is too large for |b*u| = {acc_min!r} m/s^2: the length scale |b*u|/a^2 underflows; "
                f"|a| must be at most {math.sqrt(acc_min) / math.sqrt(TINY) * 0.999999:.6g} 1/s"
            )
        v_max, coulomb = self._limits(u_max, u_min)
        u_rate = self.u_rate
        if u_rate is not None:
            u_rate = finite("u_rate", u_rate)
            if not u_rate > 0.0:
                raise InvalidParameter(f"u_rate must be > 0 (units of u per s; None: no rate limit), got {u_rate!r}")
        # The frozen fields' checked values and the derived ones in one update of the instance's dict (what
        # object.__setattr__ does for each, at a fraction of the cost: scaled models are made in loops).
        self.__dict__.update(a=a, b=b, u_max=u_max, u_min=u_min, v_max=v_max, coulomb=coulomb, u_rate=u_rate)
        self.__dict__.update(_derived(a, b, u_max, u_min, v_max, coulomb))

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
        m = finite("mass", mass)
        if not m > 0.0:
            raise InvalidParameter(f"mass must be > 0 kg, got {m!r}")
        c = finite("damping", damping)
        f_hi = finite("force_max", force_max)
        f_lo = -f_hi if force_min is None else finite("force_min", force_min)
        g = finite("gravity", gravity)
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
        coulomb = finite("coulomb", self.coulomb)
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

    @property
    def braking_accelerations(self) -> tuple[float, float]:
        """The switching curve's braking accelerations ``(A_pos + F, A_neg - F)`` [m/s^2] (branches v < 0, v > 0)."""
        return self._brake

    # --- accelerations -------------------------------------------------------------------------------------
    @property
    def acc_pos(self) -> float:
        """The positive extreme acceleration ``max(b*u_max, b*u_min)`` [m/s^2]."""
        return self._acc_pos

    @property
    def acc_neg(self) -> float:
        """The negative extreme acceleration ``min(b*u_max, b*u_min)`` [m/s^2]."""
        return self._acc_neg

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
        if a_scale == 1.0 and b_scale == 1.0 and self._pieces_axis is None and 0.0 < bound_scale <= 1.0:
            # Shrinking the bounds of a valid axis without friction keeps it valid unless its accelerations or
            # length scale underflow (then the constructor below says so): a copy, without the checks again.
            u_max, u_min = self.u_max * bound_scale, self.u_min * bound_scale
            acc = min(abs(self.b * u_max), abs(self.b * u_min))
            if acc >= TINY and (self.a == 0.0 or acc / abs(self.a) / abs(self.a) >= TINY):
                new = object.__new__(AxisModel)
                new.__dict__.update(self.__dict__, u_max=u_max, u_min=u_min)
                new.__dict__.update(_derived(self.a, self.b, u_max, u_min, self.v_max, self.coulomb))
                return new
        extra = {"v_max": self.v_max, "coulomb": self.coulomb} if self.limited else {}
        if self.u_rate is not None:
            extra["u_rate"] = self.u_rate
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
        return limits.switching_function(self._lim_axis, xi, x2)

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
        return limits.control(self._lim_axis, np.asarray(x1, dtype=float) - np.asarray(target, dtype=float), x2)

    # --- minimum time -----------------------------------------------------------------------------------------
    def min_time(self, x1, x2, target=0.0):
        """Minimum time T* [s] to the target at rest, vectorized over broadcastable ``x1`` [m], ``x2`` [m/s] and
        ``target`` [m]; inf where infeasible.

        Raises:
            InvalidParameter: an input that is not numbers, not finite, or shapes that do not broadcast; a state whose
                T* lies outside the representable range (see :meth:`plan`).
        """
        x1, x2, target = (finite_array(name, value) for name, value in (("x1", x1), ("x2", x2), ("target", target)))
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
            t = limits.min_time(self._lim_axis, xi, x2, xi_lo)
            feasible = np.isfinite(t)
            at_target = (xi_b == 0.0) & (v_b == 0.0)
            bad = overflow | feasible & ~(((low >= T_MIN) | at_target) & (high <= T_MAX) & ~(t > T_MAX))
        if bad.any():
            i = int(np.flatnonzero(bad.ravel())[0])
            self._refuse(f"state {i} ({float(xi_b.ravel()[i])!r} m from the target, {float(v_b.ravel()[i])!r} m/s)",
                         float(low.ravel()[i]), max(float(high.ravel()[i]), float(np.ravel(t)[i])))
        return t

    def plan(self, x0, target=0.0, u0=0.0):
        """The exact time-optimal plan from ``x0 = (x1, x2)`` to ``(target, 0)``: a :class:`MinTimePlan`, or with
        :attr:`u_rate` set the :class:`~tmc_mujoco.core.jerk.RateLimitedPlan` from the input ``u0`` to the hold input
        (:func:`~tmc_mujoco.core.jerk.plan_rate_limited`, which refuses friction).

        Representable: T* between ~1.5e-154 s and ~5e151 s (durations enter the solver squared). On an unstable
        axis a plan with ``a*T* > 709.78`` is exact but cannot be run forward in double precision (see
        :meth:`check_horizon`).

        With a cap, a state faster than it (``|x2| > v_max``, after a disturbance) is braked back to the cap with the
        extreme input (the fastest return into the constraint) and planned optimally from there; if it cannot stop
        before the target anyway, it brakes to rest and returns (:mod:`.limits`).

        Raises:
            InvalidParameter: x0 or target is not finite, x0 is not a pair, or T* is outside the representable range;
                a nonzero ``u0`` without ``u_rate`` (an input that steps freely has no start value to keep).
            InfeasibleStateError: a > 0 and x2 is outside :attr:`velocity_bounds`.
        """
        if self.u_rate is not None or u0 != 0.0:
            return self._plan_rate_limited(x0, target, u0)
        try:
            x1, x2 = x0
        except (TypeError, ValueError):
            raise InvalidParameter(f"x0 must be a pair (x1, x2), got {x0!r}") from None
        # finite Python floats as they are (x - x is nan for inf and nan); anything else through the checks
        if not (type(x1) is float and type(x2) is float and type(target) is float
                and x1 - x1 == 0.0 and x2 - x2 == 0.0 and target - target == 0.0):
            x1, x2, target = finite("x0[0]", x1), finite("x0[1]", x2), finite("target", target)
        a = self.a
        if a > 0.0 and not planner.in_band(a, *self._brake, x2):
            lo, hi = self.velocity_bounds
            raise InfeasibleStateError(
                f"x0[1] = {x2!r} m/s is outside the feasible velocity band ({lo!r}, {hi!r}) "
                f"of an unstable axis (a = {a!r} > 0)"
            )
        # x1 - 0 is x1 with no rounding error (two_sum's result, but for the sign of a zero x1)
        xi, xi_lo = arcs.two_sum(x1, -target) if target != 0.0 or x1 == 0.0 else (x1, 0.0)
        axi, av, lo, hi = abs(xi), abs(x2), self._acc_lo, self._acc_hi
        # the sizes of _duration_scale, inline: plan() is on the per-tick path
        if not ((axi / hi >= TINY or av / hi >= T_MIN or (axi == 0.0 and av == 0.0))
                and axi / lo <= T_MAX_SQ and av / lo <= T_MAX and abs(a) * axi / lo <= T_MAX):
            self._refuse(f"x0 = ({x1!r}, {x2!r}) with target {target!r}", *self._duration_scale(axi, av))
        if self._pieces_axis is None:  # the two arcs: four numbers, the pieces built when first asked for
            t1, t2, acc1, acc2 = planner.solve_one(a, self._acc_pos, self._acc_neg, xi, x2, xi_lo)
            plan = MinTimePlan(self, (x1, x2), target, t1, t2, acc1, acc2)
            switch = arcs.arc_to_origin_f(a, acc2, t2)
        else:
            raw = limits.pieces(self._pieces_axis, xi, x2, xi_lo)
            if not raw:  # at rest on the target
                return MinTimePlan(self, (x1, x2), target, 0.0, 0.0, self._acc_pos, self._acc_neg)
            plan = from_raw_pieces(self, (x1, x2), target, raw)
            switch = (raw[-1][3] + target, raw[-1][4]) if len(raw) > 1 else (x1, x2)  # as limits.place puts it
        if not (plan.duration <= T_MAX and math.isfinite(switch[0]) and math.isfinite(switch[1])):
            self._refuse(f"x0 = ({x1!r}, {x2!r}) with target {target!r}", 0.0, plan.duration)
        return plan

    def _plan_rate_limited(self, x0, target, u0):
        if self.u_rate is None:
            raise InvalidParameter(f"u0 = {u0!r}: a start input needs u_rate (without a rate limit the input steps "
                                   "freely and the plan starts from any input)")
        from .jerk import plan_rate_limited  # jerk builds on this module

        return plan_rate_limited(self, x0, target, self.u_rate, u0)

    @property
    def horizon(self) -> float:
        """Longest time [s] over which the arcs can be run forward in double precision: ``ln(DBL_MAX)/a`` on an
        unstable axis (``e^(a*t)`` overflows beyond it), inf otherwise."""
        return LOG_HUGE / self.a if self.a > 0.0 else math.inf

    def check_horizon(self, duration: float, what: str = "T*") -> None:
        """Refuse running this axis forward for ``duration`` [s] when ``e^(a*duration)`` overflows (a > 0).

        A plan is exact beyond that (it is evaluated backward from the target), but a simulation or a controller
        that propagates the state forward over it overflows.

        Raises:
            InvalidParameter: ``a*duration > ln(DBL_MAX) = 709.78``; the message names ``what``.
        """
        if self.a > 0.0 and not self.a * duration <= LOG_HUGE:
            raise InvalidParameter(
                f"a*{what} = {self.a * duration:.6g} ({what} = {duration:.6g} s, a = {self.a!r} 1/s) exceeds "
                f"ln(DBL_MAX) = {LOG_HUGE:.2f}: the unstable axis's e^(a*t) overflows double precision when run "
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
        found = f"T* ~ {high:.3g} s, too large" if not high <= T_MAX else f"T* ~ {low:.3g} s, too small"
        raise InvalidParameter(
            f"{what}: {found} to plan in double precision (durations from {T_MIN:.2g} s to {T_MAX:.2g} s are "
            "representable: they enter the solver squared)"
        )
