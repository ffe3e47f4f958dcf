"""A parsed, validated sweep SPEC: plain frozen data, pickled to every task (parsing is in :mod:`.parse`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

#: [s] default longest wall time of one case: ~1000 times a 2.5 s gantry case; a case taking longer is stuck.
CASE_TIMEOUT = 600.0


@dataclass(frozen=True)
class AxisRanges:
    """The ranges one swept axis draws from, each ``(lo, hi)`` with ``lo <= hi``.

    Attributes:
        name: the axis of the base scenario.
        position: initial position [m].
        velocity: initial velocity [m/s].
        target: set-point [m].
    """

    name: str
    position: tuple[float, float]
    velocity: tuple[float, float]
    target: tuple[float, float]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, validated SPEC (the schema is in the :mod:`tmc_mujoco.apps.sweep` docstring).

    Attributes:
        source: where the SPEC came from (errors name it).
        name: the sweep's name (the SPEC file's stem).
        base: path of the base scenario.
        n_cases: number of cases.
        seed: the sweep's seed; case ``k`` draws from :func:`~.draw.case_seed` ``(seed, k)``.
        controller: the controller of every case.
        duration: simulated time per case [s].
        tol_pos: arrival tolerance on the position error [m].
        tol_vel: arrival tolerance on the velocity [m/s].
        axes: the swept axes, in SPEC order.
        mismatch_a: range of the controller's scale factor on a.
        mismatch_b: range of the controller's scale factor on b (never containing 0).
        dist_axes: the disturbed axes, in SPEC order (empty: no disturbance).
        dist_amplitude: range of the pulse amplitude [units of u].
        dist_start: range of the pulse start [s] from the start of the case.
        dist_duration: range of the pulse duration [s].
        base_data: the base scenario's fields needed to build a case (model path, period, joints, holds, options).
        case_timeout: [s] wall time after which a case that has not returned becomes a ``timeout`` row.
    """

    source: str
    name: str
    base: str
    n_cases: int
    seed: int
    controller: str
    duration: float
    tol_pos: float
    tol_vel: float
    axes: tuple[AxisRanges, ...]
    mismatch_a: tuple[float, float]
    mismatch_b: tuple[float, float]
    dist_axes: tuple[str, ...]
    dist_amplitude: tuple[float, float]
    dist_start: tuple[float, float]
    dist_duration: tuple[float, float]
    base_data: dict
    case_timeout: float = CASE_TIMEOUT

    @property
    def axis_names(self) -> tuple[str, ...]:
        """The swept axes' names, in SPEC order."""
        return tuple(a.name for a in self.axes)


def spec_inputs(spec: SweepSpec) -> dict[str, str]:
    """The files a sweep reads, for :func:`~tmc_mujoco.atomic.check_outputs`: the SPEC, its base scenario and the
    base scenario's model (those that are files: a SPEC built from a dict has no file)."""
    files = {"sweep spec": spec.source, "base scenario": spec.base, "model": spec.base_data.get("model")}
    return {label: path for label, path in files.items() if path is not None and Path(path).is_file()}
