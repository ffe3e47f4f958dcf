"""Monte-Carlo sweeps: many perturbed MuJoCo runs on a local process pool or a Dask cluster.

``tmc-mujoco sweep SPEC.toml [--workers N] [--scheduler ADDRESS] [--out PATH] [--case K [--rrd PATH]]``

Each case is one :func:`tmc_mujoco.sim.run` of a scenario derived from a base scenario: random initial state and
target per swept axis (one reference step at t = 0), a random controller-model mismatch and one random rectangular
input disturbance per disturbed axis. Cases are independent tasks on a ``concurrent.futures``-style executor: a
``ProcessPoolExecutor`` (forkserver, the package preloaded) by default, ``distributed.Client(ADDRESS).get_executor()``
with ``--scheduler``.

Reproducible and order-independent: case ``k`` draws its numbers from
``numpy.random.default_rng(case_seed)`` with ``case_seed = SeedSequence([seed, k]).generate_state(1, uint64)[0] >> 1``
(63 bits), always in the same order, so a case's result depends only on ``(SPEC, k)``: the same with 1 worker,
N workers or a Dask cluster, and ``--case k`` re-runs it alone.

SPEC schema (TOML; every value marked RANGE is a number, or ``[lo, hi]`` drawn uniformly, ``lo <= hi``)::

    base = "gantry"         # bundled scenario name or scenario TOML path (relative to this file); required
    n_cases = 200           # number of cases, in [1, MAX_CASES = 10**6]; required
    seed = 20240611         # integer >= 0; required
    controller = "exact"    # optional; default: the base scenario's controller
    duration = 3.0          # [s] simulated per case; optional, default: the base scenario's duration (bounded as in
                            #   a scenario: at most scenario.MAX_TICKS control periods)
    tol_pos = 1e-6          # [m] arrival tolerance on the position error; optional
    tol_vel = 1e-6          # [m/s] arrival tolerance on the velocity; optional

    [axes.x]                # one table per swept axis (an axis of the base scenario); at least one
    position = [-0.4, 0.4]  # RANGE, initial position [m] (checked against the joint range)
    velocity = [-0.2, 0.2]  # RANGE, initial velocity [m/s] (default 0); cases outside the feasible band of an
                            #   unstable axis fail with an error row
    target = [-0.4, 0.4]    # RANGE, set-point [m] (checked against the joint range)

    [mismatch]              # optional: scale factors of a and b inside the controllers (the plant is exact)
    a = [0.9, 1.1]          # RANGE, default 1
    b = [0.95, 1.05]        # RANGE, default 1

    [disturbance]           # optional: one rectangular input pulse per disturbed axis and case
    axes = ["x", "z"]       # default: every swept axis
    amplitude = [-5.0, 5.0] # RANGE [units of u, e.g. N]; required in the table
    start = [0.1, 1.0]      # RANGE [s] from the start of the case; required in the table
    duration = [0.01, 0.1]  # RANGE [s] (> 0); required in the table

Axes of the base scenario without an ``[axes.NAME]`` table hold their base initial position (target = that
position, at rest), so an unswept vertical axis does not fall.

Draw order per case (part of the reproducibility contract): for each swept axis in SPEC order position, velocity,
target; then mismatch a, b; then for each disturbed axis in SPEC order amplitude, start, duration.

Rows (one per case and swept axis; one row with ``axis`` empty when the case failed before producing metrics):
``case, case_seed, axis, move, status, error, x0, v0, target, mismatch_a, mismatch_b, dist_amplitude, dist_start,
dist_stop, T_star, arrival, arrival_minus_T_star, settling, final_pos_error, final_vel_error, switches,
switches_after, peak_control``. ``status`` is ``ok`` (arrived), ``not_arrived``, ``infeasible`` (no T* from the
initial state), ``error`` (an exception in the case, message in ``error``) or ``crashed`` (the worker process died
or the executor lost the task). Written to CSV or Parquet (by the suffix of ``--out``), atomically, sorted by case.

Before any case runs, the SPEC is validated and case 0's scenario is built (:func:`tmc_mujoco.scenario.from_dict`):
a mistake that would make every case fail (a duration beyond the scenario limits, say) is a one-line error.

Exit codes of ``tmc-mujoco sweep``: 0 when the results are written and at least one case has an ``ok`` row (a mix of
ok and failed cases is a result, listed in the summary); 1 when the results are written but no case has an ``ok``
row (every case failed: the summary is printed, then a one-line error); 2 for bad input (SPEC, options, an output
path that cannot be written), with a one-line error and nothing written. ``--out`` must end in ``.csv`` or
``.parquet``; the output file is created (as a temporary file beside it) before the first case runs.

Threads: :func:`tmc_mujoco.sim.run` installs MuJoCo's process-global control callback, so two runs must not overlap
in one process. Cases in one process are serialized by a lock; run Dask workers with one thread each
(``dask worker ADDRESS --nthreads 1 --nworkers N``) to use N cores.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import TmcError
from ..scenario import _Reader as _ScenarioReader

#: Most cases a SPEC may ask for: every row is held in memory until the results are written (about 1.3 kB a row,
#: measured; one row per case and swept axis, so 10**6 three-axis cases hold about 4 GB).
MAX_CASES = 10**6

#: Environment variable naming a case index whose worker process exits abruptly (tests the crash guard).
CRASH_ENV = "TMC_SWEEP_CRASH_CASE"

COLUMNS = ("case", "case_seed", "axis", "move", "status", "error", "x0", "v0", "target", "mismatch_a", "mismatch_b",
           "dist_amplitude", "dist_start", "dist_stop", "T_star", "arrival", "arrival_minus_T_star", "settling",
           "final_pos_error", "final_vel_error", "switches", "switches_after", "peak_control")
FAILED = ("not_arrived", "infeasible", "error", "crashed")

_TOP_KEYS = {"base", "n_cases", "seed", "controller", "duration", "tol_pos", "tol_vel", "axes", "mismatch",
             "disturbance"}
_AXIS_KEYS = {"position", "velocity", "target"}
_MISMATCH_KEYS = {"a", "b"}
_DIST_KEYS = {"axes", "amplitude", "start", "duration"}

_RUN_LOCK = threading.Lock()
# Cases run in the batched mode: the same result as the callback run, bitwise (tested in test_sim); faster where
# the plant follows the controllers' models, about as fast where it does not.
SIM_MODE = "batched"


# --- the SPEC ------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AxisRanges:
    name: str
    position: tuple[float, float]
    velocity: tuple[float, float]
    target: tuple[float, float]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, validated SPEC (plain data: it is pickled to every task)."""

    source: str
    name: str
    base: str  # path of the base scenario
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
    base_data: dict  # the base scenario's fields needed to build a case (model path, period, joints, holds)

    @property
    def axis_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)


