"""The discrete plant MuJoCo steps, and the exact law on it: every integrator, and model error.

The identified one-period map is checked against MuJoCo itself from states the probes never used; the RK4 map
against the matrix exponential of the continuous axis (scipy). Closed loops: every move of the bundled gantry and
of the paper axis arrives at a tick within a few ticks of the continuous T*, with no chattering, whatever the
integrator; with a and b wrong inside the controller every move still arrives and stays."""

import re

import mujoco
import numpy as np
import pytest
from scipy.linalg import expm

from tmc_mujoco import run, run_metrics
from tmc_mujoco.resources import bundled_scenarios
from tmc_mujoco.scenario import load
from tmc_mujoco.sim.model import identify_axes, load_model
from tmc_mujoco.sim.plant import identify_tick_map

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")


def _variant(tmp_path, name, integrator="RK4", mismatch=None, frictionless=False):
    """A bundled scenario with its model's integrator replaced (and a [mismatch] table, and without its dry
    friction), as files in tmp_path."""
    src = bundled_scenarios()[name]
    model = load(src).model
    xml = re.sub(r'integrator="\w+"', f'integrator="{integrator}"', model.read_text())
    if frictionless:
        xml = re.sub(r' frictionloss="[^"]*"', "", xml)
    mpath = tmp_path / f"{model.stem}_{integrator}{'_dry' * frictionless}.xml"
    mpath.write_text(xml)
    text, n = re.subn(r'(?m)^model = "[^"]*"', f'model = "{mpath}"', src.read_text())
    assert n == 1, "the scenario's model line was not replaced"
    text = re.sub(r"(?ms)^\[mismatch\].*?(?=^\[|\Z)", "", text)
    if mismatch:
        text += f"\n[mismatch]\na = {mismatch[0]}\nb = {mismatch[1]}\n"
    path = tmp_path / f"{name}_{integrator}{'_dry' * frictionless}.toml"
    path.write_text(text)
    return load(path)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_identified_map_is_what_mujoco_steps(tmp_path, integrator):
    scen = _variant(tmp_path, "gantry", integrator)
    m = load_model(scen.model)
    ids = identify_axes(m, {n: n for n in ("x", "y", "z")})
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    q0 = d.qpos.copy()
    rng = np.random.default_rng(3)
    for ident in ids.values():
        tm = identify_tick_map(m, ident, 0.001, q0)
        for _ in range(5):
            x, v = rng.uniform(-0.2, 0.2), rng.uniform(-0.5, 0.5)
            u = rng.uniform(ident.model.u_min, ident.model.u_max)
            mujoco.mj_resetDataKeyframe(m, d, 0)
            d.qpos[ident.qpos_index] = q0[ident.qpos_index] + x
            d.qvel[ident.dof_index] = v
            d.ctrl[ident.ctrl_index] = ident.ctrl_of_u(u)
            mujoco.mj_step(m, d)
            got = (d.qpos[ident.qpos_index] - q0[ident.qpos_index], d.qvel[ident.dof_index])
            assert tm.advance(x, v, u, 1) == pytest.approx(got, abs=1e-13)


def test_rk4_map_is_the_zero_order_hold_of_the_continuous_axis(tmp_path):
    scen = _variant(tmp_path, "gantry", "RK4")
    m = load_model(scen.model)
    for ident in identify_axes(m, {n: n for n in ("x", "y", "z")}).values():
        tm = identify_tick_map(m, ident, 0.001, m.key_qpos[0])
        a, b, h = ident.model.a, ident.model.b, 0.001
        e = expm(np.array([[0.0, 1.0, 0.0], [0.0, a, b], [0.0, 0.0, 0.0]]) * h)
        # RK4's local error is O((a h)^5): far below these tolerances for |a| h ~ 1e-3
        assert (tm.alpha, tm.beta) == pytest.approx((e[0, 1], e[1, 1]), rel=1e-12)
        assert (tm.gamma, tm.delta) == pytest.approx((e[0, 2], e[1, 2]), rel=1e-9)


