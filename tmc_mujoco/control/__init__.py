"""Controllers on plain floats: they never import mujoco or rerun."""

from __future__ import annotations

from ..errors import InvalidParameter
from .base import AxisController
from .boundary import PaperBandLaw, SaturatedLayerLaw
from .exact import ExactSampled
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


def make_controller(name: str, model, period: float, **options) -> AxisController:
    """Build the controller called ``name`` (one of :data:`CONTROLLERS`) for one axis."""
    try:
        cls = CONTROLLERS[name]
    except KeyError:
        raise InvalidParameter(f"unknown controller {name!r}; controllers: {', '.join(CONTROLLERS)}") from None
    return cls(model, period, **options)


__all__ = [
    "AxisController",
    "CONTROLLERS",
    "ExactSampled",
    "LQR",
    "LutSampled",
    "PAPER_EQ27_GAINS",
    "PaperBandLaw",
    "PaperLaw",
    "PaperTanhLaw",
    "PTOS",
    "SaturatedLayerLaw",
    "lqr_gains",
    "make_controller",
]