class _Reader(_ScenarioReader):
    """The scenario reader (``fail``, ``keys``, ``number``) plus bounded integers and ``[lo, hi]`` ranges."""

    def integer(self, value, key, minimum, maximum=None):
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected an integer, got {value!r}")
        if value < minimum:
            self.fail(key, f"expected an integer >= {minimum}, got {value!r}")
        if maximum is not None and value > maximum:
            self.fail(key, f"expected an integer <= {maximum}, got {value!r}")
        return value

    def range(self, value, key, *, positive=False, nonneg=False):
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
    from ..resources import sweeps_dir

    d = sweeps_dir()
    return {p.stem: p for p in sorted(d.glob("*.toml"))} if d.is_dir() else {}


def resolve_spec(path_or_name: str) -> Path:
    bundled = bundled_sweeps()
    if path_or_name in bundled and not Path(path_or_name).exists():
        return bundled[path_or_name]
    return Path(path_or_name)


def load_spec(path: Path | str) -> SweepSpec:
    """Read and validate a SPEC file; every error is a one-line :class:`ScenarioError` naming the key."""
    from ..scenario import read_toml

    path = Path(path)
    return spec_from_dict(read_toml(path, "sweep spec"), path.parent, source=str(path), name=path.stem)


def spec_from_dict(data: dict, base_dir: Path | str = ".", source: str = "<dict>", name: str = "sweep") -> SweepSpec:
    """Build a :class:`SweepSpec` from parsed TOML (see the module docstring for the schema)."""
    from .. import scenario as scen
    from ..control import CONTROLLERS
    from ..sim.run import prepare

    rd = _Reader(source)
    rd.keys(data, _TOP_KEYS, "")
    for required in ("base", "n_cases", "seed", "axes"):
        if required not in data:
            rd.fail(required, "missing (required)")
    base_name = data["base"]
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
    n_cases = rd.integer(data["n_cases"], "n_cases", 1, MAX_CASES)
    seed = rd.integer(data["seed"], "seed", 0)
    controller = data.get("controller", base.controller)
    if not isinstance(controller, str) or controller not in CONTROLLERS:
        rd.fail("controller", f"unknown controller {controller!r}; controllers: {', '.join(CONTROLLERS)}")
    duration = rd.number(data.get("duration", base.duration), "duration", positive=True)
    tol_pos = rd.number(data.get("tol_pos", 1e-6), "tol_pos", positive=True)
    tol_vel = rd.number(data.get("tol_vel", 1e-6), "tol_vel", positive=True)

    axes_t = data["axes"]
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
        jr = ids[ax_name].joint_range
        if jr is not None:
            for key, r in (("position", pos), ("target", tgt)):
                if r[0] < jr[0] or r[1] > jr[1]:
                    rd.fail(f"{where}.{key}", f"range [{r[0]!r}, {r[1]!r}] m is outside joint "
                                              f"{ids[ax_name].joint!r} range [{jr[0]!r}, {jr[1]!r}] m")
        axes.append(AxisRanges(ax_name, pos, vel, tgt))

    mism = data.get("mismatch", {})
    rd.keys(mism, _MISMATCH_KEYS, "mismatch")
    ma = rd.range(mism.get("a", 1.0), "mismatch.a")
    mb = rd.range(mism.get("b", 1.0), "mismatch.b")
    if mb[0] <= 0.0 <= mb[1]:
        rd.fail("mismatch.b", f"the range [{mb[0]!r}, {mb[1]!r}] must not contain 0 (b scale factor)")

    dist = data.get("disturbance")
    swept = tuple(a.name for a in axes)
    if dist is None:
        d_axes, d_amp, d_start, d_dur = (), (0.0, 0.0), (0.0, 0.0), (1.0, 1.0)
    else:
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
        d_axes = tuple(d_axes)
        d_amp = rd.range(dist["amplitude"], "disturbance.amplitude")
        d_start = rd.range(dist["start"], "disturbance.start", nonneg=True)
        d_dur = rd.range(dist["duration"], "disturbance.duration", positive=True)

    base_data = {
        "model": str(base.model),
        "control_period": base.control_period,
        "joints": {n: s.joint for n, s in base.axes.items()},
        "initial": {n: list(s.initial) for n, s in base.axes.items()},
        "options": {k: _plain(v) for k, v in base.options.items()},
    }
    spec = SweepSpec(source, name, str(base_path), n_cases, seed, controller, duration, tol_pos, tol_vel,
                     tuple(axes), ma, mb, d_axes, d_amp, d_start, d_dur, base_data)
    # Every case is built by scenario.from_dict: what it refuses for case 0 (e.g. a duration of more ticks than a
    # scenario may have) it would refuse for every case, so it is an error in the SPEC, named by its key.
    case_scenario(spec, 0, source=source)
    return spec


