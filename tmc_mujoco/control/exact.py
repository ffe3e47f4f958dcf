"""Exact sampled-data minimum-time control for a zero-order hold of period h."""

from __future__ import annotations

import math

import numpy as np

from ..core import arcs, roots
from ..core.planner import switching_function_f
from ..errors import InfeasibleStateError
from .base import AxisController

# Relative slack on the bounds when accepting a tick plan. A plan that rides a bound for many ticks needs exactly
# the bound; rounding puts it a few ulps beyond, and the clipped input's error (1e-9 of one tick) stays inside the
# rest band.
_BOUND_SLACK = 1e-9
# At rest within this band (relative to the move's position and velocity scales, at least 1 m and 1 m/s) the hold
# input is applied, so rounding noise never flips the sign of u. The landing error is set by the representation of the
# target: one ulp of position, amplified by the dead-beat gain (~1/(b h^2)), is ~1e-13 m/s. On an unstable axis (a > 0)
# that drift grows like e^(a t) and is corrected (one dead-beat pair) only once it leaves the band: ~8/a seconds later.
_REST_TOL = 1e-9
# How closely (relative to the move's scales) the measured state must follow the plan for it to be kept.
_FOLLOW_TOL = 1e-12
# The last tick of the final arc is planned again from the measured state, so the landing pair absorbs the
# rounding accumulated along the arc.
_ARC_MARGIN = 1
# A promise to hold the rest input is renewed this often (the check then runs on the states reached).
_REST_HOLD_TICKS = 1000
# How many ticks beyond ceil(T*/h) the tick planner searches before it falls back.
_EXTRA_TICKS = 3


