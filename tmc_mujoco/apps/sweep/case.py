"""Running one case: its rows (a failure is a row, never an exception), and re-running one case alone."""

from __future__ import annotations

import os
import signal
import sys
import threading

from ...errors import InvalidParameter
from .draw import case_parameters, case_scenario, case_seed
from .spec import SweepSpec, spec_inputs

#: Environment variable naming a case index whose worker process exits abruptly (tests the crash guard).
CRASH_ENV = "TMC_SWEEP_CRASH_CASE"
#: Environment variable naming a case index whose worker process stops itself with SIGSTOP (tests the case timeout).
STOP_ENV = "TMC_SWEEP_STOP_CASE"

COLUMNS = ("case", "case_seed", "axis", "move", "status", "error", "x0", "v0", "target", "mismatch_a", "mismatch_b",
           "dist_amplitude", "dist_start", "dist_stop", "T_star", "arrival", "arrival_minus_T_star", "settling",
           "final_pos_error", "final_vel_error", "switches", "switches_after", "peak_control")
FAILED = ("not_arrived", "infeasible", "error", "crashed", "timeout")

_RUN_LOCK = threading.Lock()
# Cases run in the batched mode: the same result as the callback run, bitwise (tested in test_sim); faster where
# the plant follows the controllers' models, about as fast where it does not.
SIM_MODE = "batched"


def empty_row(case: int, seed: int, **kw) -> dict:
    """A row of :data:`COLUMNS`, None except ``case``, ``case_seed`` and ``kw``."""
    row = dict.fromkeys(COLUMNS)
    row.update(case=case, case_seed=seed, **kw)
    return row


def run_case(spec: SweepSpec, case: int, crash: str | None = None, stop: str | None = None) -> list[dict]:
    """Run case ``case``: its rows. Never raises: an exception becomes one ``error`` row with the case's seed.

    ``crash``: the value of :data:`CRASH_ENV` in the submitting process; if it names this case, the process exits
    abruptly (as on a segfault or an OOM kill), to test the executor's crash guard. ``stop``: likewise for
    :data:`STOP_ENV`; the process stops itself (SIGSTOP), to test the case timeout.
    """
    seed = case_seed(spec.seed, case)
    if crash is not None and crash == str(case):
        os._exit(17)
    if stop is not None and stop == str(case):
        os.kill(os.getpid(), signal.SIGSTOP)
    try:
        from ...metrics import run_metrics
        from ...sim.run import run

        scenario, p = case_scenario(spec, case)
        with _RUN_LOCK:  # kept for a callback-mode run, whose MuJoCo control callback is process-global
            result = run(scenario, mode=SIM_MODE)
        metrics = run_metrics(result, tol_pos=spec.tol_pos, tol_vel=spec.tol_vel)
        return [_axis_row(case, seed, name, q, p, metrics[name][0]) for name, q in p["axes"].items()]
    except Exception as exc:  # noqa: BLE001 - every failure is reported as data, with its seed
        return [empty_row(case, seed, status="error", error=f"{type(exc).__name__}: {exc}")]


def _axis_row(case: int, seed: int, name: str, q: dict, p: dict, mm) -> dict:
    """The row of one swept axis from its draws ``q``, the case's draws ``p`` and its first move's metrics."""
    d = p["disturbances"].get(name, {})
    t_star, arrival = mm.analytic_time, mm.arrival_time
    if t_star is None:
        status = "infeasible"
    elif arrival is None:
        status = "not_arrived"
    else:
        status = "ok"
    return empty_row(
        case, seed, axis=name, move=mm.index, status=status, error="",
        x0=q["x0"], v0=q["v0"], target=q["target"], mismatch_a=p["mismatch_a"], mismatch_b=p["mismatch_b"],
        dist_amplitude=d.get("amplitude", 0.0), dist_start=d.get("start"), dist_stop=d.get("stop"),
        T_star=t_star, arrival=arrival,
        arrival_minus_T_star=None if t_star is None or arrival is None else arrival - t_star,
        settling=mm.settling_time, final_pos_error=mm.final_error[0], final_vel_error=mm.final_error[1],
        switches=mm.switches, switches_after=mm.switches_after, peak_control=mm.peak_control,
    )


def run_cases(spec: SweepSpec, cases, crash=None, stop=None) -> list[dict]:
    """The rows of several cases, one after the other (one executor task)."""
    out = []
    for k in cases:
        out.extend(run_case(spec, k, crash, stop))
    return out


def check_case(spec: SweepSpec, case: int, name: str = "case") -> int:
    """``case`` if it is a case of ``spec``, else :class:`InvalidParameter` (``name``: what the message calls it)."""
    if not 0 <= case < spec.n_cases:
        raise InvalidParameter(f"{name} must be in [0, {spec.n_cases - 1}], got {case}")
    return case


def case_text(spec: SweepSpec, case: int) -> str:
    """What case ``case`` draws: its seed, mismatch, and per swept axis start, target and disturbance."""
    p = case_parameters(spec, case)
    lines = [f"case {case} seed {case_seed(spec.seed, case)}: mismatch a x{p['mismatch_a']:.6g}, "
             f"b x{p['mismatch_b']:.6g}"]
    for name, q in p["axes"].items():
        d = p["disturbances"].get(name)
        dist = "" if d is None else (f", disturbance {d['amplitude']:.6g} on [{d['start']:.6g}, "
                                     f"{d['stop']:.6g}) s")
        lines.append(f"  {name}: x0 = ({q['x0']:.9g} m, {q['v0']:.9g} m/s) -> {q['target']:.9g} m{dist}")
    return "\n".join(lines)


def replay_case(spec: SweepSpec, case: int, rrd=None, out=None, live=None, label: str = "rrd"):
    """Re-run case ``case`` alone, through the pipeline: print what it draws and its table, write ``rrd``.

    Args:
        spec: the sweep.
        case: the case index, in [0, n_cases).
        rrd: recording path, or None for none.
        out: text stream (default stdout).
        live: a :class:`~tmc_mujoco.viz.live.LiveSink` the case's recording is also streamed to (after ``rrd`` is
            written), or None.
        label: what errors call ``rrd`` (the command line passes its flag).

    Returns:
        The pipeline's :class:`~tmc_mujoco.apps.pipeline.Outcome`.

    Raises:
        OutputConflict: ``rrd`` is the SPEC, its base scenario or their model, before the case runs.
    """
    from ..pipeline import simulate_and_write

    check_case(spec, case)
    out = sys.stdout if out is None else out
    scenario, _ = case_scenario(spec, case)
    print(case_text(spec, case), file=out)
    return simulate_and_write(scenario, rrd=rrd, mode=SIM_MODE, out=out, live=live, labels=(label, "summary"),
                              inputs=spec_inputs(spec),
                              metric_options={"tol_pos": spec.tol_pos, "tol_vel": spec.tol_vel})
