"""Exact sampled-data minimum-time control for a zero-order hold of period h."""

from __future__ import annotations

import math

import numpy as np

from .. import arcs
from ..errors import InfeasibleStateError
from ..planner import switching_function_f
from .base import AxisController

# Relative slack on the bounds when accepting a dead-beat solution: rounding only.
_BOUND_SLACK = 1e-12
# At rest within this band (relative to the move's position and velocity scales, at least 1 m and 1 m/s) the hold
# input is applied, so rounding noise never flips the sign of u. The landing error is set by the representation of the
# target: one ulp of position, amplified by the dead-beat gain (~1/(b h^2)), is ~1e-13 m/s. On an unstable axis (a > 0)
# that drift grows like e^(a t) and is corrected (one dead-beat pair) only once it leaves the band: ~8/a seconds later.
_REST_TOL = 1e-9


class ExactSampled(AxisController):
    """Minimum-time control under a zero-order hold, exact up to rounding.

    The continuous-time optimum switches at an instant that is almost never a tick, and ends at T*, which is almost
    never a tick either; applying the continuous law at the ticks therefore crosses the switching curve and chatters
    around it. This law instead uses the exact zero-order-hold transition of the axis,
    ``x(k+1) = Phi x(k) + Gamma u(k)``, and at every tick, from the measured state:

    1. At the target (within rounding): the hold input 0. Nothing flips sign at rest.
    2. Dead-beat: the unique pair ``(u_k, u_k+1)`` with ``Phi^2 x + Phi Gamma u_k + Gamma u_k+1 = target`` is
       computed (a fixed 2x2 inverse); if both lie within the bounds, ``u_k`` is applied and the state lands exactly
       on the target within two ticks. A feasible dead-beat pair implies T* <= 2h, so this never fires early.
    3. Otherwise re-plan exactly (:meth:`AxisModel.plan`). If the switch is at least one period away, apply the
       first bang.
    4. If the switch falls inside this tick, apply the one constant input, between the two bangs, that puts the state
       on the switching curve at the end of the tick (a scalar root, by safeguarded Newton). From there the curve is
       invariant under the second bang, so the following ticks apply it exactly, without crossing.

    The result arrives within two ticks of T*, switches the sign of u at most twice (the switch, and possibly the
    dead-beat pair), and is silent at rest.
    """

    name = "exact"

    def __init__(self, model, period):
        super().__init__(model, period)
        a, b, h = model.a, model.b, self.period
        z = a * h
        self._e = math.exp(z)
        self._g1 = h * float(arcs.phi1(z))  # position gain of x2 over one tick
        self._gp = b * h * h * float(arcs.phi2(z))  # Gamma: position per unit u
        self._gv = b * self._g1  # Gamma: velocity per unit u
        phi = np.array([[1.0, self._g1], [0.0, self._e]])
        gam = np.array([self._gp, self._gv])
        # Plain floats: this runs every tick, where numpy's per-call overhead would dominate.
        self._phi2 = tuple(map(float, (phi @ phi).ravel()))
        self._deadbeat = tuple(map(float, np.linalg.inv(np.column_stack([phi @ gam, gam])).ravel()))
        self._scale_x = self._scale_v = 1.0

    def set_target(self, target, bound_scale=1.0):
        super().set_target(target, bound_scale)
        self._scale_x = self._scale_v = 1.0

    def _tick_end(self, xi, v, u):
        return xi + self._g1 * v + self._gp * u, self._e * v + self._gv * u

    def __call__(self, x1, x2):
        m = self.model
        xi = x1 - self.target
        self._scale_x = max(self._scale_x, abs(xi))
        self._scale_v = max(self._scale_v, abs(x2))
        if abs(xi) <= _REST_TOL * self._scale_x and abs(x2) <= _REST_TOL * self._scale_v:
            return 0.0
        p00, p01, p10, p11 = self._phi2
        r0, r1 = -(p00 * xi + p01 * x2), -(p10 * xi + p11 * x2)
        d00, d01, d10, d11 = self._deadbeat
        u_now, u_next = d00 * r0 + d01 * r1, d10 * r0 + d11 * r1
        lo = m.u_min * (1.0 + _BOUND_SLACK)
        hi = m.u_max * (1.0 + _BOUND_SLACK)
        if lo <= u_now <= hi and lo <= u_next <= hi:
            return self._clip(float(u_now))
        try:
            plan = m.plan((xi, x2))
        except InfeasibleStateError:
            # Beyond the feasible band of an unstable axis nothing reaches the target; push toward the band.
            return float(m.control(xi, x2))
        u1, u2 = plan.controls
        if plan.switch_time >= self.period:
            return u1
        return self._onto_curve(xi, x2, u1, u2)

    def _onto_curve(self, xi, v, u1, u2):
        """Constant u in [min(u1,u2), max(u1,u2)] whose tick ends on the switching curve."""
        m = self.model

        def s_of(u):
            x_end, v_end = self._tick_end(xi, v, u)
            return switching_function_f(m.a, m.acc_pos, m.acc_neg, x_end, v_end)

        s1, s2 = s_of(u1), s_of(u2)
        if s2 == 0.0 or (s1 > 0.0) == (s2 > 0.0):
            return u2  # already on the curve to rounding: ride it
        lo_u, hi_u, s_lo = (u1, u2, s1) if u1 < u2 else (u2, u1, s2)
        u = u2 + (u1 - u2) * s2 / (s2 - s1)  # secant start
        for _ in range(60):
            su = s_of(u)
            if su == 0.0:
                break
            if (su > 0.0) == (s_lo > 0.0):
                lo_u = u
            else:
                hi_u = u
            x_end, v_end = self._tick_end(xi, v, u)
            acc2 = m.acc_pos if v_end < 0.0 else m.acc_neg
            # ds/du = dx_end/du - Gamma'(v_end) dv_end/du with Gamma'(v) = v/(a v + A)
            slope = self._gp - v_end / (m.a * v_end + acc2) * self._gv
            new = u - su / slope if slope != 0.0 else 0.5 * (lo_u + hi_u)
            if not lo_u < new < hi_u:
                new = 0.5 * (lo_u + hi_u)
            if abs(new - u) <= 4e-16 * max(abs(u), abs(u1)):
                u = new
                break
            u = new
        return self._clip(u)