class ExactSampled(AxisController):
    """Minimum-time control under a zero-order hold of period h, exact up to rounding.

    The continuous-time optimum switches at an instant that is almost never a tick and ends at T*, which is almost
    never a tick either; applying the continuous law at the ticks crosses the switching curve and chatters around it,
    and riding the curve to its end leaves the state between ticks with no input that lands it exactly. This law
    plans in whole ticks instead. At every tick, from the measured state:

    1. At the target (within rounding): the hold input 0. Nothing flips sign at rest.
    2. If the state is where the last plan put it (to rounding, 1e-12 of the move's scale), that plan's tail is
       still optimal from here (Bellman), and its input is applied: a bang until the switch is two ticks away, the
       second bang along the final arc until its last tick. Any departure (a disturbance, model error) ends this.
    3. Otherwise re-plan exactly in continuous time (:meth:`AxisModel.plan`): T*, the switch time t1, the bangs
       u1, u2. While the switch is at least two ticks away the input is u1 (and a new plan to follow).
    4. Otherwise the input sequence is planned in ticks, with the structure of a discrete-time minimum-time
       solution: ``n1`` ticks of u1, one tick of a free input ``u_a``, ``n2`` ticks of u2, one tick of a free input
       ``u_b``, ending exactly on the target after ``N = n1 + n2 + 2`` ticks. Blocks of constant input are exact arcs,
       so for given ``(n1, n2)`` the final state is affine in ``(u_a, u_b)``: a 2x2 linear solve. The smallest
       ``N >= T*/h`` (and ``n1`` next to ``t1/h``) whose ``(u_a, u_b)`` lies within the bounds is taken and its first
       input applied. ``u_a`` is the switching tick's input, ``u_b`` the landing tick's; with ``n2 = 0`` this is the
       two-tick dead-beat pair.
    5. If no such sequence is found within a few ticks of T* (not seen in tests; it would take a state far off the
       plan), the law falls back to the tick that ends on the switching curve, then rides it with u2.

    The result arrives within two ticks of T*, the sign of u changes at most twice (the switch, and possibly the
    landing tick), and it is silent at rest.
    """

    name = "exact"

    def __init__(self, model, period):
        super().__init__(model, period)
        a, b, h = model.a, model.b, self.period
        self._gp, self._gv = arcs.arc_f(a, b, 0.0, 0.0, h)  # Gamma: one tick of unit input from rest
        self._scale_x = self._scale_v = 1.0
        # A promise: (kind, ticks from the promise for which it holds, the output), and ticks since it was made.
        self._hold = (None, 1, 0.0)
        self._since = 0

    def set_target(self, target, bound_scale=1.0):
        super().set_target(target, bound_scale)
        self._scale_x = self._scale_v = 1.0
        self._hold, self._since = (None, 1, 0.0), 0

    def _tick_end(self, xi, v, u):
        return arcs.arc_f(self.model.a, self.model.b * u, xi, v, self.period)

    def __call__(self, x1, x2):
        m = self.model
        xi = x1 - self.target
        self._scale_x = max(self._scale_x, abs(xi))
        self._scale_v = max(self._scale_v, abs(x2))
        kind, horizon, u_held = self._hold
        self._since += 1
        self._hold, since = (None, 1, 0.0), self._since
        self._since = 0
        if abs(xi) <= _REST_TOL * self._scale_x and abs(x2) <= _REST_TOL * self._scale_v:
            self._hold = ("rest", _REST_HOLD_TICKS, 0.0)
            return 0.0
        if kind == "follow" and since < horizon and self._follows(xi, x2, since, u_held):
            # The state is where the plan said: its tail is still the optimum from here (Bellman), so the plan
            # is kept rather than searched again, which could pick another sequence of the same length.
            self._hold, self._since = (kind, horizon, u_held), since
            return u_held
        try:
            plan = m.plan((xi, x2))
        except InfeasibleStateError:
            # Beyond the feasible band of an unstable axis nothing reaches the target; push toward the band.
            return float(m.control(xi, x2))
        u1, u2 = plan.controls
        h = self.period
        if plan.switch_time >= 2.0 * h:
            # u1 until the switch is two ticks away, if the state follows the model's arc (then each tick's plan is
            # the tail of this one); promised a tick short of that, so rounding cannot move the decision.
            self._hold = ("follow", max(1, int((plan.switch_time - 3.0 * h) / h) + 1), u1)
            self._arc_start = (xi, x2)
            return u1
        found = self._tick_plan(xi, x2, plan)
        if found is not None:
            u, n1, n2 = found
            if n1 == 0 and u == u2 and n2 > _ARC_MARGIN:
                # Riding the final arc: u2 for n2 more ticks if the state follows the model.
                self._hold = ("follow", n2 - _ARC_MARGIN, u2)
                self._arc_start = (xi, x2)
            return u
        return self._onto_curve(xi, x2, u1, u2) if plan.switch_time < h else u1

    def _follows(self, xi, v, ticks, u):
        """Whether (xi, v) is, to rounding, the model's state ``ticks`` ticks after the promise under input u."""
        xp, vp = arcs.arc_f(self.model.a, self.model.b * u, self._arc_start[0], self._arc_start[1], ticks * self.period)
        return abs(xi - xp) <= _FOLLOW_TOL * self._scale_x and abs(v - vp) <= _FOLLOW_TOL * self._scale_v

    def hold_ticks(self):
        return self._hold[1] - self._since

    def holds(self, x1, x2):
        kind, _, u = self._hold
        xi = np.asarray(x1, dtype=float) - self.target
        v = np.asarray(x2, dtype=float)
        rest = (np.abs(xi) <= _REST_TOL * self._scale_x) & (np.abs(v) <= _REST_TOL * self._scale_v)
        if kind == "rest":
            return rest
        if kind != "follow":
            return np.zeros(xi.shape, dtype=bool)
        # The state must follow the model's arc under u to rounding; then every tick's plan is the tail of the one
        # that made the promise and gives u again.
        j = (self._since + np.arange(1, xi.size + 1)) * self.period
        xp, vp = arcs.arc(self.model.a, self.model.b * u, self._arc_start[0], self._arc_start[1], j)
        # Half the scalar rule's tolerance: numpy's and libm's exp differ in the last bit, and a tick refused here is
        # simply computed by the scalar rule, while one accepted here must be accepted there too.
        tol = 0.5 * _FOLLOW_TOL
        close = (np.abs(xi - xp) <= tol * self._scale_x) & (np.abs(v - vp) <= tol * self._scale_v)
        return ~rest & close

    def observe(self, x1, x2):
        self._since += len(x1)
        if len(x1):
            self._scale_x = max(self._scale_x, float(np.max(np.abs(np.asarray(x1) - self.target))))
            self._scale_v = max(self._scale_v, float(np.max(np.abs(x2))))

    def _tick_plan(self, xi, v, plan):
        """First input of the shortest feasible tick sequence (n1 x first, u_a, n2 x second, u_b), or None.

        Candidates per N: the plan's order (u1 then u2) with n1 next to t1/h, and "already on the final arc"
        (u2 for N - 2 ticks, then the free pair), which is what a state a rounding error before the curve needs.
        """
        m, h = self.model, self.period
        a, b = m.a, m.b
        lo = m.u_min * (1.0 + _BOUND_SLACK)
        hi = m.u_max * (1.0 + _BOUND_SLACK)
        u1, u2 = plan.controls
        gp, gv = self._gp, self._gv
        n_min = max(1, math.ceil(plan.duration / h - 1e-9))
        k1 = int(plan.switch_time / h)
        for n in range(n_min, n_min + _EXTRA_TICKS + 1):
            if n == 1:  # one tick: the state must lie on the one-tick line
                u = -arcs.arc_f(a, 0.0, xi, v, h)[1] / gv  # velocity zero after one tick
                x_end, _ = arcs.arc_f(a, b * u, xi, v, h)
                if lo <= u <= hi and abs(x_end) <= 1e-12 * max(1.0, abs(xi)):
                    return self._snap(u), 0, 0
                continue
            candidates = [(u1, k1, u2), (u1, k1 - 1, u2), (u1, k1 + 1, u2), (u2, n - 2, u2)]
            for first, n1, second in candidates:
                n2 = n - 2 - n1
                if n1 < 0 or n2 < 0:
                    continue
                x, w = arcs.arc_f(a, b * first, xi, v, n1 * h)
                x, w = arcs.arc_f(a, 0.0, x, w, h)
                x, w = arcs.arc_f(a, b * second, x, w, n2 * h)
                fx, fv = arcs.arc_f(a, 0.0, x, w, h)  # final state with u_a = u_b = 0
                gx, gw = arcs.arc_f(a, 0.0, gp, gv, n2 * h)
                ga_x, ga_v = arcs.arc_f(a, 0.0, gx, gw, h)  # effect of u_a on the final state
                det = ga_x * gv - ga_v * gp
                if det == 0.0:
                    continue
                u_a = (-fx * gv + fv * gp) / det
                u_b = (-ga_x * fv + ga_v * fx) / det
                if lo <= u_a <= hi and lo <= u_b <= hi:
                    return (first if n1 > 0 else self._snap(u_a)), n1, n2
        return None

    def _snap(self, u):
        """Clip to the bounds, and a value within the slack of a bound is that bound: riding a bound uses it exactly."""
        m = self.model
        for bound in (m.u_min, m.u_max):
            if abs(u - bound) <= _BOUND_SLACK * abs(bound):
                return bound
        return self._clip(u)

    def _onto_curve(self, xi, v, u1, u2):
        """Constant u in [min(u1,u2), max(u1,u2)] whose tick ends on the switching curve."""
        m = self.model

        def s_of(u):
            x_end, v_end = self._tick_end(xi, v, u)
            return switching_function_f(m.a, m.acc_pos, m.acc_neg, x_end, v_end)

        s1, s2 = s_of(u1), s_of(u2)
        if s2 == 0.0 or (s1 > 0.0) == (s2 > 0.0):
            return u2  # already on the curve to rounding: ride it
        (u_pos, s_pos), (u_neg, s_neg) = ((u1, s1), (u2, s2)) if s1 > 0.0 else ((u2, s2), (u1, s1))
        # Bisection, to 4e-16 of the larger end of the bracket.
        u, _ = roots.illinois_f(s_of, u_pos, s_pos, u_neg, s_neg, rtol=4e-16, bisect=True, max_iter=200)
        return self._clip(u)