def _moves(result):
    out = []
    for name, mms in run_metrics(result).items():
        out += [(name, mm) for mm in mms if mm.analytic_time]
    return out


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("name", ["gantry", "paper"])
def test_every_integrator_arrives_within_ticks_of_t_star_without_chattering(tmp_path, name, integrator):
    result = run(_variant(tmp_path, name, integrator))
    h = result.control_period
    for axis, mm in _moves(result):
        assert mm.arrival_time is not None, (axis, mm.index)
        # The discrete plant an integrator steps may be a few ticks faster than the continuous axis (semi-implicit
        # Euler moves the position with the new velocity), never slower than two ticks.
        assert -5 * h <= mm.arrival_time - mm.analytic_time <= 2 * h, (axis, mm.index)
        assert mm.switches <= 2 and mm.switches_after == 0, (axis, mm.index)
        assert abs(mm.final_error[0]) <= 1e-9


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("name", ["gantry", "paper"])
def test_the_exact_law_arrives_at_the_discrete_plants_optimum(tmp_path, name, integrator):
    """On the plant it plans on, the law needs exactly the fewest ticks any input sequence needs (min_ticks,
    checked against a linear program in tests/core/test_min_ticks.py; an affine map's, so the gantry without its
    friction: tests/sim/test_friction_limits.py checks the frictional optimum)."""
    result = run(_variant(tmp_path, name, integrator, frictionless=True))
    h = result.control_period
    checked = 0
    for trace, mms in zip(result.axes.values(), run_metrics(result).values(), strict=True):
        for move, mm in zip(trace.moves, mms, strict=True):
            if move.min_ticks:  # None on capped axes, 0 for a move that starts at its target
                assert round(mm.arrival_time / h) == move.min_ticks, (trace.name, move.index)
                checked += 1
    assert checked >= 3


@pytest.mark.parametrize("mismatch", [(0.5, 0.5), (0.5, 2.0), (2.0, 0.5), (2.0, 2.0), (1.0, 0.45), (1.0, 0.7)])
@pytest.mark.parametrize("frictionless", [True, False])
def test_gantry_model_error_arrives_and_stays(tmp_path, mismatch, frictionless):
    result = run(_variant(tmp_path, "gantry", "implicitfast", mismatch, frictionless))
    # measured worst 1.02 without friction (at most 5 sign changes, 1 after arrival), 1.39 with it (9, none after;
    # 1.79 before the final approach's friction rules in docs/robustness.md; 1.65 and 2.33 before the load estimate
    # took a gain error under one input provisionally for a load)
    bound, changes, after = (1.1, 5, 1) if frictionless else (1.45, 9, 0)
    for axis, mm in _moves(result):
        assert mm.arrival_time is not None, (axis, mm.index)
        assert mm.arrival_time <= bound * mm.analytic_time + 0.002, (axis, mm.index)
        assert mm.switches <= changes and mm.switches_after <= after, (axis, mm.index)


@pytest.mark.parametrize("mismatch", [(0.8, 0.8), (0.8, 1.2), (1.2, 0.8), (1.2, 1.2), (1.0, 1.2)])
def test_paper_axis_with_twenty_percent_error_arrives_and_stays(tmp_path, mismatch):
    result = run(_variant(tmp_path, "paper", "RK4", mismatch))
    for _, mm in _moves(result):
        assert mm.arrival_time is not None
        assert mm.arrival_time <= 3.1 * mm.analytic_time  # measured worst 3.02 (a x0.8, b x1.2)
        if mismatch != (0.8, 1.2):
            assert mm.arrival_time <= 1.7 * mm.analytic_time  # measured 1.00-1.70
        assert mm.switches <= 5 and mm.switches_after == 0


def test_penalty_shrinks_with_the_error(tmp_path):
    # Measured: 1.32, 1.16, 1.10, 1.05 for errors of 20, 5, 2 and 0.5 % (the first move, before the fit has two
    # inputs to tell a gain from a load; later moves plan on the fitted map and arrive within a tick or two).
    worst = []
    for err in (0.2, 0.05, 0.005):
        result = run(_variant(tmp_path, "gantry", "RK4", (1.0 + err, 1.0 + err), frictionless=True))
        worst.append(max(mm.arrival_time / mm.analytic_time for _, mm in _moves(result)))
    assert worst == sorted(worst, reverse=True)
    assert worst[0] <= 1.35 and worst[-1] <= 1.06
