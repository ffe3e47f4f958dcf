"""The batched mode keeps a controller's promise only as long as the controller's own per-tick rule would.

A promise (``hold_ticks``) lets ``mode='batched'`` roll out held-input ticks in C; each rolled-out tick is then
checked with the controller's rule (``holds``). A promise that is too long (a final-arc promise one tick too long,
say) shows as a batched run that differs from the callback run, which calls the controller at every tick. These
cases put promises where they end: the end of the final arc, a final arc that ends exactly at a tick boundary,
disturbances that start right after a promise, and plants a hair off the controller's model (inside the rule's
tolerance, so promises are kept and checked rather than refused at once).

Kills: ``hold_ticks`` one tick too long for the final arc's promise only (batched horizon beyond the per-tick
rule), and for every promise; the batched horizon one tick beyond ``hold_ticks``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from tmc_mujoco import scenario as scen
from tmc_mujoco.resources import models_dir
from tmc_mujoco.sim.model import identify_axes, load_model
from tmc_mujoco.sim.run import run

PAPER_XML = models_dir() / "paper_axis.xml"


@pytest.fixture
def rollouts(monkeypatch):
    """Count the rollouts the batched mode makes (a case without rollouts would test nothing)."""
    from mujoco import rollout as rollout_module

    count = {"n": 0, "ticks": 0}
    original = rollout_module.rollout

    def counting(*args, **kwargs):
        count["n"] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(rollout_module, "rollout", counting)
    return count


def _spec(initial, reference, duration=2.0, period=0.001, mismatch=(1.0, 1.0), disturbances=()):
    return scen.from_dict({
        "model": str(PAPER_XML), "duration": duration, "control_period": period,
        "mismatch": {"a": mismatch[0], "b": mismatch[1]},
        "disturbances": [dict(d) for d in disturbances],
        "axes": {"x": {"initial": list(initial), "reference": [list(r) for r in reference]}},
    })


def _same(sc):
    a, b = run(sc, mode="callback"), run(sc, mode="batched")
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.qvel, b.qvel)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)
    return a


def _paper_axis():
    return identify_axes(load_model(PAPER_XML), ["x"])["x"].model


@pytest.mark.parametrize("mismatch", [(1.0, 1.0), (1.0, 1 + 1e-12), (1 + 1e-11, 1.0), (1.0, 1 - 3e-11)])
@pytest.mark.parametrize("reference", [((0.0, 0.4), (1.5, -0.3)), ((0.0, -0.05), (0.7, 0.02), (1.4, 0.9))])
def test_short_moves_batched_is_the_callback_run(rollouts, mismatch, reference):
    r = _same(_spec((0.0, 0.0), reference, duration=2.5, mismatch=mismatch))
    assert rollouts["n"] >= 2 * len(reference)  # promises were made and rolled out
    # and the run is the exact law's: each move arrives (the last input of every move is the hold input)
    assert r.axes["x"].control[-1] == 0.0


@pytest.mark.parametrize("n_ticks", [7, 40, 333])
@pytest.mark.parametrize("period", [0.001, 0.005])
def test_final_arc_ending_exactly_at_a_tick_boundary(rollouts, n_ticks, period):
    """Start on the switching curve with a final arc of exactly n ticks: the whole move is one bang, and the
    promise ends where the landing pair starts."""
    ax = _paper_axis()
    t2 = n_ticks * period
    acc = ax.acc_neg  # v0 > 0 branch: brake with A_neg into the target
    # the state t2 before the target on the final arc (solved by hand from the arc's ODE solution):
    # v0 = A (e^(-a t2) - 1)/a, x0 = (v0 + A t2)/a relative to the target
    v0 = acc * math.expm1(-ax.a * t2) / ax.a
    x0 = (v0 + acc * t2) / ax.a
    target = 0.0  # no rounding of target + x0: the state is on the curve to an ulp
    plan = ax.plan((target + x0, v0), target)
    # on the curve to rounding: T* is t2 (a state an ulp right of the curve may plan the same bang as its first
    # arc and a final arc of nanoseconds; T* moves by ~sqrt(ulp) there)
    assert abs(plan.duration - t2) <= 1e-7 and min(plan.switch_time, plan.final_time) <= 1e-7
    r = _same(_spec((target + x0, v0), [(0.0, target)], duration=period * (n_ticks + round(0.05 / period)),
                     period=period))
    k_arrive = int(np.flatnonzero(r.axes["x"].control != 0.0)[-1]) + 1
    assert n_ticks <= k_arrive <= n_ticks + 2
    if n_ticks > 10:
        assert rollouts["n"] >= 1


@pytest.mark.parametrize("offset", range(-6, 3))
def test_disturbance_starting_right_after_a_promise(rollouts, offset):
    """A load step at each tick around the end of the first move's final arc (where its promise ends)."""
    ax = _paper_axis()
    period = 0.001
    t_star = ax.plan((0.0, 0.0), 0.4).duration
    k = math.ceil(t_star / period) + offset
    dist = [{"axis": "x", "start": k * period, "stop": (k + 30) * period, "amplitude": 0.02}]
    _same(_spec((0.0, 0.0), [(0.0, 0.4)], duration=period * (k + 300), period=period, disturbances=dist))
    assert rollouts["n"] >= 1


def test_the_callback_is_restored_by_both_modes():
    sc = _spec((0.0, 0.0), [(0.0, 0.1)], duration=0.2)
    before = mujoco.get_mjcb_control()
    _same(sc)
    assert mujoco.get_mjcb_control() is before
