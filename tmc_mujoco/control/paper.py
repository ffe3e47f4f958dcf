"""The paper's switching law, eq. (24) with sgn and eq. (26) with tanh on the curve, as written."""

from __future__ import annotations

import math

from .base import AxisController, Option


class PaperLaw(AxisController):
    """Eq. (24): ``u = -u_max*sgn(b*s)`` off the curve, ``-u_max*sgn(b*x2)`` on it (asymmetric bounds: the bound
    of the branch). Sampled, it chatters along the curve: every tick the state crosses it and the sign flips."""

    name = "paper"

    def __call__(self, x1: float, x2: float) -> float:
        return self._bang(self._s(x1, x2), x2)


class PaperTanhLaw(AxisController):
    """Eq. (26): eq. (24) with ``sgn(b*x2)`` replaced by ``tanh(k*x2)`` where ``s == 0``.

    ``s`` is exactly zero only on a set of measure zero, so in floating point this law behaves as eq. (24); it is
    implemented as written to show that.
    """

    name = "paper-tanh"
    options = {"tanh_k": Option("k", "number", "tanh gain on the curve [s/m] (the paper's 100)")}

    def __init__(self, model, period, k: float = 100.0):
        super().__init__(model, period)
        self.k = float(k)

    def __call__(self, x1: float, x2: float) -> float:
        s = self._s(x1, x2)
        if s != 0.0:
            return self._bang(s, x2)
        # On the curve the state brakes with its branch's input: acc_neg for x2 > 0, acc_pos for x2 < 0.
        branch_u = self.model.u_neg if x2 > 0.0 else self.model.u_pos
        return abs(math.tanh(self.k * x2)) * branch_u
