"""Boundary-layer versions of the paper's law: what a reader of eq. (26) and Remark 1 would probably implement.

Eq. (26) as written (:class:`~tmc_mujoco.control.paper.PaperTanhLaw`) uses ``tanh(100*x2)`` only where ``s == 0``
exactly, which never happens in floating point; so it is eq. (24) in practice. Two readings that do change the law:

* :class:`PaperBandLaw` (``paper-band``): the on-curve test ``s == 0`` is replaced by a band ``|s| <= delta``; inside
  it ``u = -u_max*tanh(k*x2)`` (the branch input, smoothed), outside it ``-u_max*sgn(s)``.
* :class:`SaturatedLayerLaw` (``paper-sat``): Remark 1's ``sat``: ``u = -u_max*sat(s/delta)``, the classic
  sliding-mode boundary layer.

Both are written for either sign of b and asymmetric bounds by using the inputs that give the extreme accelerations.
"""

from __future__ import annotations

import math

from ..errors import InvalidParameter
from .base import AxisController, Option


class _Layer(AxisController):
    options = {"bl_delta": Option("delta", "number", "half-width of the boundary layer around the curve [m]")}

    def __init__(self, model, period, delta: float = 0.01):
        super().__init__(model, period)
        if not delta > 0.0:
            raise InvalidParameter(f"boundary layer delta must be > 0 m, got {delta!r}")
        self.delta = float(delta)


class PaperBandLaw(_Layer):
    """``|s| > delta``: ``-u_max*sgn(b*s)``; ``|s| <= delta``: ``-u_max*tanh(k*x2)`` (sign for b, branch bound).

    Args:
        k: tanh gain [s/m] (the paper's 100).
        delta: half-width of the band around the curve [m].
    """

    name = "paper-band"
    options = {**_Layer.options, "tanh_k": Option("k", "number", "tanh gain inside the band [s/m]")}

    def __init__(self, model, period, k: float = 100.0, delta: float = 0.01):
        super().__init__(model, period, delta)
        self.k = float(k)

    def __call__(self, x1, x2):
        s = self._s(x1, x2)
        if not abs(s) <= self.delta:
            return self._bang(s, x2)
        m = self.model
        return abs(math.tanh(self.k * x2)) * (m.u_neg if x2 > 0.0 else m.u_pos)


class SaturatedLayerLaw(_Layer):
    """``u = -u_max*sat(s/delta)`` (for b > 0): linear in s inside ``|s| < delta``, the bang outside.

    Args:
        delta: boundary-layer half-width [m].
    """

    name = "paper-sat"

    def __call__(self, x1, x2):
        s = self._s(x1, x2)
        m = self.model
        if math.isnan(s):
            return 0.0
        r = max(-1.0, min(1.0, s / self.delta))
        return r * (m.u_neg if r > 0.0 else -m.u_pos)
