"""Saturated linear state feedback: an LQR design, or the paper's eq. (27) gains."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidParameter, MissingExtraError
from .base import AxisController, Option

PAPER_EQ27_GAINS = (1.0, 1.5)  # u = -(x1 - y_ref) - 1.5*x2, the paper's eq. (27) as written


def lqr_gains(a: float, b: float, q: tuple[float, float], r: float) -> tuple[float, float]:
    """Continuous-time LQR gain K = R^-1 B^T P for x' = [[0,1],[0,a]] x + [0,b] u, Q = diag(q), R = r.

    Uses scipy's Riccati solver (the optional ``control`` extra).
    """
    try:
        from scipy.linalg import solve_continuous_are
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise MissingExtraError("the lqr controller needs scipy: pip install 'tmc_mujoco[control]'") from exc
    if not (q[0] > 0 and q[1] >= 0 and r > 0):
        raise InvalidParameter(f"LQR weights must be q1 > 0, q2 >= 0, r > 0; got q={q}, r={r}")
    A = np.array([[0.0, 1.0], [0.0, a]])
    B = np.array([[0.0], [b]])
    P = solve_continuous_are(A, B, np.diag(q), np.array([[r]]))
    K = (B.T @ P) / r
    return float(K[0, 0]), float(K[0, 1])


class LQR(AxisController):
    """``u = sat(-K (x - x_ref))``, saturated to the axis bounds unless ``saturate=False``.

    Args:
        gains: (k1, k2) to use as given (e.g. :data:`PAPER_EQ27_GAINS`); if None, designed by :func:`lqr_gains`
            with Bryson's rule: ``Q = diag(1/pos_scale^2, 1/vel_scale^2)``, ``R = 1/u_max^2`` (the input may use
            its full range for an error of ``pos_scale``).
        pos_scale, vel_scale: acceptable position [m] and velocity [m/s] errors of Bryson's rule.
    """

    name = "lqr"
    options = {
        "lqr_gains": Option("gains", "pair", "gains (k1 [ctrl/m], k2 [ctrl*s/m]) used as given instead of designed"),
        "lqr_saturate": Option("saturate", "bool", "clip the input to the axis bounds"),
        "lqr_pos_scale": Option("pos_scale", "number", "acceptable position error of Bryson's rule [m]"),
        "lqr_vel_scale": Option("vel_scale", "number", "acceptable velocity error of Bryson's rule [m/s]"),
    }

    def __init__(self, model, period, gains=None, saturate=True, pos_scale=0.05, vel_scale=0.5):
        super().__init__(model, period)
        if gains is None:
            u_ref = min(model.u_max, -model.u_min)
            gains = lqr_gains(model.a, model.b, (1.0 / pos_scale**2, 1.0 / vel_scale**2), 1.0 / u_ref**2)
        self.gains = (float(gains[0]), float(gains[1]))
        self.saturate = bool(saturate)

    def __call__(self, x1, x2):
        u = -self.gains[0] * (x1 - self.target) - self.gains[1] * x2
        return self._clip(u) if self.saturate else float(u)
