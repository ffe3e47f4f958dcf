"""The crash-isolating scheduler: cases as tasks on a process pool or a Dask cluster, a lost task a ``crashed`` row.

:func:`~tmc_mujoco.sim.run.run` installs MuJoCo's process-global control callback, so two runs must not overlap in one
process: cases in one process are serialized by a lock; run Dask workers with one thread each
(``dask worker ADDRESS --nthreads 1 --nworkers N``) to use N cores.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import math
import os
import signal
import time
from collections import deque
from dataclasses import dataclass

from ...errors import InvalidParameter, TmcError
from ...progress import bar as progress_bar
from .case import CRASH_ENV, STOP_ENV, empty_row, run_cases
from .draw import case_seed
from .lifeline import worker_init
from .spec import SweepSpec

#: Modules the forkserver imports once, so that every worker forks with them (and mujoco) loaded: the lifeline
#: (which makes the forkserver die with the sweep), the task function's module, the simulator and the metrics.
PRELOAD = ["tmc_mujoco.apps.sweep.lifeline", "tmc_mujoco.apps.sweep.case", "tmc_mujoco.sim.run", "tmc_mujoco.metrics"]

#: Environment variable that makes a worker SIGKILL itself during the pool's warm-up (tests the warm-up guard):
#: ``once:PATH`` the first worker that creates PATH, ``always`` every worker.
WARMUP_CRASH_ENV = "TMC_SWEEP_CRASH_WARMUP"


def _noop(hook: str | None = None) -> int:
    if hook == "always" or (hook and hook.startswith("once:") and _first(hook[5:])):
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.05)  # long enough that the pool starts every worker
    return os.getpid()


def _first(path: str) -> bool:
    """True in the one process that creates ``path``."""
    try:
        os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def cpu_limit() -> int:
    """The CPUs this process may run on: the default and the bound of a local pool's size."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A process pool whose workers fork from a server that has this package (and mujoco) imported already; the
    server and the workers die with this process (:mod:`.lifeline`)."""
    import multiprocessing as mp

    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(PRELOAD)
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_init,
                                  initargs=(os.getpid(),))


def kill_pool(executor: cf.ProcessPoolExecutor) -> None:
    """SIGKILL every worker of a process pool (a stopped or hung one too: no task can be waited for), then shut the
    pool down without waiting."""
    for proc in list((getattr(executor, "_processes", None) or {}).values()):
        with contextlib.suppress(Exception):  # already gone
            proc.kill()
    executor.shutdown(wait=False, cancel_futures=True)


def warm_up(executor, workers: int, hook: str | None = None) -> None:
    """Start the workers of a process pool (so timings measure the cases, not process start-up)."""
    list(executor.map(_noop, [hook] * (2 * workers)))


def _warm_pool(executor, workers: int):
    """The pool, warmed up; a worker that dies while starting costs one fresh pool, a second death is a TmcError."""
    from concurrent.futures.process import BrokenProcessPool

    hook = os.environ.get(WARMUP_CRASH_ENV)
    for attempt in (1, 2):
        try:
            warm_up(executor, workers, hook)
            return executor
        except BrokenProcessPool:
            kill_pool(executor)
            if attempt == 2:
                raise TmcError(f"the sweep's worker processes died while starting, in two pools of {workers}; "
                               f"no case was run") from None
            executor = process_pool(workers)
    raise AssertionError("unreachable")


@dataclass
class SweepResult:
    """The rows of a sweep and how they were obtained.

    Attributes:
        spec: the sweep.
        rows: one row per case and swept axis (one per failed case), sorted by case.
        wall: [s] from the first submission to the last result.
        workers: number of workers (processes, or Dask worker threads).
        executor: what ran the cases (``process pool``, ``dask ADDRESS`` or an executor's type name).
    """

    spec: SweepSpec
    rows: list[dict]
    wall: float
    workers: int
    executor: str

    @property
    def cases_per_s(self) -> float:
        """The spec's cases per second of wall time."""
        return self.spec.n_cases / self.wall if self.wall > 0 else math.inf


def require_dask(name: str = "scheduler") -> None:
    """:class:`TmcError` naming the extra unless dask.distributed imports (``name``: what the message calls the
    scheduler address)."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise TmcError(f"{name} needs dask.distributed: pip install 'tmc_mujoco[sweep]'") from None


def check_scheduler(address: str, name: str = "scheduler") -> str:
    """``address`` if it reads as a Dask scheduler address (``tcp://HOST:PORT``), else :class:`InvalidParameter`
    (``name``: what the message calls it). Only the form is checked here; connecting may still fail."""
    require_dask(name)
    from distributed.comm.addressing import get_address_host_port

    if not isinstance(address, str) or not address.startswith("inproc://"):
        try:
            get_address_host_port(address)
        except (ValueError, TypeError) as exc:
            raise InvalidParameter(f"{name} must be a Dask scheduler address such as tcp://HOST:8786, got "
                                   f"{address!r} ({exc})") from None
    return address


def check_workers(workers: int | None, oversubscribe: bool = False, name: str = "workers",
                  override: str = "oversubscribe=True") -> int | None:
    """``workers`` if it is None or in [1, :func:`cpu_limit`] (any count >= 1 with ``oversubscribe``), else
    :class:`InvalidParameter` naming ``name`` and the ``override``. Cases are CPU-bound: more workers than CPUs only
    share them, and each holds a whole run in memory."""
    if workers is not None and workers < 1:
        raise InvalidParameter(f"{name} must be >= 1, got {workers}")
    limit = cpu_limit()
    if workers is not None and workers > limit and not oversubscribe:
        raise InvalidParameter(f"{name} must be <= {limit} (the CPUs this process may use), got {workers}; "
                               f"{override} allows more")
    return workers


def _open_executor(workers: int | None, scheduler: str | None, executor, oversubscribe: bool):
    """``(executor, workers, own pool?, kind, Dask client or None)`` for :func:`run_sweep`'s arguments."""
    if workers is not None and workers < 1:
        raise InvalidParameter(f"workers must be >= 1, got {workers}")
    if executor is not None:
        return executor, workers or 1, False, type(executor).__name__, None
    if scheduler is not None:
        check_scheduler(scheduler)
        from distributed import Client

        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise TmcError(f"cannot connect to the Dask scheduler {scheduler!r}: {exc}") from None
        return client.get_executor(), max(1, sum(client.nthreads().values())), False, f"dask {scheduler}", client
    n_workers = check_workers(workers, oversubscribe) or cpu_limit()
    return process_pool(n_workers), n_workers, True, "process pool", None


def run_sweep(spec: SweepSpec, *, workers: int | None = None, scheduler: str | None = None, executor=None,
              progress: bool = True, cases=None, chunk: int = 1, case_timeout: float | None = None,
              oversubscribe: bool = False) -> SweepResult:
    """Run the cases of ``spec`` (all, or the indices ``cases``) and return their rows sorted by case.

    Args:
        workers: process-pool size, in [1, :func:`cpu_limit`] (default: that limit); ignored with ``scheduler`` or
            ``executor``.
        scheduler: a Dask scheduler address (``tcp://host:8786``); the cases run on that cluster.
        executor: any ``concurrent.futures.Executor`` to use as is (not shut down here).
        progress: show a progress bar on standard error (:func:`tmc_mujoco.progress.bar`: only if it is a
            terminal).
        chunk: cases per task (amortizes per-task overhead on very short cases).
        case_timeout: [s] wall time per case after which it becomes a ``timeout`` row (default: the spec's).
        oversubscribe: allow more workers than CPUs.

    Raises:
        InvalidParameter: ``workers`` out of range, ``case_timeout`` not > 0, a malformed ``scheduler``.
        TmcError: dask.distributed missing, the scheduler cannot be reached, workers die as they start.
    """
    timeout = spec.case_timeout if case_timeout is None else float(case_timeout)
    if not timeout > 0:
        raise InvalidParameter(f"case_timeout must be > 0 s, got {case_timeout!r}")
    cases = list(range(spec.n_cases)) if cases is None else list(cases)
    executor, n_workers, own_pool, kind, client = _open_executor(workers, scheduler, executor, oversubscribe)
    bar = progress_bar(len(cases), spec.name, enabled=progress, unit="case")
    rows: list[dict] = []
    clean = False
    try:
        if own_pool:
            executor = _warm_pool(executor, n_workers)
        t0 = time.perf_counter()
        executor = _schedule(spec, cases, executor, n_workers, own_pool, chunk, rows, bar, timeout)
        wall = time.perf_counter() - t0
        clean = True
    finally:
        bar.close()
        if own_pool and clean:
            executor.shutdown(wait=True, cancel_futures=True)
        elif own_pool:  # an error or a signal: the cases still running are not waited for
            kill_pool(executor)
        if client is not None:
            client.close()
    rows.sort(key=lambda r: (r["case"], "" if r["axis"] is None else spec.axis_names.index(r["axis"])))
    return SweepResult(spec, rows, wall, n_workers, kind)


class _Flight:
    """The tasks in flight and when each was first seen running (its case timeout counts from there)."""

    def __init__(self):
        self.batches: dict = {}  # future -> tuple of case indices
        self.running_since: dict = {}  # future -> time.monotonic() when first seen running

    def submit(self, executor, spec, batch, hooks) -> None:
        self.batches[executor.submit(run_cases, spec, list(batch), *hooks)] = batch

    def overdue(self, timeout: float) -> list:
        """Futures running for longer than ``timeout`` [s] per case of their batch."""
        now = time.monotonic()
        for fut in self.batches:
            if fut not in self.running_since and fut.running():
                self.running_since[fut] = now
        return [f for f, t0 in self.running_since.items()
                if f in self.batches and not f.done() and now - t0 > timeout * len(self.batches[f])]

    def pop(self, fut):
        self.running_since.pop(fut, None)
        return self.batches.pop(fut)


def _schedule(spec, cases, executor, n_workers, own_pool, chunk, rows, bar, timeout):
    """Keep a bounded number of tasks in flight; a lost task becomes a ``crashed`` row, a stuck one a ``timeout`` row.

    A crashed process-pool worker breaks the whole pool: every task in flight fails. Those cases are retried one at
    a time in a fresh pool, so only the case that crashes again is reported, and no other result is lost. A task
    that runs longer than ``timeout`` [s] per case (a stopped or hung worker) is given up: in an own pool every
    worker is killed (which one runs it is not known), the other tasks in flight are submitted again to a fresh
    pool; on another executor the task is cancelled if it can be and its worker is left to that executor.
    """
    from concurrent.futures.process import BrokenProcessPool

    hooks = (os.environ.get(CRASH_ENV), os.environ.get(STOP_ENV))
    pending = deque(tuple(cases[i:i + chunk]) for i in range(0, len(cases), chunk))
    suspects: deque = deque()
    tried: set = set()
    window = max(4 * n_workers, 8)
    fl = _Flight()
    poll = None if math.isinf(timeout) else min(1.0, timeout / 4)
    while pending or suspects or fl.batches:
        if suspects:  # isolation: one suspect at a time, nothing else in flight
            if not fl.batches:
                batch = suspects.popleft()
                tried.add(batch)
                fl.submit(executor, spec, batch, hooks)
        else:
            while pending and len(fl.batches) < window:
                fl.submit(executor, spec, pending.popleft(), hooks)
        done, _ = cf.wait(fl.batches, timeout=poll, return_when=cf.FIRST_COMPLETED)
        broken = False
        for fut in done:
            batch = fl.pop(fut)
            exc = fut.exception()
            if exc is None:
                rows.extend(fut.result())
            elif own_pool and isinstance(exc, BrokenProcessPool) and batch not in tried:
                broken = True
                suspects.extend((k,) for k in batch)
                continue
            else:
                msg = f"worker lost the task: {type(exc).__name__}: {exc}".replace("\n", " ")
                broken = broken or (own_pool and isinstance(exc, BrokenProcessPool))
                rows.extend(empty_row(k, case_seed(spec.seed, k), status="crashed", error=msg) for k in batch)
            if bar is not None:
                bar.update(len(batch))
        stuck = [] if poll is None else fl.overdue(timeout)
        for fut in stuck:
            batch = fl.pop(fut)
            fut.cancel()
            msg = f"no result after {timeout:g} s (case_timeout); the case was given up"
            rows.extend(empty_row(k, case_seed(spec.seed, k), status="timeout", error=msg) for k in batch)
            if bar is not None:
                bar.update(len(batch))
        if own_pool and stuck:
            for fut in list(fl.batches):  # innocent bystanders of the pool killed below: run them again
                pending.appendleft(fl.pop(fut))
            kill_pool(executor)
            executor = process_pool(n_workers)
        elif broken:
            for fut in list(fl.batches):  # every other task of a broken pool is lost too
                batch = fl.pop(fut)
                if batch not in tried:
                    suspects.extend((k,) for k in batch)
            executor.shutdown(wait=False, cancel_futures=True)
            executor = process_pool(n_workers)
    return executor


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
