"""The controller interface: plain floats in, one input out, once per control tick."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..core.axis import AxisModel
from ..core.planner import switching_function_f


class AxisController(ABC):
    """A sampled controller for one axis, holding its output for one period.

    Args:
        model: the controller's model of the axis (it may differ from the plant: model mismatch).
        period: control period h [s].

    Inputs are in the axis's own coordinates: position [m], velocity [m/s], and u is the input above the hold
    value (0 holds the axis at rest), bounded by ``[model.u_min, model.u_max]``.
    """

    name = "base"

    def __init__(self, model: AxisModel, period: float):
        self.base_model = model
        self.model = model
        self.period = float(period)
        self.target = 0.0

    def set_target(self, target: float, bound_scale: float = 1.0) -> None:
        """Start a new move to ``target`` [m], using the bounds scaled by ``bound_scale`` in (0, 1] for it
        (a synchronized move slows the faster axes down this way)."""
        self.target = float(target)
        self.model = self.base_model if bound_scale == 1.0 else self.base_model.scaled(bound_scale=bound_scale)

    @abstractmethod
    def __call__(self, x1: float, x2: float) -> float:
        """Input u for the tick that starts at state (x1 [m], x2 [m/s])."""

    # --- batched stepping (optional) ---------------------------------------------------------------------------
    # A controller whose output is known to stay the same for several ticks lets the simulation step those ticks
    # in C. The promise is checked afterwards on the states actually reached, with the same decision rule, so the
    # result equals calling the controller at every tick.

    def hold_ticks(self) -> int:
        """Ticks, from the last call on, for which the last output holds if the state follows this controller's
        model (1: no promise)."""
        return 1

    def holds(self, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
        """Whether the last output is again the output at each of these states (shape (K,) each)."""
        return np.zeros(np.shape(x1), dtype=bool)

    def observe(self, x1: np.ndarray, x2: np.ndarray) -> None:
        """Ticks accepted under :meth:`holds` without a call: update any state a call would have updated."""
        return None

    # --- scalar switching-curve helpers for the per-tick path (numpy on single values costs ~20x more) ---------
    def _s(self, x1: float, x2: float) -> float:
        """The switching function at (x1, x2) for the current target, on plain floats."""
        m = self.model
        return switching_function_f(m.a, m.acc_pos, m.acc_neg, x1 - self.target, x2)

    def _bang(self, s: float, x2: float) -> float:
        """Eq. (24) generalized, given s: brake toward the curve; on it, the branch's input; 0 at the target."""
        m = self.model
        if s > 0.0:
            return m.u_neg
        if s < 0.0:
            return m.u_pos
        return m.u_neg if x2 > 0.0 else (m.u_pos if x2 < 0.0 else 0.0)

    def _clip(self, u: float) -> float:
        return min(max(u, self.model.u_min), self.model.u_max)