# --- one case -------------------------------------------------------------------------------------------------------
def case_seed(seed: int, case: int) -> int:
    """The 63-bit seed of case ``case``: a function of ``(seed, case)`` only."""
    return int(np.random.SeedSequence([seed, case]).generate_state(1, np.uint64)[0] >> np.uint64(1))


def case_parameters(spec: SweepSpec, case: int) -> dict:
    """The random draws of one case (see the draw order in the module docstring)."""
    rng = np.random.default_rng(case_seed(spec.seed, case))

    def draw(r):
        return float(rng.uniform(r[0], r[1]))

    axes = {}
    for ax in spec.axes:
        axes[ax.name] = {"x0": draw(ax.position), "v0": draw(ax.velocity), "target": draw(ax.target)}
    ma, mb = draw(spec.mismatch_a), draw(spec.mismatch_b)
    dists = {}
    for name in spec.dist_axes:
        amp, start, dur = draw(spec.dist_amplitude), draw(spec.dist_start), draw(spec.dist_duration)
        dists[name] = {"amplitude": amp, "start": start, "stop": start + dur}
    return {"axes": axes, "mismatch_a": ma, "mismatch_b": mb, "disturbances": dists}


def case_scenario(spec: SweepSpec, case: int, source: str | None = None):
    """``(Scenario, parameters)`` of one case, built by :func:`tmc_mujoco.scenario.from_dict` (errors name
    ``source``, by default the SPEC's source and the case)."""
    from ..scenario import from_dict

    p = case_parameters(spec, case)
    bd = spec.base_data
    axes = {}
    for name, joint in bd["joints"].items():
        if name in p["axes"]:
            q = p["axes"][name]
            axes[name] = {"joint": joint, "initial": [q["x0"], q["v0"]], "reference": [[0.0, q["target"]]]}
        else:  # unswept: hold the base initial position
            x0 = bd["initial"][name][0]
            axes[name] = {"joint": joint, "initial": [x0, 0.0], "reference": [[0.0, x0]]}
    data = {
        "name": f"{spec.name}-case{case}",
        "model": bd["model"],
        "duration": spec.duration,
        "control_period": bd["control_period"],
        "controller": spec.controller,
        "axes": axes,
        "disturbances": [{"axis": n, **d} for n, d in p["disturbances"].items() if d["amplitude"] != 0.0],
        "mismatch": {"a": p["mismatch_a"], "b": p["mismatch_b"]},
        "options": bd["options"],
    }
    source = f"{spec.source}#case{case}" if source is None else source
    return from_dict(data, "/", source=source, name=data["name"]), p


