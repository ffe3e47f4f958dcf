"""Reading and validating a sweep SPEC (TOML): every mistake is a one-line :class:`ScenarioError` naming the key."""

from __future__ import annotations

import math
from pathlib import Path

from ...errors import TmcError
from ...scenario import TomlReader
from .draw import case_scenario
from .spec import CASE_TIMEOUT, AxisRanges, SweepSpec

#: Most cases a SPEC may ask for: every row is held in memory until the results are written (about 1.3 kB a row,
#: measured; one row per case and swept axis, so 10**6 three-axis cases hold about 4 GB).
MAX_CASES = 10**6

_TOP_KEYS = {"base", "n_cases", "seed", "controller", "duration", "tol_pos", "tol_vel", "case_timeout", "axes",
             "mismatch", "disturbance"}
_AXIS_KEYS = {"position", "velocity", "target"}
_MISMATCH_KEYS = {"a", "b"}
_DIST_KEYS = {"axes", "amplitude", "start", "duration"}


class SpecReader(TomlReader):
    """The scenario reader (``fail``, ``keys``, ``number``) plus bounded integers and ``[lo, hi]`` ranges."""

    def integer(self, value, key, minimum, maximum=None):
        """``value`` if it is an integer in [minimum, maximum], else a one-line error naming ``key``."""
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected an integer, got {value!r}")
        if value < minimum:
            self.fail(key, f"expected an integer >= {minimum}, got {value!r}")
        if maximum is not None and value > maximum:
            self.fail(key, f"expected an integer <= {maximum}, got {value!r}")
        return value

    def range(self, value, key, *, positive=False, nonneg=False):
        """``(lo, hi)`` from a number (``lo == hi``) or ``[lo, hi]`` with ``lo <= hi``."""
        if isinstance(value, list):
            if len(value) != 2:
                self.fail(key, f"expected a number or [lo, hi], got {value!r}")
            lo = self.number(value[0], f"{key}[0]", positive=positive, nonneg=nonneg)
            hi = self.number(value[1], f"{key}[1]", positive=positive, nonneg=nonneg)
            if hi < lo:
                self.fail(key, f"expected lo <= hi, got [{lo!r}, {hi!r}]")
            return (lo, hi)
        x = self.number(value, key, positive=positive, nonneg=nonneg)
        return (x, x)


def _plain(value):
    """Options of a Scenario back to TOML-like values (tuples -> lists) for :func:`scenario.from_dict`."""
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def bundled_sweeps() -> dict[str, Path]:
    """Bundled SPEC name (file stem) -> path (the ``sweeps/`` folder)."""
    from ...resources import sweeps_dir

    d = sweeps_dir()
    return {p.stem: p for p in sorted(d.glob("*.toml"))} if d.is_dir() else {}


def resolve_spec(path_or_name: str) -> Path:
    """The SPEC file: a bundled SPEC's path if ``path_or_name`` names one and is no existing file, else the path."""
    bundled = bundled_sweeps()
    if path_or_name in bundled and not Path(path_or_name).exists():
        return bundled[path_or_name]
    return Path(path_or_name)


def load_spec(path: Path | str) -> SweepSpec:
    """Read and validate a SPEC file; every error is a one-line :class:`ScenarioError` naming the key."""
    from ...scenario import read_toml

    path = Path(path)
    return spec_from_dict(read_toml(path, "sweep spec"), path.parent, source=str(path), name=path.stem)


def spec_from_dict(data: dict, base_dir: Path | str = ".", source: str = "<dict>", name: str = "sweep") -> SweepSpec:
    """Build a :class:`SweepSpec` from parsed TOML (see the :mod:`tmc_mujoco.apps.sweep` docstring for the schema).

    Args:
        data: the parsed SPEC.
        base_dir: folder a relative ``base`` path is relative to.
        source: what errors name (the SPEC's path).
        name: the sweep's name.
    """
    from ...control import CONTROLLERS

    rd = SpecReader(source)
    rd.keys(data, _TOP_KEYS, "")
    for required in ("base", "n_cases", "seed", "axes"):
        if required not in data:
            rd.fail(required, "missing (required)")
    base_path, base, ids = _base(rd, data["base"], base_dir)
    n_cases = rd.integer(data["n_cases"], "n_cases", 1, MAX_CASES)
    seed = rd.integer(data["seed"], "seed", 0)
    controller = data.get("controller", base.controller)
    if not isinstance(controller, str) or controller not in CONTROLLERS:
        rd.fail("controller", f"unknown controller {controller!r}; controllers: {', '.join(CONTROLLERS)}")
    duration = rd.number(data.get("duration", base.duration), "duration", positive=True)
    tol_pos = rd.number(data.get("tol_pos", 1e-6), "tol_pos", positive=True)
    tol_vel = rd.number(data.get("tol_vel", 1e-6), "tol_vel", positive=True)
    case_timeout = rd.number(data.get("case_timeout", CASE_TIMEOUT), "case_timeout", positive=True)
    axes = _axes(rd, data["axes"], base, ids)
    ma, mb = _mismatch(rd, data.get("mismatch", {}))
    d_axes, d_amp, d_start, d_dur = _disturbance(rd, data.get("disturbance"), tuple(a.name for a in axes),
                                                 base.control_period)
    base_data = {
        "model": str(base.model),
        "control_period": base.control_period,
        "joints": {n: s.joint for n, s in base.axes.items()},
        "initial": {n: list(s.initial) for n, s in base.axes.items()},
        # the drive's limits of each axis, as the base scenario gives them (a case is the same machine)
        "limits": {n: ({"v_max": s.v_max} if math.isfinite(s.v_max) else {})
                   | ({"u_rate": s.u_rate} if s.u_rate is not None else {}) for n, s in base.axes.items()},
        "options": {k: _plain(v) for k, v in base.options.items()},
    }
    spec = SweepSpec(source, name, str(base_path), n_cases, seed, controller, duration, tol_pos, tol_vel,
                     tuple(axes), ma, mb, d_axes, d_amp, d_start, d_dur, base_data, case_timeout)
    # Every case is built by scenario.from_dict: what it refuses for case 0 (e.g. a duration of more ticks than a
    # scenario may have) it would refuse for every case, so it is an error in the SPEC, named by its key.
    case_scenario(spec, 0, source=source)
    return spec


