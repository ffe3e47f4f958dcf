"""Drawing a case: its seed, its random numbers (in the documented order) and its scenario.

Case ``k`` draws from ``numpy.random.default_rng(case_seed(seed, k))``, always in the same order, so a case depends
only on ``(SPEC, k)``: whichever executor runs it, in whatever order.
"""

from __future__ import annotations

import math

import numpy as np

from .spec import SweepSpec


def case_seed(seed: int, case: int) -> int:
    """The 63-bit seed of case ``case``: a function of ``(seed, case)`` only."""
    return int(np.random.SeedSequence([seed, case]).generate_state(1, np.uint64)[0] >> np.uint64(1))


def on_tick(t: float, period: float) -> float:
    """The first control tick at or after ``t`` [s]: where the run starts or ends a pulse drawn at ``t``.

    Draws are continuous, a scenario's events fall on ticks: a pulse drawn on [start, stop) acts on the ticks in it,
    which are the ticks from ``on_tick(start)`` to ``on_tick(stop)``, so the case's physics is the draw's.
    """
    return math.ceil(t / period - 1e-9) * period


def case_parameters(spec: SweepSpec, case: int) -> dict:
    """The random draws of one case, in the documented order: for each swept axis in SPEC order position, velocity,
    target; then mismatch a, b; then for each disturbed axis in SPEC order amplitude, start, duration."""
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
    from ...scenario import from_dict

    p = case_parameters(spec, case)
    bd = spec.base_data
    h = bd["control_period"]
    axes = {}
    for name, joint in bd["joints"].items():
        if name in p["axes"]:
            q = p["axes"][name]
            axes[name] = {"joint": joint, "initial": [q["x0"], q["v0"]], "reference": [[0.0, q["target"]]]}
        else:  # unswept: hold the base initial position
            x0 = bd["initial"][name][0]
            axes[name] = {"joint": joint, "initial": [x0, 0.0], "reference": [[0.0, x0]]}
        axes[name] |= bd.get("limits", {}).get(name, {})
    data = {
        "name": f"{spec.name}-case{case}",
        "model": bd["model"],
        "duration": spec.duration,
        "control_period": bd["control_period"],
        "controller": spec.controller,
        "axes": axes,
        "disturbances": [{"axis": n, "amplitude": d["amplitude"], "start": on_tick(d["start"], h),
                          "stop": on_tick(d["stop"], h)}
                         for n, d in p["disturbances"].items() if d["amplitude"] != 0.0],
        "mismatch": {"a": p["mismatch_a"], "b": p["mismatch_b"]},
        "options": bd["options"],
    }
    source = f"{spec.source}#case{case}" if source is None else source
    return from_dict(data, "/", source=source, name=data["name"], strict_duration=True), p