def _row(case: int, seed: int, **kw) -> dict:
    row = dict.fromkeys(COLUMNS)
    row.update(case=case, case_seed=seed, **kw)
    return row


def run_case(spec: SweepSpec, case: int, crash: str | None = None) -> list[dict]:
    """Run case ``case``: its rows. Never raises: an exception becomes one ``error`` row with the case's seed.

    ``crash``: the value of :data:`CRASH_ENV` in the submitting process; if it names this case, the process exits
    abruptly (as on a segfault or an OOM kill), to test the executor's crash guard.
    """
    seed = case_seed(spec.seed, case)
    if crash is not None and crash == str(case):
        os._exit(17)
    try:
        from ..metrics import run_metrics
        from ..sim.run import run

        scenario, p = case_scenario(spec, case)
        with _RUN_LOCK:  # kept for a callback-mode run, whose MuJoCo control callback is process-global
            result = run(scenario, mode=SIM_MODE)
        metrics = run_metrics(result, tol_pos=spec.tol_pos, tol_vel=spec.tol_vel)
        rows = []
        for name, q in p["axes"].items():
            mm = metrics[name][0]
            d = p["disturbances"].get(name, {})
            t_star, arrival = mm.analytic_time, mm.arrival_time
            if t_star is None:
                status = "infeasible"
            elif arrival is None:
                status = "not_arrived"
            else:
                status = "ok"
            rows.append(_row(
                case, seed, axis=name, move=mm.index, status=status, error="",
                x0=q["x0"], v0=q["v0"], target=q["target"], mismatch_a=p["mismatch_a"], mismatch_b=p["mismatch_b"],
                dist_amplitude=d.get("amplitude", 0.0), dist_start=d.get("start"), dist_stop=d.get("stop"),
                T_star=t_star, arrival=arrival,
                arrival_minus_T_star=None if t_star is None or arrival is None else arrival - t_star,
                settling=mm.settling_time, final_pos_error=mm.final_error[0], final_vel_error=mm.final_error[1],
                switches=mm.switches, switches_after=mm.switches_after, peak_control=mm.peak_control,
            ))
        return rows
    except Exception as exc:  # noqa: BLE001 - every failure is reported as data, with its seed
        return [_row(case, seed, status="error", error=f"{type(exc).__name__}: {exc}")]


