"""Scenarios as TOML files -> frozen dataclasses, with errors that name the offending key."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from .control import CONTROLLERS, option_kinds
from .errors import ScenarioError
from .resources import bundled_scenarios, models_dir


@dataclass(frozen=True)
class AxisSpec:
    """One axis of a scenario: the MJCF slide joint, the initial state and the set-point steps.

    Attributes:
        joint: slide joint name in the MJCF.
        initial: (position [m], velocity [m/s]).
        reference: ((time [s], set-point [m]), ...), strictly increasing times, the first at 0.
        v_max: the axis's velocity cap [m/s] (the drive's speed limit; key ``v_max``), inf when unlimited.
        u_rate: the input's rate bound R [units of u per s] (key ``u_rate``: the drive's force slew rate); None: the
            input steps freely.
    """

    joint: str
    initial: tuple[float, float]
    reference: tuple[tuple[float, float], ...]
    v_max: float = math.inf
    u_rate: float | None = None


@dataclass(frozen=True)
class Disturbance:
    """Additive input disturbance on one axis: ``amplitude`` [units of u] during ``start <= t < stop`` [s]."""

    axis: str
    start: float
    stop: float
    amplitude: float


@dataclass(frozen=True)
class PathSpec:
    """A path move (``[path]``): the axes follow the exact polyline plan through ``waypoints`` from ``start``.

    Attributes:
        waypoints: points [m], one coordinate per axis in the order of the ``[axes]`` tables; at least two.
        start: time of the move's start [s], on a tick.
        mode: ``"line"`` (straight segments, at rest at each corner).
    """

    waypoints: tuple[tuple[float, ...], ...]
    start: float = 0.0
    mode: str = "line"


@dataclass(frozen=True)
class Scenario:
    """A simulation to run. ``mismatch_a``/``mismatch_b`` scale a and b inside the controllers only.

    ``keyframe`` names the model keyframe the run starts from and the axes are identified at; None: ``home`` if the
    model has it, else the model's reference configuration ``qpos0``.
    """

    name: str
    model: Path
    duration: float
    control_period: float
    controller: str
    axes: dict[str, AxisSpec]
    disturbances: tuple[Disturbance, ...] = ()
    mismatch_a: float = 1.0
    mismatch_b: float = 1.0
    synchronized: bool = False
    options: dict = field(default_factory=dict)
    source: str = "<dict>"
    keyframe: str | None = None
    path: PathSpec | None = None

    def with_controller(self, name: str) -> Scenario:
        if name not in CONTROLLERS:
            raise ScenarioError(f"unknown controller {name!r}; controllers: {', '.join(CONTROLLERS)}")
        rated = [n for n, a in self.axes.items() if a.u_rate is not None]
        if rated and name != "exact":
            raise ScenarioError(f"controller {name!r}: axes.{rated[0]}.u_rate is planned by the exact law only; "
                                "expected 'exact' (or no u_rate)")
        if self.path is not None and name != "exact":
            raise ScenarioError(f"controller {name!r}: a [path] scenario is driven by the path law, which plans on "
                                "the exact tick maps; expected 'exact' (or a scenario without [path])")
        return replace(self, controller=name)


#: Memory a run may hold [bytes]. A run stores every tick: the 3-axis gantry's RunResult holds 504 B per tick and
#: its run peaks at BYTES_PER_TICK (measured with tracemalloc over 12 000 ticks), so the limit is what fits the budget.
MEMORY_BUDGET = 4e9
BYTES_PER_TICK = 640
MAX_TICKS = int(MEMORY_BUDGET // BYTES_PER_TICK)  # 6 250 000 ticks: 104 min at 1 ms
#: Largest scale factor of a or b inside the controllers: beyond a factor of ten a model is not "mismatched" but
#: another plant, and the controllers' arcs over a move overflow (|a| x 1e308 is inf).
MAX_MISMATCH = 10.0
#: Bounds of integer options [-], by option key: a lookup table of 2**16 points per branch is built in ~0.1 s and
#: holds ~2 MB; 1e8 takes 106 s, 1e12 does not fit in memory.
OPTION_INTEGER_RANGES = {"lut_size": (2, 2**16)}
#: A time is on a control tick if it is within this many periods of one (the run's own tick rounding).
TICK_TOLERANCE = 1e-9

_TOP_KEYS = {"name", "model", "keyframe", "duration", "control_period", "controller", "axes", "disturbances",
             "mismatch", "synchronized", "options", "path"}
_PATH_KEYS = {"waypoints", "start", "mode"}
PATH_MODES = ("line",)
_AXIS_KEYS = {"joint", "initial", "reference", "v_max", "u_rate"}
_DIST_KEYS = {"axis", "start", "stop", "amplitude"}
_MISMATCH_KEYS = {"a", "b"}
# Option key -> kind ("number" > 0, "pair", "bool"), as the controllers declare them (AxisController.options).
_OPTION_KEYS = option_kinds()


class TomlReader:
    """Checks of parsed TOML values; a failure is a one-line :class:`ScenarioError` naming ``source`` and the key
    (the sweep SPEC reader extends it)."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, msg: str):
        raise ScenarioError(f"{self.source}: {key}: {msg}")

    def keys(self, table, allowed, where):
        if not isinstance(table, dict):
            self.fail(where, f"expected a table, got {table!r}")
        for k in table:
            if k not in allowed:
                name = f"{where}.{k}" if where else k
                self.fail(name, f"unknown key; allowed: {', '.join(sorted(allowed))}")

    def number(self, value, key, *, positive=False, nonneg=False):
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"expected a number, got {value!r}")
        x = float(value)
        if not math.isfinite(x):
            self.fail(key, f"expected a finite number, got {x!r}")
        if positive and x <= 0:
            self.fail(key, f"expected a number > 0, got {x!r}")
        if nonneg and x < 0:
            self.fail(key, f"expected a number >= 0, got {x!r}")
        return x

    def string(self, value, key):
        if not isinstance(value, str):
            self.fail(key, f"expected a string, got {value!r}")
        return value

    def within(self, value, key, lo, hi, unit=""):
        """``value`` if ``lo <= value <= hi``, else a one-line error naming ``key`` and the range."""
        if not lo <= value <= hi:
            self.fail(key, f"expected a number in [{lo!r}, {hi!r}]{unit}, got {value!r}")
        return value

    def on_tick(self, t, period, key):
        """``t`` [s] if it falls on a control tick (a multiple of ``period``), else a one-line error naming the
        nearest ticks: the run acts only at ticks, so an event between two would be moved or dropped silently."""
        x = t / period
        if abs(x - round(x)) > TICK_TOLERANCE:
            lo, hi = math.floor(x) * period, math.ceil(x) * period
            self.fail(key, f"{t!r} s is not on a control tick (control_period = {period!r} s); nearest ticks: "
                           f"{lo:.12g} s and {hi:.12g} s")
        return t

    def pair(self, value, key, what="[position, velocity]"):
        if not isinstance(value, list) or len(value) != 2:
            self.fail(key, f"expected {what} (two numbers), got {value!r}")
        return (self.number(value[0], f"{key}[0]"), self.number(value[1], f"{key}[1]"))


