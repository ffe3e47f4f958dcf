"""What a run drives, once per control tick, on plain floats: a :class:`Law` for every axis together, of two kinds,
one :class:`AxisController` per axis (through :class:`AxisLaws`) or one law for all axes (the path law,
:class:`~tmc_mujoco.control.path.PathController`)."""

from __future__ import annotations

import inspect
import operator
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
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

    # --- what the run reports of a move ------------------------------------------------------------------------
    @property
    def approach_engaged(self) -> bool:
        """Whether the current move was handed to a final approach (a law that meets a plant unlike its model)."""
        return False

    def learned(self) -> dict | None:
        """What the controller has measured of its plant, as plain data; None for one that measures nothing."""
        return None

    def load_trace(self, n: int) -> np.ndarray | None:
        """The load estimate [units of u] each of the first ``n`` ticks' outputs was decided with, shape (n,); None
        for a controller that estimates no load."""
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


class Law(ABC):
    """Every axis's input for one control tick, from the tick's state: what a run calls.

    Attributes:
        models: the law's model of each axis, in the run's axis order (a synchronized move is planned on them).

    Inputs are in the axes' own coordinates, as for :class:`AxisController`. The batched stepping's promise
    (:meth:`hold_ticks`, :meth:`holds`, :meth:`observe`) is the law's over all its axes: a law that makes none is
    called every tick.
    """

    models: tuple[AxisModel, ...]

    @abstractmethod
    def __call__(self, t: float, xs: Sequence[float], vs: Sequence[float]) -> list[float]:
        """Inputs u, one per axis, for the tick that starts at time ``t`` [s] in state ``xs`` [m], ``vs`` [m/s]."""

    def start_move(self, i: int, target: float, bound_scale: float = 1.0, delay_ticks: int = 0) -> None:
        """Axis ``i``'s set-point becomes ``target`` [m] at this tick (see :meth:`AxisController.set_target`). A law
        that follows a plan of its own has no use for it."""
        return None

    def approach_engaged(self, i: int) -> bool:
        """Whether axis ``i``'s current move was handed to a final approach."""
        return False

    def learned(self, i: int) -> dict | None:
        """What the law has measured of axis ``i``'s plant, or None."""
        return None

    def load_trace(self, i: int, n: int) -> np.ndarray | None:
        """Axis ``i``'s load estimate over the first ``n`` ticks (see :meth:`AxisController.load_trace`), or None."""
        return None

    def hold_ticks(self) -> int:
        """Ticks, from the last call on, for which the last inputs hold if the state follows the law's models."""
        return 1

    def holds(self, xs: Sequence[np.ndarray], vs: Sequence[np.ndarray]) -> np.ndarray:
        """Whether the last inputs are again the inputs at each of K states (one array of shape (K,) per axis)."""
        return np.zeros(np.shape(xs[0]), dtype=bool)

    def observe(self, xs: Sequence[np.ndarray], vs: Sequence[np.ndarray]) -> None:
        """K ticks accepted under :meth:`holds` without a call: update what a call would have updated."""
        return None


class AxisLaws(Law):
    """The law of independent axes: one :class:`AxisController` per axis, each on its own state."""

    def __init__(self, controllers: Sequence[AxisController]):
        self.controllers = tuple(controllers)
        self.models = tuple(c.base_model for c in self.controllers)
        # bound once: this is the run's per-tick path, where a call through the instance costs a lookup per axis
        self._calls = tuple(c.__call__ for c in self.controllers)

    def __call__(self, t, xs, vs):
        return list(map(operator.call, self._calls, xs, vs))

    def start_move(self, i, target, bound_scale=1.0, delay_ticks=0):
        # only the exact law waits at rest (a synchronized move's delay): the others take no delay
        extra = {"delay_ticks": delay_ticks} if delay_ticks else {}
        self.controllers[i].set_target(target, bound_scale=bound_scale, **extra)

    def approach_engaged(self, i):
        return self.controllers[i].approach_engaged

    def learned(self, i):
        return self.controllers[i].learned()

    def load_trace(self, i, n):
        return self.controllers[i].load_trace(n)

    def hold_ticks(self):
        return min(c.hold_ticks() for c in self.controllers)

    def holds(self, xs, vs):
        ok = np.ones(np.shape(xs[0]), dtype=bool)
        for c, x, v in zip(self.controllers, xs, vs, strict=True):
            ok &= c.holds(x, v)
        return ok

    def observe(self, xs, vs):
        for c, x, v in zip(self.controllers, xs, vs, strict=True):
            c.observe(x, v)
