"""Exact sampled control with a limited input rate: ``|u_{k+1} - u_k| <= R*h`` on every tick, landing on a tick."""

from __future__ import annotations

import math

import numpy as np

from ..core.discrete import TickMap
from ..core.jerk_ticks import TickPlan, dead_beat, guesses_from, tick_plan
from ..errors import InfeasibleStateError, InvalidParameter
from .base import AxisController

#: A measured state within this fraction of the move's scale of the tick plan's state is on the plan (the map is
#: exact: what separates them is the rounding of the map's identification and of the sums, ~1e-15).
FOLLOW_TOL = 1e-10
#: The tick plan's landing miss accepted on the map, relative to the move's length scale: the response sums the
#: plan is solved on and the tick-by-tick run it is checked on round apart like e^(a*t) on an unstable axis (a
#: 4.8 s move at a = 2.8/s misses by 3e-10 of its scale; the gantry's moves by ~1e-14).
LAND_TOL = 1e-9


class ExactRateLimited(AxisController):
    """Minimum-time moves under a zero-order hold with the input's rate bounded by ``model.u_rate`` = R.

    The input held before a tick is part of the state: the law remembers its last output (0, the hold input, before
    its first call). At a new target, or whenever the measured state leaves the plan it follows:

    0. the two-tick dead-beat pair (:func:`~tmc_mujoco.core.jerk_ticks.dead_beat`) if it keeps the rate and the
       bounds: no plan is shorter (it is what corrects the rounding a held unstable axis collects); else
    1. the continuous rate-limited plan from the measured state and the last output (:meth:`AxisModel.plan`) gives
       T* and the shape of the input, a zig-zag of slopes ``+-R`` clipped to the bounds;
    2. the tick plan (:func:`~tmc_mujoco.core.jerk_ticks.tick_plan`) samples that shape at the end of every tick
       and solves its two turn times so that the plant's exact one-period map (``tick_map``) lands on the target at
       rest after the fewest ticks N it finds near T*/h: samples of an R-Lipschitz input keep ``|du| <= R*h``
       (rounding aside: a few ulps of the bounds), the clip keeps the bounds, and the step into the hold input after
       the last tick keeps the rate too.

    While each measured state is the one the map predicts (to :data:`FOLLOW_TOL` of the move's scale) the plan's
    inputs are applied as planned: on the plant it plans on, that lands on the target at tick N and holds there
    with the map's hold input. A state off the plan (a new target mid-move, a disturbance) starts again at 0 from
    that state and the input held. Should no tick plan be found (not seen in tests) the tick follows the continuous
    plan's input one tick ahead, which keeps the rate but not the exact landing (:attr:`fallbacks` counts them),
    and the tick plan is tried again after 1, 2, 4, ... ticks.
    """

    name = "exact"
    uses_tick_map = True

    def __init__(self, model, period, tick_map: TickMap | None = None):
        super().__init__(model, period)
        if model.u_rate is None:
            raise InvalidParameter("the rate-limited exact law needs a model with u_rate set")
        if model.coulomb != 0.0 or math.isfinite(model.v_max):
            raise InvalidParameter("the rate-limited exact law plans frictionless axes without a velocity cap, got "
                                   f"coulomb = {model.coulomb!r}, v_max = {model.v_max!r}")
        if tick_map is None:
            tick_map = TickMap.zero_order_hold(model.a, model.b, self.period)
        elif abs(tick_map.period - self.period) > 1e-12 * self.period:
            raise ValueError(f"tick map period {tick_map.period!r} s differs from the control period {period!r} s")
        if tick_map.coulomb != 0.0:
            raise InvalidParameter(f"the rate-limited exact law needs a frictionless tick map, got coulomb = "
                                   f"{tick_map.coulomb!r}")
        if not model.u_rate * self.period < model.u_max - model.u_min:
            raise InvalidParameter(
                f"u_rate*period = {model.u_rate * self.period!r} reaches the input range u_max - u_min = "
                f"{model.u_max - model.u_min!r}: the rate limit never binds between ticks (plan without u_rate)")
        self.tick_map = tick_map
        self.rate = model.u_rate
        self.hold_input = tick_map.hold_input(0.0)
        self.last = 0.0  # the input held before the next tick
        self._plan: TickPlan | None = None
        self._k = 0  # the plan's index of the next tick
        self._tol_x = self._tol_v = self._span = self._speed = 0.0
        self.replans = 0
        self.fallbacks = 0
        self._wait, self._backoff = 0, 1  # ticks until the next try after a failed tick plan, and its growth

    def set_target(self, target, bound_scale=1.0, delay_ticks: int = 0):
        if bound_scale != 1.0 or delay_ticks:
            raise InvalidParameter("the rate-limited exact law runs each axis's own minimum-time move: no bound "
                                   "scale or delay (a synchronized move)")
        super().set_target(target)
        self._plan = None
        self._wait, self._backoff = 0, 1
        self._span = self._speed = 0.0  # the largest scale [m] and speed [m/s] of the move's plans

    def __call__(self, x1, x2):
        xi = x1 - self.target
        if not self._on_plan(self._k, xi, x2) and self._wait <= 0:
            self._replan(x1, x2)
        plan = self._plan
        if plan is None:
            # no tick plan from here: try again after 1, 2, 4, ... ticks (a failed search costs ~1e4 ticks' work)
            if self._wait <= 0:
                self._backoff = min(2 * self._backoff, 1024)
                self._wait = self._backoff
            self._wait -= 1
            u = self._fallback(x1, x2)
        else:
            u = float(plan.inputs[self._k]) if self._k < plan.ticks else plan.hold
            self._k += 1
            self._backoff = 1
        self.last = u
        return u

    # --- the plan ---------------------------------------------------------------------------------------------------
    def _on_plan(self, k: int, xi: float, v: float) -> bool:
        plan = self._plan
        if plan is None:
            return False
        ex, ev = plan.states[min(k, plan.ticks)]
        return abs(xi - ex) <= self._tol_x and abs(v - ev) <= self._tol_v

    def _replan(self, x1: float, x2: float) -> None:
        m, h = self.model, self.period
        self.replans += 1
        self._k = 0
        u0 = min(max(self.last, m.u_min), m.u_max)
        self._plan = self._tick_plan(x1, x2, u0)
        if self._plan is not None:
            # the move's scales: a correction at its end (the rounding left on an unstable axis) is followed to the
            # tolerance of the move, not of its own few picometres
            states = np.abs(self._plan.states)
            self._span = max(self._span, self._plan.scale(h))
            self._speed = max(self._speed, float(np.max(states[:, 1])))
            self._tol_x, self._tol_v = FOLLOW_TOL * self._span, FOLLOW_TOL * self._speed

    def _tick_plan(self, x1: float, x2: float, u0: float) -> TickPlan | None:
        """At rest on the target: the hold; else the two-tick plan if it keeps the rate, else the zig-zag's."""
        m, h, tm = self.model, self.period, self.tick_map
        if x1 == self.target and x2 == 0.0 and u0 == self.hold_input:
            return TickPlan(np.zeros(0), np.zeros((1, 2)), self.hold_input, 1.0, (0.0, 0.0, 0.0))
        plan = dead_beat(tm, m.u_min, m.u_max, self.rate, (x1, x2), self.target, u0)
        if plan is not None:
            return plan
        try:
            cont = m.plan((x1, x2), self.target, u0)
        except InfeasibleStateError:
            return None
        return tick_plan(tm, m.u_min, m.u_max, self.rate, (x1, x2), self.target, u0, guesses_from(cont, 0.5 * h),
                         max(1, math.ceil(cont.duration / h)), tol=LAND_TOL)

    def _fallback(self, x1: float, x2: float) -> float:
        """The continuous plan's input one tick ahead (within ``R*h`` of the held one); the hold input if there is
        no plan (an unstable axis that cannot stop)."""
        self.fallbacks += 1
        m, rh = self.model, self.rate * self.period
        try:
            want = float(m.plan((x1, x2), self.target, min(max(self.last, m.u_min), m.u_max)).control_at(self.period))
        except InfeasibleStateError:
            want = self.hold_input
        return min(max(want, self.last - rh, m.u_min), self.last + rh, m.u_max)

    # --- batched stepping: a plan's runs of one input -----------------------------------------------------------
    def _input(self, k: int) -> float:
        plan = self._plan
        return float(plan.inputs[k]) if k < plan.ticks else plan.hold

    def hold_ticks(self) -> int:
        plan = self._plan
        if plan is None:
            return 1
        k, n = self._k, 1
        if k >= plan.ticks:
            return 1 << 30  # at rest on the target: the hold input until something moves it
        while k + n - 1 < plan.ticks and self._input(k + n - 1) == self.last:
            n += 1
        return n

    def holds(self, x1, x2):
        plan = self._plan
        if plan is None:
            return np.zeros(np.shape(x1), dtype=bool)
        idx = np.minimum(self._k + np.arange(len(x1)), plan.ticks)
        expected = plan.states[idx]
        inputs = np.where(idx < plan.ticks, plan.inputs[np.minimum(idx, max(plan.ticks - 1, 0))] if plan.ticks else
                          plan.hold, plan.hold)
        ok = ((np.abs(np.asarray(x1) - self.target - expected[:, 0]) <= self._tol_x)
              & (np.abs(np.asarray(x2) - expected[:, 1]) <= self._tol_v) & (inputs == self.last))
        return np.logical_and.accumulate(ok)

    def observe(self, x1, x2):
        self._k += len(x1)


__all__ = ["ExactRateLimited", "FOLLOW_TOL", "LAND_TOL"]