def from_dict(data: dict, base_dir: Path | str = ".", source: str = "<dict>", name: str | None = None, *,
              strict_duration: bool = False) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML; relative model paths are relative to ``base_dir``.

    Reference steps and disturbance edges must fall on control ticks (the run acts only at ticks, so an event
    between two would be moved, or dropped if two share a tick): a one-line error names the key, the value and the
    nearest ticks. ``strict_duration``: refuse a ``duration`` that is not a whole number of control periods, as for
    scenario files and sweep specs (1.0 s at 0.3 s would run 0.9 s); False leaves the rounding to the nearest tick to
    the run, for a length a program computed (``move``: T_sync plus a margin).
    """
    rd = TomlReader(source)
    rd.keys(data, _TOP_KEYS, "")
    for required in ("model", "duration", "axes"):
        if required not in data:
            rd.fail(required, "missing (required)")
    model = model_path(rd.string(data["model"], "model"), base_dir, rd)
    keyframe = data.get("keyframe")
    if keyframe is not None and not rd.string(keyframe, "keyframe"):
        rd.fail("keyframe", "expected a keyframe name, got an empty string")
    duration, period = _timing(rd, data, strict_duration)
    controller = rd.string(data.get("controller", "exact"), "controller")
    if controller not in CONTROLLERS:
        rd.fail("controller", f"unknown controller {controller!r}; controllers: {', '.join(CONTROLLERS)}")
    synchronized = data.get("synchronized", False)
    if not isinstance(synchronized, bool):
        rd.fail("synchronized", f"expected true or false, got {synchronized!r}")
    axes_t = data["axes"]
    axes = _axes(rd, data, duration, period)
    dists = _disturbances(rd, data, axes, period)
    ma, mb = _mismatch(rd, data)
    options = _options(rd, data)
    _check_rates(rd, data, controller, axes, dists, (ma, mb))
    path = _path_spec(rd, data, axes_t, axes, period, duration) if "path" in data else None
    if path is not None and controller != "exact":  # it would be ignored: the path law drives every axis
        rd.fail("controller", f"a [path] scenario is driven by the path law; expected 'exact' or no controller, "
                              f"got {controller!r}")
    if path is not None:  # the axes start at the first waypoint; each axis's move ends at the last one
        axes = {n: AxisSpec(a.joint, (path.waypoints[0][i], 0.0), ((0.0, path.waypoints[-1][i]),), a.v_max)
                for i, (n, a) in enumerate(axes.items())}
    scen_name = name or rd.string(data.get("name", "scenario"), "name")
    return Scenario(scen_name, model.resolve(), duration, period, controller, axes, tuple(dists), ma, mb,
                    synchronized, options, source, keyframe, path)


def _timing(rd: TomlReader, data: dict, strict_duration: bool) -> tuple[float, float]:
    """``duration`` and ``control_period`` [s], within the tick limit."""
    duration = rd.number(data["duration"], "duration", positive=True)
    period = rd.number(data.get("control_period", 0.001), "control_period", positive=True)
    if period > duration:
        rd.fail("control_period", f"{period!r} s is longer than duration = {duration!r} s")
    if duration / period > MAX_TICKS:
        rd.fail("duration", f"{duration!r} s at control_period = {period!r} s is {duration / period:.3g} ticks; "
                            f"at most {MAX_TICKS} (every tick is stored, ~{BYTES_PER_TICK} B per tick for the "
                            f"3-axis gantry: {MEMORY_BUDGET / 1e9:g} GB)")
    if strict_duration:
        rd.on_tick(duration, period, "duration")
    return duration, period


def _axes(rd: TomlReader, data: dict, duration: float, period: float) -> dict[str, AxisSpec]:
    """The ``[axes.NAME]`` tables."""
    axes_t = data["axes"]
    rd.keys(axes_t, set(axes_t) if isinstance(axes_t, dict) else set(), "axes")
    if not axes_t:
        rd.fail("axes", "expected at least one axis table, e.g. [axes.x]")
    axes = {}
    for ax_name, spec in axes_t.items():
        where = f"axes.{ax_name}"
        rd.keys(spec, _AXIS_KEYS, where)
        joint = rd.string(spec.get("joint", ax_name), f"{where}.joint")
        initial = rd.pair(spec.get("initial", [0.0, 0.0]), f"{where}.initial")
        ref = spec.get("reference")
        if "path" in data and isinstance(data["path"], dict):
            if ref is not None:  # it would run instead of the path, or beside it: neither is what [path] says
                rd.fail(f"{where}.reference", "a [path] scenario moves every axis along the path to its last "
                                              "waypoint; remove reference (or [path] to run the set-points)")
            ref = [[0.0, 0.0]]  # a path scenario: the per-axis target is the last waypoint (set by the caller)
        if ref is None:
            rd.fail(f"{where}.reference", "missing (required): a list of [time s, set-point m] steps")
        if not isinstance(ref, list) or not ref:
            rd.fail(f"{where}.reference", f"expected a non-empty list of [time, set-point] pairs, got {ref!r}")
        steps = tuple(rd.pair(step, f"{where}.reference[{i}]", "[time, set-point]") for i, step in enumerate(ref))
        times = [t for t, _ in steps]
        if times[0] != 0.0:
            rd.fail(f"{where}.reference[0]", f"the first step must be at time 0, got {times[0]!r}")
        if any(t1 <= t0 for t0, t1 in zip(times, times[1:], strict=False)):
            rd.fail(f"{where}.reference", f"step times must increase strictly, got {times}")
        if times[-1] >= duration:
            rd.fail(f"{where}.reference", f"step at t = {times[-1]!r} s is not before duration = {duration!r} s")
        for i, t in enumerate(times):
            rd.on_tick(t, period, f"{where}.reference[{i}][0]")
        v_max = rd.number(spec["v_max"], f"{where}.v_max", positive=True) if "v_max" in spec else math.inf
        u_rate = rd.number(spec["u_rate"], f"{where}.u_rate", positive=True) if "u_rate" in spec else None
        axes[ax_name] = AxisSpec(joint, initial, steps, v_max, u_rate)
    return axes


def _check_rates(rd: TomlReader, data: dict, controller: str, axes: dict, dists: list, mismatch) -> None:
    """What the rate-limited law does not plan, refused: the path law and synchronized moves (no rate limit in
    them), a velocity cap, another controller, and a plant unlike the law's map (model error, a load), which it would
    meet without the exact law's load estimate and refit. Dry friction is refused with the model (sim.prepare)."""
    rated = [n for n, a in axes.items() if a.u_rate is not None]
    if not rated:
        return
    key = f"axes.{rated[0]}.u_rate"
    if "path" in data:
        rd.fail(key, "a [path] scenario's law has no rate limit; remove u_rate (or [path])")
    if data.get("synchronized", False):
        rd.fail(key, "synchronized moves with a rate limit are not planned; remove u_rate (or synchronized)")
    if controller != "exact":
        rd.fail(key, f"planned by the exact law only; expected controller 'exact', got {controller!r}")
    for n in rated:
        if math.isfinite(axes[n].v_max):
            rd.fail(f"axes.{n}.u_rate", "a rate limit with a velocity cap (v_max) is not planned on ticks yet; "
                                        "remove one of them")
        if any(d.axis == n for d in dists):
            rd.fail(f"axes.{n}.u_rate", "the rate-limited law estimates no load; remove the [[disturbances]] on "
                                        f"axis {n!r} (or u_rate)")
    if tuple(mismatch) != (1.0, 1.0):
        rd.fail(key, "the rate-limited law plans on the identified map without a refit; remove [mismatch] "
                     "(or u_rate)")