def _run_cases(spec: SweepSpec, cases, crash=None) -> list[dict]:
    out = []
    for k in cases:
        out.extend(run_case(spec, k, crash))
    return out


def _noop(_=None) -> int:
    time.sleep(0.05)  # long enough that the pool starts every worker
    return os.getpid()


# --- executors ------------------------------------------------------------------------------------------------------
def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A process pool whose workers fork from a server that has this package (and mujoco) imported already."""
    import multiprocessing as mp

    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["tmc_mujoco.sweep", "tmc_mujoco.sim", "tmc_mujoco.metrics"])
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)


def warm_up(executor, workers: int) -> None:
    """Start the workers of a process pool (so timings measure the cases, not process start-up)."""
    list(executor.map(_noop, range(2 * workers)))


@dataclass
class SweepResult:
    spec: SweepSpec
    rows: list[dict]
    wall: float  # [s] from the first submission to the last result
    workers: int
    executor: str

    @property
    def cases_per_s(self) -> float:
        return self.spec.n_cases / self.wall if self.wall > 0 else math.inf


def run_sweep(spec: SweepSpec, *, workers: int | None = None, scheduler: str | None = None, executor=None,
              progress: bool = True, cases=None, chunk: int = 1) -> SweepResult:
    """Run the cases of ``spec`` (all, or the indices ``cases``) and return their rows sorted by case.

    Args:
        workers: process-pool size (default: the CPU count); ignored with ``scheduler`` or ``executor``.
        scheduler: a Dask scheduler address (``tcp://host:8786``); the cases run on that cluster.
        executor: any ``concurrent.futures.Executor`` to use as is (not shut down here).
        progress: show a tqdm progress bar on stderr (if tqdm is installed).
        chunk: cases per task (amortizes per-task overhead on very short cases).
    """
    cases = list(range(spec.n_cases)) if cases is None else list(cases)
    client = None
    own_pool = False
    if executor is not None:
        kind, n_workers = type(executor).__name__, workers or 1
    elif scheduler is not None:
        try:
            from distributed import Client
        except ImportError:
            raise TmcError("--scheduler needs dask.distributed: pip install 'tmc_mujoco[sweep]'") from None
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise TmcError(f"cannot connect to the Dask scheduler {scheduler!r}: {exc}") from None
        executor = client.get_executor()
        n_workers = max(1, sum(client.nthreads().values()))
        kind = f"dask {scheduler}"
    else:
        n_workers = workers or os.cpu_count() or 1
        executor, own_pool, kind = process_pool(n_workers), True, "process pool"
    bar = None
    if progress:
        try:
            from tqdm import tqdm

            bar = tqdm(total=len(cases), unit="case", desc=spec.name, leave=False)
        except ImportError:  # pragma: no cover - tqdm is in the sweep extra
            bar = None
    rows: list[dict] = []
    try:
        if own_pool:
            warm_up(executor, n_workers)
        t0 = time.perf_counter()
        executor = _schedule(spec, cases, executor, n_workers, own_pool, chunk, rows, bar)
        wall = time.perf_counter() - t0
    finally:
        if bar is not None:
            bar.close()
        if own_pool:
            executor.shutdown(wait=True, cancel_futures=True)
        if client is not None:
            client.close()
    rows.sort(key=lambda r: (r["case"], "" if r["axis"] is None else spec.axis_names.index(r["axis"])))
    return SweepResult(spec, rows, wall, n_workers, kind)


def _schedule(spec, cases, executor, n_workers, own_pool, chunk, rows, bar):
    """Keep a bounded number of tasks in flight; a lost task becomes a ``crashed`` row with its seeds.

    A crashed process-pool worker breaks the whole pool: every task in flight fails. Those cases are retried one at
    a time in a fresh pool, so only the case that crashes again is reported, and no other result is lost.
    """
    from concurrent.futures.process import BrokenProcessPool

    crash = os.environ.get(CRASH_ENV)
    pending = deque(cases[i:i + chunk] for i in range(0, len(cases), chunk))
    suspects: deque = deque()
    tried: set = set()
    window = max(4 * n_workers, 8)
    inflight: dict = {}
    while pending or suspects or inflight:
        if suspects:  # isolation: one suspect at a time, nothing else in flight
            if not inflight:
                batch = suspects.popleft()
                tried.add(batch)
                inflight[executor.submit(_run_cases, spec, list(batch), crash)] = batch
        else:
            while pending and len(inflight) < window:
                batch = tuple(pending.popleft())
                inflight[executor.submit(_run_cases, spec, list(batch), crash)] = batch
        done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
        broken = False
        for fut in done:
            batch = inflight.pop(fut)
            exc = fut.exception()
            if exc is None:
                rows.extend(fut.result())
            elif own_pool and isinstance(exc, BrokenProcessPool) and batch not in tried:
                broken = True
                if len(batch) > 1:
                    suspects.extend((k,) for k in batch)
                else:
                    suspects.append(batch)
                continue
            else:
                msg = f"worker lost the task: {type(exc).__name__}: {exc}".replace("\n", " ")
                broken = broken or (own_pool and isinstance(exc, BrokenProcessPool))
                rows.extend(_row(k, case_seed(spec.seed, k), status="crashed", error=msg) for k in batch)
            if bar is not None:
                bar.update(len(batch))
        if broken:
            for fut, batch in list(inflight.items()):  # every other task of a broken pool is lost too
                inflight.pop(fut)
                if batch not in tried:
                    suspects.extend((k,) for k in batch)
            executor.shutdown(wait=False, cancel_futures=True)
            executor = process_pool(n_workers)
    return executor


# --- output and summary ---------------------------------------------------------------------------------------------
_PARQUET_NEEDS = "writing Parquet needs pandas and pyarrow: pip install 'tmc_mujoco[sweep]'"


def output_format(path: Path | str) -> str:
    """``"csv"`` or ``"parquet"`` from the suffix of ``path``; a one-line :class:`TmcError` otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in (".parquet", ".pq"):
        return "parquet"
    raise TmcError(f"--out must end in .csv or .parquet, got {str(path)!r}")


def write_rows(rows: list[dict], path: Path | str, fmt: str | None = None) -> Path:
    """Per-case rows to ``.csv`` or ``.parquet`` (by suffix, or ``fmt``), atomically."""
    from ..atomic import atomic_path

    fmt = fmt or output_format(path)
    with atomic_path(path) as tmp:
        _write_rows_to(rows, tmp, fmt)
    return Path(path)


def _write_rows_to(rows: list[dict], tmp: Path, fmt: str) -> None:
    try:
        import pandas as pd
    except ImportError:
        pd = None
    if pd is not None:
        df = pd.DataFrame(rows, columns=list(COLUMNS))
        if fmt == "csv":
            df.to_csv(tmp, index=False, float_format="%.17g")
        else:
            df.to_parquet(tmp, index=False)
    elif fmt == "csv":
        import csv

        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(COLUMNS))
            w.writeheader()
            w.writerows({k: ("" if v is None else repr(v) if isinstance(v, float) else v)
                         for k, v in r.items()} for r in rows)
    else:
        raise TmcError(_PARQUET_NEEDS)


