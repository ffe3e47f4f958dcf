"""Controllers on plain floats: they never import mujoco or rerun."""

from __future__ import annotations

from ..errors import InvalidParameter
from .base import OPTION_KINDS, AxisController, AxisLaws, Law, Option
from .boundary import PaperBandLaw, SaturatedLayerLaw
from .exact import ExactSampled
from .exact_rate import ExactRateLimited
from .lqr import LQR, PAPER_EQ27_GAINS, lqr_gains
from .lut import LutSampled
from .paper import PaperLaw, PaperTanhLaw
from .ptos import PTOS

CONTROLLERS = {
    "exact": ExactSampled,
    "paper": PaperLaw,
    "paper-tanh": PaperTanhLaw,
    "lqr": LQR,
    "paper-band": PaperBandLaw,
    "paper-sat": SaturatedLayerLaw,
    "ptos": PTOS,
    "lut": LutSampled,
}


def option_kinds() -> dict[str, str]:
    """Every scenario option key any controller declares -> its kind (one of :data:`OPTION_KINDS`).

    Raises:
        TypeError: two controllers declare one key with different kinds (a programming error).
    """
    kinds: dict[str, str] = {}
    for cls in CONTROLLERS.values():
        for key, opt in cls.options.items():
            if kinds.setdefault(key, opt.kind) != opt.kind:
                raise TypeError(f"option {key!r} is declared as {kinds[key]!r} and as {opt.kind!r} ({cls.__name__})")
    return kinds


def make_controller(name: str, model, period: float, **options) -> AxisController:
    """Build the controller called ``name`` (one of :data:`CONTROLLERS`) for one axis.

    Args:
        name: the controller's name.
        model: the controller's model of the axis.
        period: control period [s].
        **options: ``__init__`` keywords of that controller (see :meth:`AxisController.option_kwargs` for the
            scenario's option keys).

    Raises:
        InvalidParameter: unknown name, or an option the controller refuses.
    """
    try:
        cls = CONTROLLERS[name]
    except KeyError:
        raise InvalidParameter(f"unknown controller {name!r}; controllers: {', '.join(CONTROLLERS)}") from None
    return cls(model, period, **options)


__all__ = [
    "AxisController",
    "AxisLaws",
    "CONTROLLERS",
    "ExactRateLimited",
    "ExactSampled",
    "LQR",
    "Law",
    "LutSampled",
    "OPTION_KINDS",
    "Option",
    "PAPER_EQ27_GAINS",
    "PaperBandLaw",
    "PaperLaw",
    "PaperTanhLaw",
    "PTOS",
    "SaturatedLayerLaw",
    "lqr_gains",
    "make_controller",
    "option_kinds",
]