def _disturbances(rd: TomlReader, data: dict, axes: dict, period: float) -> list[Disturbance]:
    """The ``[[disturbances]]`` pulses, their edges on ticks."""
    dists = []
    raw = data.get("disturbances", [])
    if not isinstance(raw, list):
        rd.fail("disturbances", f"expected an array of tables [[disturbances]], got {raw!r}")
    for i, d in enumerate(raw):
        where = f"disturbances[{i}]"
        rd.keys(d, _DIST_KEYS, where)
        for k in _DIST_KEYS:
            if k not in d:
                rd.fail(f"{where}.{k}", "missing (required)")
        axis = rd.string(d["axis"], f"{where}.axis")
        if axis not in axes:
            rd.fail(f"{where}.axis", f"unknown axis {axis!r}; axes: {', '.join(axes)}")
        start = rd.on_tick(rd.number(d["start"], f"{where}.start", nonneg=True), period, f"{where}.start")
        stop = rd.number(d["stop"], f"{where}.stop")
        if stop <= start:
            rd.fail(f"{where}.stop", f"expected stop > start = {start!r}, got {stop!r}")
        rd.on_tick(stop, period, f"{where}.stop")
        dists.append(Disturbance(axis, start, stop, rd.number(d["amplitude"], f"{where}.amplitude")))
    return dists


