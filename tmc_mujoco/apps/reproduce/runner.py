"""The Section IV scenario and the runner that simulates it once per table row, through the one pipeline."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

from ...resources import models_dir
from ...scenario import from_dict
from .paper import DISTURBANCE, HORIZON, REFERENCE, X0


def paper_scenario(controller: str, *, horizon: float = HORIZON, period: float = 0.001, options: dict | None = None,
                   disturbance: bool = False, mismatch: float = 1.0, name: str | None = None):
    """The Section IV scenario for ``controller``.

    Args:
        controller: a controller name of :data:`tmc_mujoco.control.CONTROLLERS`.
        horizon: simulated time [s]; reference steps at or after it are dropped.
        period: control period [s].
        options: controller options (tuples become TOML lists).
        disturbance: add the Table 2 input disturbance.
        mismatch: factor on a and b inside the controller (1: exact model).
        name: the run's name (default: ``controller``).
    """
    data = {
        "name": name or controller,
        "model": str(models_dir() / "paper_axis.xml"),
        "duration": float(horizon),
        "control_period": float(period),
        "controller": controller,
        "axes": {"x": {"joint": "x", "initial": list(X0),
                       "reference": [[t, sp] for t, sp in REFERENCE if t < horizon]}},
        "options": {k: list(v) if isinstance(v, tuple) else v for k, v in (options or {}).items()},
    }
    if disturbance:
        data["disturbances"] = [{"axis": "x", **DISTURBANCE}]
    if mismatch != 1.0:
        data["mismatch"] = {"a": mismatch, "b": mismatch}
    return from_dict(data, source=f"<reproduce:{data['name']}>", strict_duration=True)


@dataclass
class Runner:
    """Runs a named Section IV scenario and counts the runs and their simulated wall time.

    Attributes:
        out: output folder; recordings go to ``runs/<name>.rrd`` inside it.
        horizon: simulated time of every run [s].
        rrd: write a recording per run.
        runs: number of runs so far.
        sim_seconds: wall time spent simulating [s].
        keep: if a dict, it receives ``{run name: RunResult}`` of every run.
        stage: if given, every recording is written to a temporary file entered into this stack
            (:func:`~tmc_mujoco.atomic.atomic_path`), renamed into place when the stack closes without an error and
            removed otherwise: an interrupted reproduction leaves no recording behind.
        decimate: keep every N-th tick in the recordings' plots (the metrics always use every tick).
        bar: a progress bar (:func:`tmc_mujoco.progress.bar`) advanced by one per run, showing the run's name, or
            None.
    """

    out: Path
    horizon: float
    rrd: bool
    runs: int = 0
    sim_seconds: float = 0.0
    keep: dict | None = None
    stage: contextlib.ExitStack | None = None
    decimate: int = 1
    bar: object | None = None

    def __call__(self, name: str, controller: str, **kw):
        """``(RunResult, recording path relative to out or None)`` of one run (``kw``: :func:`paper_scenario`)."""
        from ..pipeline import simulate_and_write

        scen = paper_scenario(controller, horizon=self.horizon, name=name, **kw)
        rel = f"runs/{name}.rrd" if self.rrd else None
        rrd = None if rel is None else self.out / rel
        if rrd is not None and self.stage is not None:
            from ...atomic import atomic_path, check_outputs

            # Checked here, on the path, not in the pipeline on the staged temporary: a link at runs/NAME.rrd to
            # the model would otherwise be written through.
            check_outputs({rel: rrd}, {"model": scen.model})
            rrd = self.stage.enter_context(atomic_path(rrd))
        if self.bar is not None:
            self.bar.set_postfix_str(name, refresh=False)
        done = simulate_and_write(scen, rrd=rrd, make_table=None, decimate=self.decimate)
        self.sim_seconds += done.sim_seconds
        self.runs += 1
        if self.bar is not None:
            self.bar.update(1)
        if self.keep is not None:
            self.keep[name] = done.result
        return done.result, rel