def _base(rd: SpecReader, base_name, base_dir):
    """``(path, Scenario, joint ids)`` of the base scenario: a file relative to ``base_dir``, or a bundled name."""
    from ... import scenario as scen
    from ...sim.run import prepare

    if not isinstance(base_name, str):
        rd.fail("base", f"expected a scenario name or path, got {base_name!r}")
    bundled = scen.bundled_scenarios()
    base_path = Path(base_dir) / base_name
    if not base_path.is_file():
        if base_name not in bundled:
            rd.fail("base", f"no scenario file {str(base_path)!r} and no bundled scenario {base_name!r}; "
                            f"bundled: {', '.join(bundled)}")
        base_path = bundled[base_name]
    try:
        base = scen.load(base_path)
        _, ids = prepare(base)
    except TmcError as exc:
        rd.fail("base", str(exc))
    return base_path, base, ids


def _axes(rd: SpecReader, axes_t, base, ids) -> list[AxisRanges]:
    """The ``[axes.NAME]`` tables: axes of the base scenario, ranges inside their joints' ranges."""
    if not isinstance(axes_t, dict) or not axes_t:
        rd.fail("axes", f"expected at least one axis table, e.g. [axes.{next(iter(base.axes))}]")
    axes = []
    for ax_name, t in axes_t.items():
        where = f"axes.{ax_name}"
        if ax_name not in base.axes:
            rd.fail(where, f"unknown axis {ax_name!r}; axes of {base.name!r}: {', '.join(base.axes)}")
        rd.keys(t, _AXIS_KEYS, where)
        for required in ("position", "target"):
            if required not in t:
                rd.fail(f"{where}.{required}", "missing (required)")
        pos = rd.range(t["position"], f"{where}.position")
        vel = rd.range(t.get("velocity", 0.0), f"{where}.velocity")
        tgt = rd.range(t["target"], f"{where}.target")
        for key, r in (("position", pos), ("target", tgt)):
            why = ids[ax_name].outside_range(*r)
            if why:
                rd.fail(f"{where}.{key}", f"range [{r[0]!r}, {r[1]!r}] m is {why}")
        axes.append(AxisRanges(ax_name, pos, vel, tgt))
    return axes


def _mismatch(rd: SpecReader, mism) -> tuple[tuple[float, float], tuple[float, float]]:
    """The ``[mismatch]`` ranges of a and b (default 1; the b range must not contain 0)."""
    rd.keys(mism, _MISMATCH_KEYS, "mismatch")
    from ...scenario import MAX_MISMATCH

    ma = rd.range(mism.get("a", 1.0), "mismatch.a")
    mb = rd.range(mism.get("b", 1.0), "mismatch.b")
    if mb[0] <= 0.0 <= mb[1]:
        rd.fail("mismatch.b", f"the range [{mb[0]!r}, {mb[1]!r}] must not contain 0 (b scale factor)")
    # Every draw becomes a scenario's mismatch: its limits hold for the whole range, not only for case 0's draw.
    for i, x in enumerate(ma):
        rd.within(x, f"mismatch.a[{i}]", -MAX_MISMATCH, MAX_MISMATCH)
    for i, x in enumerate(mb):
        rd.within(x, f"mismatch.b[{i}]", 1.0 / MAX_MISMATCH, MAX_MISMATCH)
    return ma, mb


def _disturbance(rd: SpecReader, dist, swept: tuple[str, ...], period: float):
    """``(axes, amplitude, start, duration)`` of the ``[disturbance]`` table (no table: no axes); a pulse shorter
    than the control ``period`` [s] may fall between two ticks and vanish, so durations are at least one period."""
    if dist is None:
        return (), (0.0, 0.0), (0.0, 0.0), (1.0, 1.0)
    rd.keys(dist, _DIST_KEYS, "disturbance")
    for required in ("amplitude", "start", "duration"):
        if required not in dist:
            rd.fail(f"disturbance.{required}", "missing (required)")
    d_axes = dist.get("axes", list(swept))
    if not isinstance(d_axes, list) or not all(isinstance(a, str) for a in d_axes):
        rd.fail("disturbance.axes", f"expected a list of axis names, got {d_axes!r}")
    for a in d_axes:
        if a not in swept:
            rd.fail("disturbance.axes", f"unknown or unswept axis {a!r}; swept axes: {', '.join(swept)}")
    duration = rd.range(dist["duration"], "disturbance.duration", positive=True)
    if duration[0] < period:
        rd.fail("disturbance.duration", f"expected at least the control period {period!r} s (a shorter pulse may "
                                        f"fall between two ticks and vanish), got {duration[0]!r} s")
    return (tuple(d_axes), rd.range(dist["amplitude"], "disturbance.amplitude"),
            rd.range(dist["start"], "disturbance.start", nonneg=True), duration)