def _mismatch(rd: TomlReader, data: dict) -> tuple[float, float]:
    """``[mismatch]``: the scales of a and b inside the controllers."""
    mism = data.get("mismatch", {})
    rd.keys(mism, _MISMATCH_KEYS, "mismatch")
    ma = rd.within(rd.number(mism.get("a", 1.0), "mismatch.a"), "mismatch.a", -MAX_MISMATCH, MAX_MISMATCH)
    mb = rd.number(mism.get("b", 1.0), "mismatch.b", positive=True)  # a sign flip is a wiring error, not a model
    rd.within(mb, "mismatch.b", 1.0 / MAX_MISMATCH, MAX_MISMATCH)
    return ma, mb


def _options(rd: TomlReader, data: dict) -> dict:
    """``[options]``: the controllers' declared options, each checked by its kind."""
    opts_t = data.get("options", {})
    rd.keys(opts_t, set(_OPTION_KEYS), "options")
    options = {}
    for k, v in opts_t.items():
        kind = _OPTION_KEYS[k]
        if kind == "number":
            options[k] = rd.number(v, f"options.{k}", positive=True)
            if k in OPTION_INTEGER_RANGES:
                lo, hi = OPTION_INTEGER_RANGES[k]
                if options[k] != int(options[k]) or not lo <= options[k] <= hi:
                    rd.fail(f"options.{k}", f"expected an integer in [{lo}, {hi}], got {v!r}")
        elif kind == "pair":
            options[k] = rd.pair(v, f"options.{k}", "[k1, k2]")
        elif not isinstance(v, bool):
            rd.fail(f"options.{k}", f"expected true or false, got {v!r}")
        else:
            options[k] = v
    return options


