"""The exact law's tick plans: the inputs, tick by tick, that take a state exactly to the target on the one-tick
map, and the fallback onto the switching curve. A part of :class:`~tmc_mujoco.control.exact.ExactSampled`, on its
state."""

from __future__ import annotations

import math

from ..core import roots
from ..core.planner import switching_function_f
from . import soft_plans
from .exact_constants import (
    ARC_MARGIN,
    BOUND_SLACK,
    EDGE_MARGIN,
    EXTRA_TICKS,
    FEWER_TICKS,
    FOLLOW_TOL,
    REST_TOL,
    SOFT_LEAD,
    SOFT_NEAR,
    SOFT_TOL,
)
from .soft_plans import free_pair


class TickPlans:
    """The tick-planning methods of :class:`~tmc_mujoco.control.exact.ExactSampled`."""

    def _tick_plan(self, xi, v, plan, u1=None):
        """The shortest feasible tick sequence (n1 x first, u_a, n2 x second, u_b) as blocks [(input, ticks)], or
        None. Of a second bang longer than ``ARC_MARGIN`` ticks, its last ticks and ``u_b`` are left out: they are
        planned again from the measured state, so the landing absorbs the rounding accumulated along the arc.

        Candidates per N: the plan's order (u1 then u2) with n1 next to t1/h, and "already on the final arc"
        (u2 for N - 2 ticks, then the free pair), which is what a state a rounding error before the curve needs.
        """
        m, h, tm = self.model, self.period, self.tick_map
        lo = m.u_min * (1.0 + BOUND_SLACK)
        hi = m.u_max * (1.0 + BOUND_SLACK)
        u1, u2 = plan.controls if u1 is None else (u1, plan.controls[1])
        gp, gv = self._gp, self._gv
        limited = m.limited
        soft = self.tick_map.soft is not None
        if limited:  # ticks slide with the approach's velocity sign; each candidate is checked on the real map
            sigma = -math.copysign(1.0, plan.acc2)
            tm = soft_plans.Sliding(self.tick_map, sigma)
        n_star = max(1, math.ceil(plan.duration / h - 1e-9))
        k1 = int(plan.switch_time / h)
        reached = False
        for n in range(max(1, n_star - FEWER_TICKS), n_star + EXTRA_TICKS + 1):
            if n == 1:  # one tick: the state must lie on the one-tick line
                u = -tm.advance(xi, v, 0.0, 1)[1] / gv  # velocity zero after one tick
                x_end, _ = tm.advance(xi, v, u, 1)
                if lo <= u <= hi and abs(x_end) <= 1e-12 * max(1.0, abs(xi)):
                    return [(self._snap(u), 1)]
                continue
            candidates = [(u1, k1, u2), (u1, k1 - 1, u2), (u1, k1 + 1, u2), (u2, n - 2, u2)]
            if soft:
                candidates[3:3] = [(u1, k1 - j, u2) for j in range(2, SOFT_LEAD + 2)]
            pairs = [(first, n1, second, n - 2 - n1, free_pair(tm, gp, gv, xi, v, first, n1, second, n - 2 - n1))
                     for first, n1, second in candidates if 0 <= n1 <= n - 2]
            if soft:
                # The friction law near standstill only ever weakens the input (measured): no exact plan is
                # shorter than the shortest sliding one (with either sign: a plan that overshoots on the continuous
                # axis may stop short on the map), so the (costly) refinement starts there.
                other = soft_plans.Sliding(self.tick_map, sigma=-sigma)
                alts = [free_pair(other, gp, gv, xi, v, first, n1, second, n2) for first, n1, second, n2, _ in pairs]
                if not reached and not any(p and lo <= p[0] <= hi and lo <= p[1] <= hi
                                           for p in [q for *_, q in pairs] + alts):
                    continue
                reached = True
            for i, (first, n1, second, n2, pair) in enumerate(pairs):
                if pair is None:
                    continue
                u_a, u_b = pair
                exact = not (soft and self._adrift and n > SOFT_NEAR)
                if soft and exact:
                    # the sliding solutions are only where the exact one starts from; a plan re-made every tick
                    # because the plant is not the map lands inexactly anyway until its last ticks
                    tol = (self._scale_x * SOFT_TOL, self._scale_v * SOFT_TOL)
                    refined = soft_plans.refine_pair(self.tick_map, xi, v, (first, n1), (second, n2),
                                                     [pair, alts[i]], lo, hi, tol, (m.u_min, m.u_max))
                    if refined is None:
                        continue
                    u_a, u_b = refined
                if lo <= u_a <= hi and lo <= u_b <= hi:
                    if limited and not self._lands(xi, v, ((first, n1), (u_a, 1), (second, n2), (u_b, 1)), exact):
                        continue
                    if m.a > 0.0 and n2 > 1 and self._on_edge(*self.tick_map.advance(
                            *self.tick_map.advance(xi, v, first, n1), self._snap(u_a), 1)):
                        continue  # a final arc from the band's edge (to rounding) never leaves it
                    blocks = [(first, n1)] if n1 > 0 else []
                    blocks.append((self._snap(u_a), 1))
                    if n2 > ARC_MARGIN:
                        blocks.append((second, n2 - ARC_MARGIN))
                    else:
                        blocks += [(second, n2)] * (n2 > 0) + [(None, 1)]  # u_b: from the state it meets
                    return blocks
        return None

    def _snap(self, u):
        """Clip to the bounds, and a value within the slack of a bound is that bound: riding a bound uses it exactly."""
        m = self.model
        for bound in (m.u_min, m.u_max):
            if abs(u - bound) <= BOUND_SLACK * abs(bound):
                return bound
        return self._clip(u)

    def _onto_curve(self, xi, v, u1, u2):
        """Constant u in [min(u1,u2), max(u1,u2)] whose tick ends on the switching curve."""
        m = self.model

        acc_pos, acc_neg = m.braking_accelerations if m.limited else (m.acc_pos, m.acc_neg)

        def s_of(u):
            x_end, v_end = self._tick_end(xi, v, u)
            return switching_function_f(m.a, acc_pos, acc_neg, x_end, v_end)

        s1, s2 = s_of(u1), s_of(u2)
        if s2 == 0.0 or (s1 > 0.0) == (s2 > 0.0):
            return u2  # already on the curve to rounding: ride it
        (u_pos, s_pos), (u_neg, s_neg) = ((u1, s1), (u2, s2)) if s1 > 0.0 else ((u2, s2), (u1, s1))
        # Bisection, to 4e-16 of the larger end of the bracket.
        u, _ = roots.illinois_f(s_of, u_pos, s_pos, u_neg, s_neg, rtol=4e-16, bisect=True, max_iter=200)
        return self._inside_band(xi, v, self._clip(u))

    def _inside_band(self, xi, v, u):
        """``u``, or on an unstable axis the input whose tick ends EDGE_MARGIN of the band's width inside the edge
        the tick would reach (or cross): on the edge the velocity stays put under the braking input and the axis
        drives past the target, while a representable distance inside the drift takes it off the edge by itself."""
        if self.model.a <= 0.0:
            return u
        lo, hi = self.model.velocity_bounds
        margin = EDGE_MARGIN * (hi - lo)
        v_end = self._tick_end(xi, v, u)[1]
        if not self._on_edge(0.0, v_end):
            return u
        goal = hi - margin if v_end > hi - margin else lo + margin
        return self._clip(u + (goal - v_end) / self._gv)

    def _on_edge(self, _x, v) -> bool:
        """Whether velocity v lies within EDGE_MARGIN of the band's width of an unstable axis's band edge (or
        beyond it)."""
        lo, hi = self.model.velocity_bounds
        margin = EDGE_MARGIN * (hi - lo)
        return not lo + margin <= v <= hi - margin

    def _lands(self, xi, v, blocks, landing: bool = True) -> bool:
        """Whether ``blocks`` [(input, ticks)] bring (xi, v) to the target on the friction-following map (unless
        not ``landing``), with no tick ending beyond the cap."""
        tm, m = self.tick_map, self.model
        cap = m.v_max * (1.0 + FOLLOW_TOL)
        x, w = xi, v
        for u, n in blocks:
            for _ in range(n if n <= 2 else 1):
                x, w = tm.advance(x, w, u, 1 if n <= 2 else n)
                if abs(w) > cap:
                    return False
        # to the rest band: the dead-beat pair's rounding (~1e-12 of the scales) is what the landing leaves anyway
        return not landing or (abs(x) <= REST_TOL * self._scale_x and abs(w) <= REST_TOL * self._scale_v)
