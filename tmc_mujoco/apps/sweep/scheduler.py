"""The crash-isolating scheduler: cases as tasks on a process pool or a Dask cluster, a lost task a ``crashed`` row.

:func:`~tmc_mujoco.sim.run.run` installs MuJoCo's process-global control callback, so two runs must not overlap in one
process: cases in one process are serialized by a lock; run Dask workers with one thread each
(``dask worker ADDRESS --nthreads 1 --nworkers N``) to use N cores.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import time
from collections import deque
from dataclasses import dataclass

from ...errors import InvalidParameter, TmcError
from .case import CRASH_ENV, empty_row, run_cases
from .draw import case_seed
from .spec import SweepSpec

#: Modules the forkserver imports once, so that every worker forks with them (and mujoco) loaded: the task function's
#: module, the simulator and the metrics.
PRELOAD = ["tmc_mujoco.apps.sweep.case", "tmc_mujoco.sim.run", "tmc_mujoco.metrics"]


def _noop(_=None) -> int:
    time.sleep(0.05)  # long enough that the pool starts every worker
    return os.getpid()


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A process pool whose workers fork from a server that has this package (and mujoco) imported already."""
    import multiprocessing as mp

    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(PRELOAD)
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)


def warm_up(executor, workers: int) -> None:
    """Start the workers of a process pool (so timings measure the cases, not process start-up)."""
    list(executor.map(_noop, range(2 * workers)))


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


def _open_executor(workers: int | None, scheduler: str | None, executor):
    """``(executor, workers, own pool?, kind, Dask client or None)`` for :func:`run_sweep`'s arguments."""
    if workers is not None and workers < 1:
        raise InvalidParameter(f"workers must be >= 1, got {workers}")
    if executor is not None:
        return executor, workers or 1, False, type(executor).__name__, None
    if scheduler is not None:
        require_dask()
        from distributed import Client

        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise TmcError(f"cannot connect to the Dask scheduler {scheduler!r}: {exc}") from None
        return client.get_executor(), max(1, sum(client.nthreads().values())), False, f"dask {scheduler}", client
    n_workers = workers or os.cpu_count() or 1
    return process_pool(n_workers), n_workers, True, "process pool", None


def run_sweep(spec: SweepSpec, *, workers: int | None = None, scheduler: str | None = None, executor=None,
              progress: bool = True, cases=None, chunk: int = 1) -> SweepResult:
    """Run the cases of ``spec`` (all, or the indices ``cases``) and return their rows sorted by case.

    Args:
        workers: process-pool size (default: the CPU count); ignored with ``scheduler`` or ``executor``.
        scheduler: a Dask scheduler address (``tcp://host:8786``); the cases run on that cluster.
        executor: any ``concurrent.futures.Executor`` to use as is (not shut down here).
        progress: show a tqdm progress bar on stderr (if tqdm is installed).
        chunk: cases per task (amortizes per-task overhead on very short cases).

    Raises:
        InvalidParameter: ``workers`` < 1.
        TmcError: dask.distributed missing, or the scheduler cannot be reached.
    """
    cases = list(range(spec.n_cases)) if cases is None else list(cases)
    executor, n_workers, own_pool, kind, client = _open_executor(workers, scheduler, executor)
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
                inflight[executor.submit(run_cases, spec, list(batch), crash)] = batch
        else:
            while pending and len(inflight) < window:
                batch = tuple(pending.popleft())
                inflight[executor.submit(run_cases, spec, list(batch), crash)] = batch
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
                rows.extend(empty_row(k, case_seed(spec.seed, k), status="crashed", error=msg) for k in batch)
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
