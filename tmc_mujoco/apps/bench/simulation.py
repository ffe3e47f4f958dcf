"""Simulation figures: the gantry demo in each mode against bare stepping of the same model, and where the time goes.

Every round times, back to back: the bare ``mj_step`` loop (constant controls, no callback), the same loop with a
no-op Python ``mjcb_control`` (MuJoCo calls it at all four RK4 stages: the floor of any Python callback run), the
exact controllers called from the Python loop with the ctrl set there (no callback, nothing recorded), ``sim.run``
in each mode of :data:`tmc_mujoco.sim.run.MODES` (compile, identification and the result included), and
``prepare`` alone. Ratios are over the bare loop, from medians of the same rounds.
"""

from __future__ import annotations

from .planning import gantry
from .timing import Spread, clock, interleaved, ratio

__all__ = ["SCALING_SPEC", "bench_scaling", "bench_sim"]


def bench_sim(repeats: int) -> dict:
    """CPU times of the gantry demo per mode and of the breakdown, in interleaved rounds.

    Returns:
        ``steps`` (physics steps of the run), ``seconds`` (name -> :class:`Spread` [s]), ``ratios`` (name ->
        :class:`Spread` over the bare loop), ``per_step_us`` (name -> :class:`Spread` [µs per step]), and
        ``modes`` (the names of the ``sim.run`` entries, by mode).
    """
    from ...control import make_controller
    from ...sim import bare as bare_loop
    from ...sim import run as sim

    scenario, m, ids = gantry()
    n_ticks = max(1, round(scenario.duration / scenario.control_period))
    n_sub = round(scenario.control_period / m.opt.timestep)
    n_steps = n_ticks * n_sub

    def loop_control():
        controllers = []
        for name, ident in ids.items():
            ctl = make_controller("exact", ident.model, scenario.control_period)
            ctl.set_target(scenario.axes[name].reference[0][1])
            controllers.append(ctl)
        return bare_loop.time_loop_control(m, ids, controllers, n_ticks, n_sub)

    def timed(fn):
        def once():
            t0 = clock()
            fn()
            return clock() - t0
        return once

    fns = {
        "bare mj_step": lambda: bare_loop.time_bare_steps(m, ids, n_steps),
        "mj_step + no-op Python mjcb_control": lambda: bare_loop.time_bare_steps(m, ids, n_steps, _no_op),
        "mj_step + exact controllers from the loop": loop_control,
    }
    modes = {}
    for mode in sim.MODES:
        modes[mode] = f"sim.run mode {mode}"
        fns[modes[mode]] = timed(lambda mode=mode: sim.run(scenario, mode=mode))
    fns["prepare (compile + identify)"] = timed(lambda: sim.prepare(scenario))
    t = interleaved(fns, repeats)
    bare = t["bare mj_step"]
    return {"steps": n_steps, "modes": modes,
            "seconds": {k: Spread.of(v) for k, v in t.items()},
            "ratios": {k: ratio(v, bare) for k, v in t.items()},
            "per_step_us": {k: Spread.of(v).scaled(1e6 / n_steps) for k, v in t.items()}}


def _no_op(_m, _d):
    return None


# --- sweep scaling --------------------------------------------------------------------------------------------------
SCALING_SPEC = {
    "base": "gantry", "n_cases": 32, "seed": 7, "duration": 2.0,
    "axes": {"x": {"position": [-0.45, 0.45], "velocity": [-0.3, 0.3], "target": [-0.45, 0.45]},
             "y": {"position": [-0.35, 0.35], "velocity": [-0.3, 0.3], "target": [-0.35, 0.35]},
             "z": {"position": [-0.25, 0.25], "velocity": [-0.2, 0.2], "target": [-0.25, 0.25]}},
    "mismatch": {"a": [0.9, 1.1], "b": [0.97, 1.03]},
}


def bench_scaling() -> dict:
    """The same 32-case gantry sweep on warm pools of 2 workers and of 1, the best of 3 alternating runs each."""
    import os

    from ..sweep import scaling, spec_from_dict

    spec = spec_from_dict(SCALING_SPEC, source="<bench scaling spec>", name="bench-scaling")
    load = os.getloadavg()[0]  # other processes on the machine make 2 workers share fewer than 2 cores
    rate = scaling(spec, workers=(1, 2), trials=3)
    return {"cases": spec.n_cases, "cases_per_s_1": rate[1], "cases_per_s_2": rate[2], "ratio": rate[2] / rate[1],
            "loadavg_1min_before": load}
