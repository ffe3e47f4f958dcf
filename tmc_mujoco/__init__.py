"""Exact minimum-time control of Cartesian (gantry) robots, simulated in MuJoCo and recorded to Rerun."""

from .core.axis import AxisModel, MinTimePlan
from .errors import InfeasibleStateError, InvalidParameter, ModelError, ScenarioError, TmcError

__all__ = [
    "AxisModel",
    "InfeasibleStateError",
    "InvalidParameter",
    "MinTimePlan",
    "ModelError",
    "ScenarioError",
    "TmcError",
]
__version__ = "0.1.0"
