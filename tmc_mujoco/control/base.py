"""The controller interface: plain floats in, one input out, once per control tick."""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..core.axis import AxisModel
from ..core.planner import switching_function_f

#: Kinds of scenario option values, as the scenario reader checks them: a number > 0, a pair of numbers, a boolean.
OPTION_KINDS = ("number", "pair", "bool")


@dataclass(frozen=True)
class Option:
    """One scenario option (``[options]`` table) a controller reads.

    Attributes:
        param: the keyword of the controller's ``__init__`` that receives the value; its default there is the
            option's default.
        kind: how the scenario checks the value, one of :data:`OPTION_KINDS`.
        doc: one line, with the unit in brackets.
        convert: applied to the checked value before it is passed (e.g. ``int`` for a count read as a number).
    """

    param: str
    kind: str
    doc: str
    convert: Callable | None = None

    def __post_init__(self):
        if self.kind not in OPTION_KINDS:
            raise ValueError(f"option kind must be one of {', '.join(OPTION_KINDS)}, got {self.kind!r}")


class AxisController(ABC):
    """A sampled controller for one axis, holding its output for one period.

    Args:
        model: the controller's model of the axis (it may differ from the plant: model mismatch).
        period: control period h [s].

    Inputs are in the axis's own coordinates: position [m], velocity [m/s], and u is the input above the hold
    value (0 holds the axis at rest), bounded by ``[model.u_min, model.u_max]``.
    """

    name = "base"
    #: Whether ``__init__`` takes ``tick_map``: the plant's exact one-period map, which the simulation identifies from
    #: the compiled model (:class:`~tmc_mujoco.core.discrete.TickMap`).
    uses_tick_map = False
    #: Scenario option key -> :class:`Option`. Keys are shared between controllers that take the same parameter
    #: (``tanh_k`` is the tanh gain of both ``paper-tanh`` and ``paper-band``); a scenario may set keys of other
    #: controllers, which this one ignores.
    options: Mapping[str, Option] = {}

    @classmethod
    def option_kwargs(cls, values: Mapping) -> dict:
        """The ``__init__`` keywords for the scenario option ``values`` this controller declares (others ignored)."""
        out = {}
        for key, opt in cls.options.items():
            if key in values:
                out[opt.param] = values[key] if opt.convert is None else opt.convert(values[key])
        return out

    @classmethod
    def option_defaults(cls) -> dict:
        """Scenario option key -> its default, read from the ``__init__`` signature (the one place it is written)."""
        params = inspect.signature(cls.__init__).parameters
        return {key: params[opt.param].default for key, opt in cls.options.items()}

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
