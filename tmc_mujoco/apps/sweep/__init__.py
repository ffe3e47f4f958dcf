"""Monte-Carlo sweeps: many perturbed MuJoCo runs on a local process pool or a Dask cluster.

Each case is one :func:`tmc_mujoco.sim.run.run` of a scenario derived from a base scenario: random initial state and
target per swept axis (one reference step at t = 0), a random controller-model mismatch and one random rectangular
input disturbance per disturbed axis. Cases are independent tasks on a ``concurrent.futures``-style executor: a
``ProcessPoolExecutor`` (forkserver, the package preloaded) by default, ``distributed.Client(ADDRESS).get_executor()``
with a ``scheduler`` address.

Reproducible and order-independent: case ``k`` draws its numbers from
``numpy.random.default_rng(case_seed)`` with ``case_seed = SeedSequence([seed, k]).generate_state(1, uint64)[0] >> 1``
(63 bits), always in the same order, so a case's result depends only on ``(SPEC, k)``: the same with 1 worker,
N workers or a Dask cluster, and :func:`replay_case` ``(spec, k)`` re-runs it alone.

SPEC schema (TOML; every value marked RANGE is a number, or ``[lo, hi]`` drawn uniformly, ``lo <= hi``)::

    base = "gantry"         # bundled scenario name or scenario TOML path (relative to this file); required
    n_cases = 200           # number of cases, in [1, MAX_CASES = 10**6]; required
    seed = 20240611         # integer >= 0; required
    controller = "exact"    # optional; default: the base scenario's controller
    duration = 3.0          # [s] simulated per case; optional, default: the base scenario's duration (bounded as in
                            #   a scenario: at most scenario.MAX_TICKS control periods)
    tol_pos = 1e-6          # [m] arrival tolerance on the position error; optional
    tol_vel = 1e-6          # [m/s] arrival tolerance on the velocity; optional
    case_timeout = 600.0    # [s] wall time after which a case that has not returned is a "timeout" row; optional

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
    duration = [0.01, 0.1]  # RANGE [s] (>= the control period); required in the table

A pulse acts on the control ticks inside its drawn [start, stop): the scenario of a case starts it at the first
tick at or after ``start`` and ends it at the first tick at or after ``stop`` (a scenario's events fall on ticks);
the rows and ``--case`` show the drawn values. Durations are at least one control period, so no pulse vanishes.

Axes of the base scenario without an ``[axes.NAME]`` table hold their base initial position (target = that
position, at rest), so an unswept vertical axis does not fall.

Draw order per case (part of the reproducibility contract): for each swept axis in SPEC order position, velocity,
target; then mismatch a, b; then for each disturbed axis in SPEC order amplitude, start, duration.

Rows (one per case and swept axis; one row with ``axis`` empty when the case failed before producing metrics):
``case, case_seed, axis, move, status, error, x0, v0, target, mismatch_a, mismatch_b, dist_amplitude, dist_start,
dist_stop, T_star, arrival, arrival_minus_T_star, settling, final_pos_error, final_vel_error, switches,
switches_after, peak_control``. ``status`` is ``ok`` (arrived), ``not_arrived``, ``infeasible`` (no T* from the
initial state), ``error`` (an exception in the case, message in ``error``) or ``crashed`` (the worker process died
or the executor lost the task) or ``timeout`` (no result within ``case_timeout``: a stopped or hung worker,
killed with the rest of an own pool, whose other cases run again). Written to CSV or Parquet (by the file's
suffix), atomically, sorted by case.

Before any case runs, the SPEC is validated and case 0's scenario is built (:func:`tmc_mujoco.scenario.from_dict`):
a mistake that would make every case fail (a duration beyond the scenario limits, say) is a one-line error.

Processes: the forkserver and every worker of a local pool get a parent-death signal (:mod:`.lifeline`, Linux),
so killing the sweep, even with SIGKILL, ends them; on an error or a signal the pool's workers are killed rather
than waited for. A worker that dies while the pool starts costs one fresh pool; a second is a one-line error.

Threads: :func:`tmc_mujoco.sim.run.run` installs MuJoCo's process-global control callback, so two runs must not overlap
in one process. Cases in one process are serialized by a lock; run Dask workers with one thread each
(``dask worker ADDRESS --nthreads 1 --nworkers N``) to use N cores.

Modules: :mod:`.spec` (the parsed SPEC), :mod:`.parse` (reading it), :mod:`.draw` (a case's seed, draws and
scenario), :mod:`.case` (running one case), :mod:`.scheduler` (the crash-isolating scheduler), :mod:`.output`
(writing the rows), :mod:`.report` (the printed summary).
"""

from __future__ import annotations

from .case import (
                   COLUMNS,
                   CRASH_ENV,
                   FAILED,
                   SIM_MODE,
                   STOP_ENV,
                   case_text,
                   check_case,
                   empty_row,
                   replay_case,
                   run_case,
                   run_cases,
)
from .draw import case_parameters, case_scenario, case_seed
from .output import PARQUET_NEEDS, output_format, require_parquet, sweep_to_file, write_rows, write_rows_to
from .parse import MAX_CASES, SpecReader, bundled_sweeps, load_spec, resolve_spec, spec_from_dict
from .report import summary_text, worst_row
from .scheduler import (
                   PRELOAD,
                   WARMUP_CRASH_ENV,
                   SweepResult,
                   check_scheduler,
                   check_workers,
                   cpu_limit,
                   kill_pool,
                   process_pool,
                   require_dask,
                   run_sweep,
                   scaling,
                   warm_up,
)
from .spec import CASE_TIMEOUT, AxisRanges, SweepSpec, spec_inputs

__all__ = [
    "CASE_TIMEOUT", "COLUMNS", "CRASH_ENV", "FAILED", "MAX_CASES", "PARQUET_NEEDS", "PRELOAD", "SIM_MODE", "STOP_ENV",
    "WARMUP_CRASH_ENV", "AxisRanges", "SpecReader", "SweepResult", "SweepSpec", "bundled_sweeps", "case_parameters",
    "case_scenario", "case_seed", "case_text", "check_case", "check_scheduler", "check_workers", "cpu_limit",
    "empty_row", "kill_pool", "load_spec", "output_format", "process_pool", "replay_case", "require_dask",
    "require_parquet", "resolve_spec", "run_case", "run_cases", "run_sweep", "scaling", "spec_from_dict", "spec_inputs",
    "summary_text", "sweep_to_file", "warm_up", "worst_row", "write_rows", "write_rows_to",
]