def _quantiles(x: np.ndarray) -> str:
    q = np.quantile(x, [0.0, 0.5, 0.9, 0.99, 1.0]) * 1e3
    return (f"min {q[0]:+.3f}  p50 {q[1]:+.3f}  p90 {q[2]:+.3f}  p99 {q[3]:+.3f}  max {q[4]:+.3f}  "
            f"mean {x.mean() * 1e3:+.3f}")


def worst_row(rows: list[dict]) -> dict | None:
    """The row with the largest arrival - T* (ties: the lowest case)."""
    ok = [r for r in rows if r["arrival_minus_T_star"] is not None]
    return max(ok, key=lambda r: (r["arrival_minus_T_star"], -r["case"])) if ok else None


def summary_text(res: SweepResult, spec_arg: str, out: Path | None) -> str:
    spec, rows = res.spec, res.rows
    h = spec.base_data["control_period"]
    lines = [f"sweep {spec.name}: {spec.n_cases} cases x {len(spec.axes)} axes ({', '.join(spec.axis_names)}), "
             f"controller {spec.controller}, seed {spec.seed}; {res.executor}, {res.workers} workers, "
             f"{res.wall:.2f} s ({res.cases_per_s:.1f} cases/s)"]
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", *FAILED)}
    lines.append("rows: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    lines.append(f"arrival - T* [ms] (control period {h * 1e3:g} ms):")
    for name in spec.axis_names:
        x = np.array([r["arrival_minus_T_star"] for r in rows if r["axis"] == name
                      and r["arrival_minus_T_star"] is not None])
        lines.append(f"  {name:<4} n={x.size:<6} " + (_quantiles(x) if x.size else "no arrivals"))
    fails = [r for r in rows if r["status"] in FAILED]
    if fails:
        lines.append(f"failures ({len(fails)}):")
        for r in fails[:20]:
            what = r["error"] or (f"T* = {r['T_star']}" if r["status"] == "not_arrived" else "")
            lines.append(f"  case {r['case']} seed {r['case_seed']} axis {r['axis'] or '-'}: {r['status']} {what}")
        if len(fails) > 20:
            lines.append(f"  ... {len(fails) - 20} more in the results file")
    w = worst_row(rows)
    if w is not None:
        lines.append(f"worst case: case {w['case']} (seed {w['case_seed']}) axis {w['axis']}: arrival - T* = "
                     f"{w['arrival_minus_T_star'] * 1e3:+.3f} ms ({w['arrival_minus_T_star'] / h:+.2f} ticks), "
                     f"T* = {w['T_star']:.6f} s, x0 = ({w['x0']:.6g}, {w['v0']:.6g}), target {w['target']:.6g}")
        lines.append(f"reproduce: tmc-mujoco sweep {spec_arg} --case {w['case']} --rrd out/{spec.name}_case"
                     f"{w['case']}.rrd")
    if fails:
        f0 = fails[0]
        lines.append(f"reproduce first failure: tmc-mujoco sweep {spec_arg} --case {f0['case']}")
    if out is not None:
        lines.append(f"results: {out}")
    return "\n".join(lines)


# --- scaling --------------------------------------------------------------------------------------------------------
def scaling(spec: SweepSpec, workers=(1, 2), cases=None, trials: int = 3) -> dict[int, float]:
    """Cases per second of the same cases with each pool size: warm pools, no progress bar, the best of ``trials``
    alternating runs (the best filters out other processes competing for the cores)."""
    cases = list(range(spec.n_cases)) if cases is None else list(cases)
    pools = {n: process_pool(n) for n in workers}
    out = dict.fromkeys(workers, 0.0)
    try:
        for n, pool in pools.items():
            warm_up(pool, n)
        for _ in range(trials):
            for n, pool in pools.items():
                res = run_sweep(spec, executor=pool, workers=n, progress=False, cases=cases)
                out[n] = max(out[n], len(cases) / res.wall)
    finally:
        for pool in pools.values():
            pool.shutdown(wait=True)
    return out


# --- CLI ------------------------------------------------------------------------------------------------------------
def _cmd(args) -> int:
    from ..atomic import atomic_path

    spec_path = resolve_spec(args.spec)
    spec = load_spec(spec_path)
    if args.workers is not None and args.workers < 1:
        raise TmcError(f"--workers must be >= 1, got {args.workers}")
    if args.case is not None:
        return _one_case(spec, args)
    if args.rrd:
        raise TmcError("--rrd writes the recording of one case: give --case K too")
    out = Path(args.out) if args.out else Path("out") / f"{spec.name}_cases.csv"
    fmt = output_format(out)
    if fmt == "parquet":
        try:
            import pandas  # noqa: F401
            import pyarrow  # noqa: F401
        except ImportError:
            raise TmcError(_PARQUET_NEEDS) from None
    with atomic_path(out) as tmp:  # created now: an output that cannot be written fails before the first case
        res = run_sweep(spec, workers=args.workers, scheduler=args.scheduler, progress=not args.no_progress)
        _write_rows_to(res.rows, tmp, fmt)
    print(summary_text(res, args.spec, out))
    if not any(r["status"] == "ok" for r in res.rows):
        statuses = sorted({r["status"] for r in res.rows})
        print(f"tmc-mujoco: error: every one of the {spec.n_cases} cases failed ({', '.join(statuses)}); "
              f"results in {out}", file=sys.stderr)
        return 1
    if args.scaling:
        rate = scaling(spec, cases=range(min(spec.n_cases, 32)))
        print(f"scaling: 1 worker {rate[1]:.2f} cases/s, 2 workers {rate[2]:.2f} cases/s, "
              f"2 vs 1 = {rate[2] / rate[1]:.2f}x")
    return 0


def _one_case(spec: SweepSpec, args) -> int:
    from .pipeline import simulate_and_write

    k = args.case
    if not 0 <= k < spec.n_cases:
        raise TmcError(f"--case must be in [0, {spec.n_cases - 1}], got {k}")
    scenario, p = case_scenario(spec, k)
    print(f"case {k} seed {case_seed(spec.seed, k)}: mismatch a x{p['mismatch_a']:.6g}, "
          f"b x{p['mismatch_b']:.6g}")
    for name, q in p["axes"].items():
        d = p["disturbances"].get(name)
        dist = "" if d is None else (f", disturbance {d['amplitude']:.6g} on [{d['start']:.6g}, "
                                     f"{d['stop']:.6g}) s")
        print(f"  {name}: x0 = ({q['x0']:.9g} m, {q['v0']:.9g} m/s) -> {q['target']:.9g} m{dist}")
    simulate_and_write(scenario, rrd=args.rrd, mode=SIM_MODE,
                       metric_options={"tol_pos": spec.tol_pos, "tol_vel": spec.tol_vel})
    if args.rrd:
        print(f"recording  {args.rrd}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="Monte-Carlo sweep of perturbed runs (process pool or Dask cluster)",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("spec", help="sweep SPEC TOML file (schema: python -m pydoc tmc_mujoco.sweep)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (workers: --nthreads 1)")
    p.add_argument("--out", help="per-case results, .csv or .parquet (default out/SPEC_cases.csv)")
    p.add_argument("--case", type=int, help="re-run only case K in this process and print its table")
    p.add_argument("--rrd", help="with --case: write the case's recording here")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--scaling", action="store_true", help="also measure 2 workers vs 1 on up to 32 cases")
    p.set_defaults(func=_cmd)

