"""Paper Remark 3: the switching curve from a precomputed lookup table instead of ``log`` at every tick.

Choice made here. The table holds the exact curve ``Gamma(v)`` (position of the switching curve relative to the
target, as a function of velocity) on two uniform grids, one per branch (``[v_lo, 0]`` ends under the positive
extreme acceleration, ``[0, v_hi]`` under the negative one), so the curve's kink at ``v = 0`` is a grid node. It is
interpolated either linearly or by cubic Hermite interpolation with the exact slopes ``Gamma'(v) = v/(a*v + A)``
(also tabulated; error O(dv^4)). For an unstable axis (a > 0) the grid stops at ``(1 - margin)`` of the feasible band
edge ``-A/a``, where ``Gamma`` has a log singularity; outside the grid the curve is evaluated directly (counted in
:attr:`CurveTable.fallbacks`).

The controller :class:`LutSampled` is the exact sampled law with the table in place of every curve evaluation and no
re-planning: at each tick it applies the bang toward the (tabulated) curve, or, if that bang would cross the curve
within the tick, the one constant input between the two bangs whose tick ends on the tabulated curve; near the
target a two-tick dead-beat pair (``Phi^2 x + Phi Gamma u_k + Gamma u_k+1 = target``, both inside the bounds) lands
it exactly. It therefore needs only
table lookups and a few multiplications per tick, which is what Remark 3 asks for.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..core import arcs, planner, roots
from ..errors import InvalidParameter
from .base import AxisController, Option

# Same meaning as in the exact sampled law: bound slack for the dead-beat pair, and the at-rest band.
_BOUND_SLACK = 1e-12
_REST_TOL = 1e-9
_DEFAULT_SPAN = 10.0  # [m/s] table half-range when the feasible band is unbounded (a <= 0) and no span is given


class CurveTable:
    """``Gamma(v)`` on two uniform grids with linear or cubic-Hermite interpolation.

    Args:
        a: drift [1/s]; acc_pos > 0 > acc_neg: extreme accelerations [m/s^2].
        size: grid points per branch (>= 2); the table stores ``2*size - 1`` values (and as many slopes if cubic).
        cubic: cubic Hermite (True) or linear (False) interpolation.
        margin: fraction of the band edge left out of the grid for a > 0 (0 < margin < 1).
        span: velocity half-range [m/s] used when the band is unbounded on a side (a <= 0).
    """

    def __init__(self, a: float, acc_pos: float, acc_neg: float, size: int = 257, cubic: bool = True,
                 margin: float = 0.02, span: float | None = None):
        size = int(size)
        if size < 2:
            raise InvalidParameter(f"lookup table size must be >= 2 points per branch, got {size}")
        if not 0.0 < margin < 1.0:
            raise InvalidParameter(f"lookup table margin must be in (0, 1), got {margin!r}")
        self.a, self.acc_pos, self.acc_neg = float(a), float(acc_pos), float(acc_neg)
        self.size, self.cubic, self.margin = size, bool(cubic), float(margin)
        lo, hi = planner.velocity_band(a, acc_pos, acc_neg)
        span = _DEFAULT_SPAN if span is None else float(span)
        self.v_lo = lo * (1.0 - margin) if math.isfinite(lo) else -span
        self.v_hi = hi * (1.0 - margin) if math.isfinite(hi) else span
        self.fallbacks = 0
        # Plain Python lists: the per-tick path indexes them with ints (faster than numpy scalars in CPython).
        self._neg = self._branch(np.linspace(self.v_lo, 0.0, size), acc_pos)  # v <= 0
        self._pos = self._branch(np.linspace(0.0, self.v_hi, size), acc_neg)  # v >= 0
        self._dv_neg = -self.v_lo / (size - 1)
        self._dv_pos = self.v_hi / (size - 1)

    def _branch(self, v, acc):
        g = planner.curve_position(self.a, self.acc_pos, self.acc_neg, v)
        with np.errstate(invalid="ignore", divide="ignore"):
            dg = np.where(v == 0.0, 0.0, v / (self.a * v + acc))
        return [float(x) for x in g], [float(x) for x in dg]

    @property
    def n_values(self) -> int:
        """Stored numbers (curve values, plus slopes if cubic)."""
        return (2 * self.size - 1) * (2 if self.cubic else 1)

    @property
    def nbytes(self) -> int:
        """Memory of the table as float64 [bytes]."""
        return 8 * self.n_values

    def __call__(self, v: float) -> float:
        """Tabulated ``Gamma(v)`` [m] (direct evaluation outside the grid)."""
        if v >= 0.0:
            if v > self.v_hi:
                self.fallbacks += 1
                return planner.curve_position_f(self.a, self.acc_pos, self.acc_neg, v)
            g, dg = self._pos
            dv = self._dv_pos
            x = v / dv
        else:
            if v < self.v_lo:
                self.fallbacks += 1
                return planner.curve_position_f(self.a, self.acc_pos, self.acc_neg, v)
            g, dg = self._neg
            dv = self._dv_neg
            x = (v - self.v_lo) / dv
        i = int(x)
        if i >= self.size - 1:
            i = self.size - 2
        t = x - i
        g0, g1 = g[i], g[i + 1]
        if not self.cubic:
            return g0 + t * (g1 - g0)
        t2 = t * t
        t3 = t2 * t
        return ((2.0 * t3 - 3.0 * t2 + 1.0) * g0 + (t3 - 2.0 * t2 + t) * dv * dg[i]
                + (-2.0 * t3 + 3.0 * t2) * g1 + (t3 - t2) * dv * dg[i + 1])

    def max_error(self, v_range: tuple[float, float] | None = None, per_cell: int = 16) -> tuple[float, float]:
        """``(max |Gamma_table - Gamma|, velocity where it occurs)`` on a dense grid (``per_cell`` points per cell)
        over ``v_range`` [m/s] (default: the whole table). This is the max |s| error, since ``s = xi - Gamma``."""
        lo, hi = (self.v_lo, self.v_hi) if v_range is None else v_range
        lo, hi = max(lo, self.v_lo), min(hi, self.v_hi)
        n = int(per_cell * (self.size - 1) * (hi - lo) / (self.v_hi - self.v_lo)) + 2
        v = np.linspace(lo, hi, max(n, 2))
        exact = planner.curve_position(self.a, self.acc_pos, self.acc_neg, v)
        fallbacks = self.fallbacks
        tab = np.array([self(float(x)) for x in v])
        self.fallbacks = fallbacks
        err = np.abs(tab - exact)
        i = int(np.argmax(err))
        return float(err[i]), float(v[i])


def call_cost(table: CurveTable, n: int = 200_000, seed: int = 0) -> dict:
    """Per-call cost [ns] of the table vs direct evaluation of ``Gamma``, measured now, in this process.

    Both are timed with :func:`time.perf_counter` over the same ``n`` random velocities inside the table's range,
    scalar (one Python call per value, as in the per-tick controller) and vectorized (numpy over the whole array:
    ``np.interp`` for the table, :func:`planner.curve_position` for the direct curve). Returns a dict of ns/call.
    """
    rng = np.random.default_rng(seed)
    v = rng.uniform(table.v_lo, table.v_hi, n)
    vs = [float(x) for x in v]
    a, ap, an = table.a, table.acc_pos, table.acc_neg
    direct_f = planner.curve_position_f

    def best(fn, reps=3):
        out = math.inf
        for _ in range(reps):
            t0 = time.perf_counter()
            fn()
            out = min(out, time.perf_counter() - t0)
        return out * 1e9 / n

    t_table = best(lambda: [table(x) for x in vs])
    t_direct = best(lambda: [direct_f(a, ap, an, x) for x in vs])
    grid = np.concatenate([np.linspace(table.v_lo, 0.0, table.size), np.linspace(0.0, table.v_hi, table.size)[1:]])
    values = planner.curve_position(a, ap, an, grid)
    t_table_vec = best(lambda: np.interp(v, grid, values))
    t_direct_vec = best(lambda: planner.curve_position(a, ap, an, v))
    return {"n_calls": n, "scalar_table_ns": t_table, "scalar_direct_ns": t_direct,
            "vectorized_linear_table_ns": t_table_vec, "vectorized_direct_ns": t_direct_vec}


class LutSampled(AxisController):
    """The sampled minimum-time law with the switching curve from a :class:`CurveTable` (no planner calls).

    Args:
        model, period: as for every controller.
        table_size: grid points per branch.
        cubic: cubic Hermite (default) or linear interpolation.
        margin: see :class:`CurveTable`.
    """

    name = "lut"
    options = {
        # A TOML number (10.0 as much as 10) is a count here.
        "lut_size": Option("table_size", "number", "grid points per branch of the table [-]", convert=int),
        "lut_cubic": Option("cubic", "bool", "cubic Hermite (true) or linear (false) interpolation"),
    }

    def __init__(self, model, period, table_size: int = 257, cubic: bool = True, margin: float = 0.02):
        super().__init__(model, period)
        if model.limited:  # its table is the plain curve, its landing the frictionless dead-beat pair
            raise InvalidParameter(
                f"the lookup-table law (paper Remark 3) has no velocity cap or dry friction; this axis has v_max "
                f"{model.v_max!r} m/s and coulomb {model.coulomb!r}: use the exact controller")
        a, b, h = model.a, model.b, self.period
        z = a * h
        self._e = math.exp(z)
        self._g1 = h * float(arcs.phi1(z))  # position gain of x2 over one tick
        self._gp = b * h * h * float(arcs.phi2(z))  # Gamma: position per unit u
        self._gv = b * self._g1  # Gamma: velocity per unit u
        phi = np.array([[1.0, self._g1], [0.0, self._e]])
        gam = np.array([self._gp, self._gv])
        self._phi2 = tuple(map(float, (phi @ phi).ravel()))
        self._deadbeat = tuple(map(float, np.linalg.inv(np.column_stack([phi @ gam, gam])).ravel()))
        self._scale_x = self._scale_v = 1.0
        self._table_args = (int(table_size), bool(cubic), float(margin))
        self._tables = {}
        self.table = self._table_for(model)

    def _table_for(self, m):
        key = (m.a, m.acc_pos, m.acc_neg)
        if key not in self._tables:
            n, cubic, margin = self._table_args
            self._tables[key] = CurveTable(m.a, m.acc_pos, m.acc_neg, n, cubic, margin)
        return self._tables[key]

    def set_target(self, target, bound_scale=1.0):
        super().set_target(target, bound_scale)
        self._scale_x = self._scale_v = 1.0
        self.table = self._table_for(self.model)

    def _tick_end(self, xi, v, u):
        return xi + self._g1 * v + self._gp * u, self._e * v + self._gv * u

    def _s_end(self, xi, v, u):
        x_end, v_end = self._tick_end(xi, v, u)
        return x_end - self.table(v_end)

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
        if not m.is_feasible(x2):
            return float(m.control(xi, x2))
        u_pos, u_neg = m.acc_pos / m.b, m.acc_neg / m.b  # inputs giving A_pos and A_neg
        s = xi - self.table(x2)
        if s > 0.0 or (s == 0.0 and x2 > 0.0):
            u_toward, u_other = u_neg, u_pos
        else:
            u_toward, u_other = u_pos, u_neg
        s_t = self._s_end(xi, x2, u_toward)
        side = 1.0 if u_toward == u_neg else -1.0  # the sign of s that u_toward reduces
        if s_t * side > 0.0:
            return u_toward  # the tick ends on the same side: keep braking toward the curve
        s_o = self._s_end(xi, x2, u_other)
        if s_o * side <= 0.0:
            return u_other
        # Root of s_end(u) between u_toward (s_t, past the curve) and u_other (s_o, before it): Illinois regula falsi
        # from the latest point, taken in side*s_end (> 0 at u_other), to 4e-16 of the larger bound.
        scale = max(abs(u_pos), abs(u_neg))
        u, _ = roots.illinois_f(
            lambda u: side * self._s_end(xi, x2, u), u_other, side * s_o, u_toward, side * s_t,
            xtol=4e-16 * scale, secant_from="latest", latest="pos", inclusive=True, max_iter=60,
        )
        return self._clip(u)