def _path_spec(rd: TomlReader, data: dict, axes_t: dict, axes: dict, period: float, duration: float) -> PathSpec:
    """The ``[path]`` table: waypoints (one coordinate per axis), a start on a tick, the mode."""
    t = data["path"]
    if not isinstance(t, dict):
        rd.fail("path", f"expected a table [path], got {t!r}")
    rd.keys(t, _PATH_KEYS, "path")
    raw = t.get("waypoints")
    if not isinstance(raw, list) or len(raw) < 2:
        rd.fail("path.waypoints", f"expected at least two points [[x, y, z], ...], got {raw!r}")
    pts = []
    for i, p in enumerate(raw):
        if not isinstance(p, list) or len(p) != len(axes):
            rd.fail(f"path.waypoints[{i}]", f"expected {len(axes)} coordinates (one per axis: {', '.join(axes)}), "
                                            f"got {p!r}")
        pts.append(tuple(rd.number(x, f"path.waypoints[{i}]") for x in p))
        if i and pts[i] == pts[i - 1]:
            rd.fail(f"path.waypoints[{i}]", f"repeats the previous point {pts[i]!r}")
    start = rd.on_tick(rd.number(t.get("start", 0.0), "path.start", nonneg=True), period, "path.start")
    if start >= duration:
        rd.fail("path.start", f"{start!r} s is not before duration = {duration!r} s")
    mode = rd.string(t.get("mode", "line"), "path.mode")
    if mode not in PATH_MODES:
        rd.fail("path.mode", f"unknown mode {mode!r}; modes: {', '.join(PATH_MODES)}")
    if data.get("synchronized", False):
        rd.fail("synchronized", "a path scenario moves the axes together already; remove synchronized = true")
    for i, (n, spec) in enumerate(axes.items()):
        if "initial" in axes_t[n] and spec.initial != (pts[0][i], 0.0):
            rd.fail(f"axes.{n}.initial", f"a path starts at rest at waypoints[0]: expected [{pts[0][i]!r}, 0.0], "
                                         f"got {list(spec.initial)!r}")
    return PathSpec(tuple(pts), start, mode)


def bundled_models() -> dict[str, Path]:
    """Bundled model name (file stem) -> path."""
    return {p.stem: p for p in sorted(models_dir().glob("*.xml"))}


def model_path(value: str, base_dir: Path | str, rd: TomlReader) -> Path:
    """The MJCF file a scenario's ``model`` names: a path relative to ``base_dir`` if that file exists, else a
    bundled model by name (``cartesian3`` or ``cartesian3.xml``), so a copied bundled scenario runs anywhere."""
    path = Path(base_dir) / value
    if path.is_file():
        return path
    bundled = bundled_models()
    stem = value.removesuffix(".xml")
    if stem in bundled and Path(value).name == value:  # a bare name, not a path that happens to end in one
        return bundled[stem]
    rd.fail("model", f"file not found: {path}; bundled models: {', '.join(bundled)}")


def read_toml(path: Path, what: str = "scenario") -> dict:
    """Parse a TOML file (stdlib tomllib); unreadable, non-UTF-8 or malformed files are one-line errors."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"cannot read {what} {str(path)!r}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a UTF-8 text file (byte {exc.start}): TOML files are UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: malformed TOML: {exc}") from None


def load(path: Path | str) -> Scenario:
    """Read a scenario TOML file; every error is a one-line :class:`ScenarioError`."""
    path = Path(path)
    data = read_toml(path)
    name = data.get("name", path.stem)
    return from_dict(data, path.parent, source=str(path), name=name if isinstance(name, str) else None,
                     strict_duration=True)


def resolve(path_or_name: str | None) -> Path:
    """A scenario path, or the bundled scenario of that name (default: ``gantry``)."""
    if path_or_name is None:
        path_or_name = "gantry"
    bundled = bundled_scenarios()
    if path_or_name in bundled:
        return bundled[path_or_name]
    p = Path(path_or_name)
    if p.suffix == ".toml" or p.exists():
        return p
    raise ScenarioError(f"no scenario file or bundled scenario {path_or_name!r}; bundled: {', '.join(bundled)}")
