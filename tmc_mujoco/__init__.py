"""Exact minimum-time control of Cartesian (gantry) robots, simulated in MuJoCo and recorded to Rerun.

The public API. Planning (``AxisModel``, ``MinTimePlan``, ``plan_synchronized``, ``SyncPlan``, ``plan_line``,
``LinePlan``, ``plan_path``, ``PathPlan``) and the per-tick controllers (``make_controller``) need numpy only;
``run`` and ``identify_axes`` import MuJoCo and ``write_rrd`` imports Rerun when first used, so ``import tmc_mujoco``
stays light.

A run, end to end::

    import tmc_mujoco as tmc

    scenario = tmc.load_scenario("gantry")          # a bundled name or a TOML path
    result = tmc.run(scenario)                      # MuJoCo, headless
    metrics = tmc.run_metrics(result)               # arrival, error, switches per axis and move
    tmc.write_rrd(result, "out/gantry.rrd", metrics=metrics)
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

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

if TYPE_CHECKING:
    from .scenario import Scenario

# Imported on first use (and __version__, whose importlib.metadata takes ~30 ms): numpy takes ~0.3 s to load, and
# the command line must already be handling Ctrl-C by then (its main() does; a KeyboardInterrupt during this
# package's import would end in a traceback). run and write_rrd pull in MuJoCo and Rerun.
_LAZY = {
    "AxisModel": "core.axis", "MinTimePlan": "core.axis",
    "LineArc": "core.line", "LinePlan": "core.line", "plan_line": "core.line",
    "PathPlan": "core.path", "plan_path": "core.path",
    "SyncPlan": "core.sync", "plan_synchronized": "core.sync",
    "CONTROLLERS": "control", "make_controller": "control",
    "identify_axes": "sim.identify",
    "run_metrics": "metrics", "RunResult": "result", "Scenario": "scenario",
    "run": "sim.run",
    "write_rrd": "viz.recording",
}


def load_scenario(path_or_name: str | None = None) -> Scenario:
    """A scenario from a TOML file, or a bundled one by name (``gantry``, ``paper``, ``sync_demo``; default
    ``gantry``)."""
    from . import scenario

    return scenario.load(scenario.resolve(path_or_name))


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version  # ~30 ms: on first use too

    try:
        return version("tmc_mujoco")
    except PackageNotFoundError:  # imported from a source tree that was never installed
        return "0+unknown"


def __getattr__(name: str):
    if name == "__version__":
        globals()[name] = _version()
        return globals()[name]
    if name in _LAZY:
        value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'tmc_mujoco' has no attribute {name!r}")


__all__ = [
    "AxisModel",
    "CONTROLLERS",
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
    "identify_axes",
    "load_scenario",
    "make_controller",
    "plan_line",
    "plan_path",
    "plan_synchronized",
    "run",
    "run_metrics",
    "write_rrd",
]
