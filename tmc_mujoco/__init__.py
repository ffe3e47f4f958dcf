"""Exact minimum-time control of Cartesian (gantry) robots, simulated in MuJoCo and recorded to Rerun.

The public API. Planning (``AxisModel``, ``MinTimePlan``, ``plan_synchronized``, ``SyncPlan``, ``plan_line``,
``LinePlan``, ``plan_path``, ``PathPlan``) needs numpy only;
``run`` imports MuJoCo and ``write_rrd`` imports Rerun when first used, so ``import tmc_mujoco`` stays light.

A run, end to end::

    import tmc_mujoco as tmc

    scenario = tmc.load_scenario("gantry")          # a bundled name or a TOML path
    result = tmc.run(scenario)                      # MuJoCo, headless
    metrics = tmc.run_metrics(result)               # arrival, error, switches per axis and move
    tmc.write_rrd(result, "out/gantry.rrd", metrics=metrics)
"""

from importlib.metadata import PackageNotFoundError, version

from .core.axis import AxisModel, MinTimePlan
from .core.line import LineArc, LinePlan, plan_line
from .core.path import PathPlan, plan_path
from .core.sync import SyncPlan, plan_synchronized
from .errors import (
    InfeasibleStateError,
    InvalidParameter,
    MissingExtraError,
    ModelError,
    RunFailed,
    ScenarioError,
    SyncError,
    TmcError,
)
from .metrics import run_metrics
from .result import RunResult
from .scenario import Scenario

try:
    __version__ = version("tmc_mujoco")
except PackageNotFoundError:  # imported from a source tree that was never installed
    __version__ = "0+unknown"


def load_scenario(path_or_name: str | None = None) -> Scenario:
    """A scenario from a TOML file, or a bundled one by name (``gantry``, ``paper``, ``sync_demo``; default
    ``gantry``)."""
    from . import scenario

    return scenario.load(scenario.resolve(path_or_name))


def __getattr__(name: str):
    # run and write_rrd pull in MuJoCo and Rerun: imported on first use only.
    if name == "run":
        from .sim.path_run import run  # the ordinary run, or a path run for a scenario with [path]

        return run
    if name == "write_rrd":
        from .viz.recording import write_rrd

        return write_rrd
    raise AttributeError(f"module 'tmc_mujoco' has no attribute {name!r}")


__all__ = [
    "AxisModel",
    "InfeasibleStateError",
    "InvalidParameter",
    "LineArc",
    "LinePlan",
    "MinTimePlan",
    "MissingExtraError",
    "ModelError",
    "PathPlan",
    "RunFailed",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SyncError",
    "SyncPlan",
    "TmcError",
    "__version__",
    "load_scenario",
    "plan_line",
    "plan_path",
    "plan_synchronized",
    "run",
    "run_metrics",
    "write_rrd",
]
