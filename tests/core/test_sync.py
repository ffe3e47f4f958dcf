"""Synchronized moves (tmc_mujoco.sync): the planner, the synchronized controller mode in MuJoCo, ``tmc-mujoco move``.

Independent checks: the scaled bang-bang plans are integrated open loop with scipy ``solve_ivp`` from the axis
equations (not the planner's arc formulas); the MuJoCo runs are measured with the metrics module's arrival test.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tmc_mujoco import AxisModel, InfeasibleStateError, InvalidParameter, TmcError, cli
from tmc_mujoco.apps import gantry
from tmc_mujoco.apps import move as move_app
from tmc_mujoco.core import sync
from tmc_mujoco.core.sync import REL_TOL, SyncError, plan_synchronized
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.resources import models_dir
from tmc_mujoco.sim.model import identify_axes, load_model
from tmc_mujoco.sim.run import run

PAPER = AxisModel(1.0, 2.0, 3.0)  # a > 0: band |x2| < 6 m/s
X = AxisModel(-20 / 21.05, 1 / 21.05, 60.0)
Z = AxisModel(-4 / 3.02, 1 / 3.02, 20.57, -79.43)  # gravity-loaded: asymmetric


def integrate(plan, t_end):
    """Open-loop ``x1' = x2, x2' = a x2 + b u`` under the plan's two inputs, by DOP853; state at ``t_end``."""
    m = plan.axis
    u1, u2 = plan.controls
    y = np.array(plan.x0, dtype=float)
    peak = np.abs(y).copy()
    for u, t0, t1 in ((u1, 0.0, plan.switch_time), (u2, plan.switch_time, t_end)):
        if t1 <= t0:
            continue
        sol = solve_ivp(lambda _t, s, u=u: [s[1], m.a * s[1] + m.b * u], (t0, t1), y, method="DOP853",
                        rtol=1e-13, atol=1e-15, dense_output=False)
        assert sol.success
        y = sol.y[:, -1]
        peak = np.maximum(peak, np.abs(sol.y).max(axis=1))
    return y, peak


def random_case(rng):
    """Two to four random axes (damped, undamped, unstable; either sign of b; asymmetric bounds) and moves."""
    n = int(rng.integers(2, 5))
    axes, x0s, targets = [], [], []
    for _ in range(n):
        kind = rng.choice(["damped", "zero", "unstable"], p=[0.6, 0.15, 0.25])
        a = {"damped": -rng.uniform(0.05, 3.0), "zero": 0.0, "unstable": rng.uniform(0.05, 1.0)}[kind]
        b = rng.uniform(0.05, 3.0) * rng.choice([-1.0, 1.0])
        u_max = rng.uniform(0.5, 50.0)
        axis = AxisModel(a, b, u_max, -u_max * rng.uniform(0.2, 5.0))
        lo, hi = axis.velocity_bounds
        v = 0.0 if rng.random() < 0.3 else rng.uniform(-1.0, 1.0)
        if a > 0.0:
            v = rng.uniform(0.6 * lo, 0.6 * hi)  # inside the band, not at its edge
        axes.append(axis)
        x0s.append((rng.uniform(-1.0, 1.0), v))
        targets.append(rng.uniform(-1.0, 1.0))
    return axes, x0s, targets


# --- the planner -------------------------------------------------------------------------------------------------
def test_gantry_plan_structure():
    x0s = [(0.0, 0.0), (0.1, 0.0)]
    sp = plan_synchronized([X, Z], x0s, [0.4, 0.25])
    own = (X.plan(x0s[0], 0.4).duration, Z.plan(x0s[1], 0.25).duration)
    assert sp.own_times == own  # exactly the single-axis planner
    assert sp.slowest == 0 and sp.t_sync == own[0] and sp.scales[0] == 1.0
    assert sp.plans[0] == X.plan(x0s[0], 0.4)
    assert 0.0 < sp.scales[1] < 1.0
    assert sp.plans[1].axis == Z.scaled(bound_scale=sp.scales[1])
    assert abs(sp.plans[1].duration - sp.t_sync) <= REL_TOL * sp.t_sync
    assert sp.arrival_times == tuple(p.duration for p in sp.plans)


@pytest.mark.parametrize("seed", range(30))
def test_random_plans_end_at_targets_at_t_sync(seed):
    rng = np.random.default_rng(1000 + seed)
    axes, x0s, targets = random_case(rng)
    sp = plan_synchronized(axes, x0s, targets)
    # T_sync independently: the slowest axis's own minimum time, each planned alone
    assert sp.t_sync == max(axis.plan(x0, target).duration for axis, x0, target in zip(axes, x0s, targets, strict=True))
    assert sp.own_times[sp.slowest] == sp.t_sync and sp.scales[sp.slowest] == 1.0
    for axis, x0, target, own, lam, plan in zip(axes, x0s, targets, sp.own_times, sp.scales, sp.plans, strict=True):
        assert own == axis.plan(x0, target).duration
        assert 0.0 < lam <= 1.0
        assert plan.axis == axis.scaled(bound_scale=lam)
        assert abs(plan.duration - sp.t_sync) <= REL_TOL * sp.t_sync, (plan.duration, sp.t_sync)
        assert plan.switch_time >= 0.0 and plan.final_time >= 0.0  # at most one switch, by construction
        for u in plan.controls:  # inside the scaled bounds, hence inside the true ones
            assert lam * axis.u_min * (1 + 1e-15) <= u <= lam * axis.u_max * (1 + 1e-15)
        end, peak = integrate(plan, sp.t_sync)
        assert abs(end[0] - target) <= 1e-9 * max(peak[0], 1e-3), (end, target)
        assert abs(end[1]) <= 1e-9 * max(peak[1], 1e-3), end


def test_at_target_axis_holds():
    sp = plan_synchronized([X, Z, X], [(0.0, 0.0), (0.1, 0.0), (0.2, 0.0)], [0.4, 0.1, 0.2])
    for i in (1, 2):
        assert sp.scales[i] == 1.0 and sp.own_times[i] == 0.0
        assert sp.plans[i].duration == 0.0 and sp.plans[i].controls == (0.0, 0.0)
    assert sp.arrival_times[1:] == (0.0, 0.0)
    # At the target but moving is an ordinary move.
    sp = plan_synchronized([X, Z], [(0.0, 0.0), (0.1, 0.2)], [0.4, 0.1])
    assert sp.scales[1] < 1.0 and abs(sp.plans[1].duration - sp.t_sync) <= REL_TOL * sp.t_sync


def test_all_at_target_and_single_axis_and_ties():
    sp = plan_synchronized([X, Z], [(0.1, 0.0), (0.2, 0.0)], [0.1, 0.2])
    assert sp.t_sync == 0.0 and sp.scales == (1.0, 1.0)
    sp = plan_synchronized([Z], [(0.0, 0.0)], [-0.2])
    assert sp.scales == (1.0,) and sp.t_sync == Z.plan((0.0, 0.0), -0.2).duration
    sp = plan_synchronized([X, X], [(0.0, 0.0), (0.5, 0.0)], [0.3, 0.8])  # the same move shifted: a tie
    assert sp.own_times[0] == sp.own_times[1] and sp.scales == (1.0, 1.0)


def test_tiny_move_gets_tiny_scale():
    sp = plan_synchronized([X, Z], [(0.0, 0.0), (0.0, 0.0)], [0.4, 1e-8])
    assert 0.0 < sp.scales[1] < 1e-5
    assert abs(sp.plans[1].duration - sp.t_sync) <= REL_TOL * sp.t_sync
    # a move far below the hold fraction of T_sync (1e-15 m: own T* ~ 3e-8 s) holds instead
    sp = plan_synchronized([X, Z], [(0.0, 0.0), (0.0, 0.0)], [0.4, 1e-15])
    assert sp.scales[1] == 1.0 and sp.own_times[1] < sync.HOLD_FRACTION * sp.t_sync


def test_unstable_axis_scale_keeps_start_feasible():
    # v = 3 m/s on the paper axis: the scaled band (-6 lam, 6 lam) contains it only for lam > 0.5.
    slow = AxisModel(0.0, 1.0, 1.0)
    for t_sync in (3.0, 5.0, 20.0):  # the paper axis alone needs 1.63 s; lambda - 0.5 ~ 3e-5 at 20 s
        sp = plan_synchronized([slow, PAPER], [(0.0, 0.0), (0.1, 3.0)], [(t_sync / 2) ** 2, 0.0])
        assert sp.t_sync == pytest.approx(t_sync, rel=1e-14)
        lam = sp.scales[1]
        assert 0.5 < lam < 1.0
        assert PAPER.scaled(bound_scale=lam).is_feasible(3.0)
        assert abs(sp.plans[1].duration - sp.t_sync) <= REL_TOL * sp.t_sync
        if t_sync <= 5.0:  # open loop, an unstable axis amplifies the integrator's own error by e^(a t)
            end, peak = integrate(sp.plans[1], sp.t_sync)
            assert abs(end[0]) <= 1e-9 * peak[0] and abs(end[1]) <= 1e-9 * peak[1]


def test_unstable_axis_at_its_edge_refuses():
    # a*T_sync = 60 from half the band: lambda would have to lie within rounding of 0.5.
    with pytest.raises(SyncError, match=r"axis 1: .*not T_sync = 60.0 s"):
        plan_synchronized([AxisModel(0.0, 1.0, 1.0), PAPER], [(0.0, 0.0), (0.1, 3.0)], [900.0, 0.0])
    with pytest.raises(InfeasibleStateError, match=r"axis 'p': x0\[1\] = 7.0 m/s is outside"):
        plan_synchronized([X, PAPER], [(0.0, 0.0), (0.0, 7.0)], [0.1, 0.0], names=["x", "p"])


@pytest.mark.parametrize("axis, x0, target", [(X, (0.0, 0.0), 0.3), (Z, (0.1, -0.5), -0.2), (PAPER, (0.2, 2.0), 0.0),
                                              (AxisModel(0.0, -1.0, 2.0, -0.5), (0.0, 0.0), 1.0)])
def test_min_time_decreases_with_bound_scale(axis, x0, target):
    lam = np.geomspace(1e-3, 1.0, 200)
    lam = lam[[axis.scaled(bound_scale=s).is_feasible(x0[1]) for s in lam]]
    t = np.array([axis.scaled(bound_scale=s).plan(x0, target).duration for s in lam])
    assert np.all(np.diff(t) < 0.0)


def test_band_edge_to_rounding_counts_as_infeasible():
    # v is 1 ulp inside velocity_bounds, but 1 + a*v/A_pos <= 0 in floating point, outside the arcs' domain:
    # feasibility follows the arcs, plan() refuses it cleanly, and the root search sees T* = inf.
    m = AxisModel(0.7566665232371353, -1.0925654547292234, 2.8904288594445786, -1.0379708863861152)
    v = -1.4987462754774672
    lo, hi = m.velocity_bounds
    assert lo < v < hi and not 1.0 + m.a * v / m.acc_pos > 0.0
    assert not m.is_feasible(v)
    with pytest.raises(InfeasibleStateError, match="feasible velocity band"):
        m.plan((-0.5304583170765771, v), -0.9725985798297314)
    assert sync._duration(m, (-0.5304583170765771, v), -0.9725985798297314, 1.0) == math.inf


def test_invalid_input():
    with pytest.raises(InvalidParameter, match="one x0 and one target per axis"):
        plan_synchronized([X, Z], [(0.0, 0.0)], [0.1, 0.2])
    with pytest.raises(InvalidParameter, match="at least one axis"):
        plan_synchronized([], [], [])
    with pytest.raises(InvalidParameter, match=r"targets\[1\] must be finite"):
        plan_synchronized([X, Z], [(0.0, 0.0), (0.0, 0.0)], [0.1, math.nan])
    with pytest.raises(InvalidParameter, match=r"x0s\[0\] must be a pair"):
        plan_synchronized([X], [0.0], [0.1])


# --- MuJoCo: the synchronized controller mode --------------------------------------------------------------------
@pytest.fixture(scope="module")
def gantry_ids():
    return identify_axes(load_model(models_dir() / "cartesian3.xml"), {n: n for n in gantry.GANTRY_AXES})


@pytest.mark.parametrize(
    "start, targets, slowest",
    [
        ((0.0, 0.0, 0.0), (0.4, -0.1, 0.25), "x"),  # z up, scaled
        ((0.1, 0.0, 0.25), (-0.3, 0.1, -0.28), "x"),  # z down, scaled
        ((0.0, 0.0, -0.28), (0.03, -0.05, 0.28), "z"),  # z up, slowest
        ((0.0, 0.1, 0.28), (0.02, 0.1, -0.28), "z"),  # z down, slowest; y holds at its target
    ],
)
def test_mujoco_axes_arrive_together(gantry_ids, start, targets, slowest):
    models = [gantry_ids[n].model for n in gantry.GANTRY_AXES]
    sp = plan_synchronized(models, [(s, 0.0) for s in start], targets)
    assert gantry.GANTRY_AXES[sp.slowest] == slowest
    # T_sync independently of plan_synchronized: the max of the axes' own T*, each planned alone
    t_sync = max(m.plan((s, 0.0), t).duration for m, s, t in zip(models, start, targets, strict=True))
    assert sp.t_sync == t_sync
    result = run(move_app.move_scenario(start, targets, sp.t_sync))
    metrics = run_metrics(result)
    h = result.control_period
    for i, name in enumerate(gantry.GANTRY_AXES):
        mm = metrics[name][0]
        trace = result.axes[name]
        u = trace.control[:-1]
        assert mm.arrival_time is not None, name
        assert mm.final_error[0] == pytest.approx(0.0, abs=1e-9)
        if sp.plans[i].duration == 0.0:  # holds at its target
            assert mm.arrival_time == 0.0 and np.all(u == 0.0)
            continue
        assert abs(mm.arrival_time - t_sync) <= 2 * h, (name, mm.arrival_time, t_sync)
        if name == slowest:
            assert abs(mm.arrival_time - trace.moves[0].plan.duration) <= 2 * h  # its own T*
        else:
            lam = sp.scales[i]
            m = models[i]
            assert lam < 1.0
            assert u.max() <= lam * m.u_max * (1 + 1e-9) and u.min() >= lam * m.u_min * (1 + 1e-9), (name, lam)
            assert u.max() < m.u_max and u.min() > m.u_min


def test_synchronized_scenario_every_step_synchronized():
    from tmc_mujoco import scenario as scen

    s = scen.load(scen.resolve("sync_demo"))
    assert s.synchronized
    result = run(s)
    metrics = run_metrics(result)
    h = result.control_period
    n_moves = len(next(iter(s.axes.values())).reference)
    for k in range(n_moves):
        mms = {name: metrics[name][k] for name in s.axes}
        # An axis whose step is 0 holds: its measured start differs from rest only by rounding (~1e-18 m/s here),
        # so the planner sees a minute move, and the controller's rest band holds it at its target.
        moving = {n: mm for n, mm in mms.items() if abs(mm.target - mm.x0[0]) > 1e-9 or abs(mm.x0[1]) > 1e-9}
        assert moving
        t_sync = max(mm.analytic_time for mm in moving.values())
        for name, mm in mms.items():
            assert mm.arrival_time is not None
            expected = t_sync if name in moving else 0.0
            assert abs(mm.arrival_time - expected) <= 2 * h, (k, name, mm.arrival_time, expected)


# --- the ``move`` command ----------------------------------------------------------------------------------------
def test_cli_move_summary_and_table(tmp_path, capsys, gantry_ids):
    summ = tmp_path / "s.json"
    rc = cli.main(["move", "-0.2", "0.15", "-0.1", "--from", "0.1", "0", "0.2", "--no-rrd", "--summary", str(summ)])
    out = capsys.readouterr().out
    assert rc == 0
    data = json.loads(summ.read_text())
    # move drives the bundled gantry scenario's machine: the identified axes with its drives' caps
    caps = {n: a.v_max for n, a in move_app.machine().axes.items()}
    models = [dataclasses.replace(gantry_ids[n].model, v_max=caps[n]) for n in gantry.GANTRY_AXES]
    sp = plan_synchronized(models, [(0.1, 0.0), (0.0, 0.0), (0.2, 0.0)], [-0.2, 0.15, -0.1])
    assert data["t_sync"] == sp.t_sync and data["slowest"] == "x"
    assert f"T_sync = {sp.t_sync:.9f} s" in out
    assert {"scenario", "model", "controller", "timestep", "control_period", "duration", "axes"} <= set(data)
    assert data["duration"] == pytest.approx(sp.t_sync + move_app.MARGIN, abs=1e-3)
    for i, name in enumerate(gantry.GANTRY_AXES):
        mv = data["axes"][name]["moves"][0]
        assert mv["analytic_time"] == sp.t_sync and mv["own_time"] == sp.own_times[i]
        assert mv["scale"] == sp.scales[i]
        assert abs(mv["arrival_time"] - sp.t_sync) <= 2e-3
        assert name in out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["move", "0", "0", "0.5"], "target for axis 'z' = 0.5 m is outside joint 'z' range [-0.3, 0.3] m"),
        (["move", "0", "-0.45", "0"], "target for axis 'y' = -0.45 m is outside joint 'y' range [-0.4, 0.4] m"),
        (["move", "0", "0", "0", "--from", "0.6", "0", "0"],
         "start for axis 'x' = 0.6 m is outside joint 'x' range [-0.5, 0.5] m"),
        (["move", "nan", "0", "0"], "target for axis 'x' = nan m is not a finite number"),
    ],
)
def test_cli_move_outside_workspace(argv, message, tmp_path, capsys):
    summ = tmp_path / "s.json"
    assert cli.main([*argv, "--no-rrd", "--summary", str(summ)]) == 2
    err = capsys.readouterr().err
    assert err == f"tmc-mujoco: error: {message}\n"
    assert not summ.exists()


def test_move_errors_are_tmc_errors():
    assert issubclass(SyncError, TmcError)


def test_cli_move_recording_has_tool_path(tmp_path, capsys):
    rr = pytest.importorskip("rerun")
    pytest.importorskip("datafusion")
    rrd, summ = tmp_path / "m.rrd", tmp_path / "s.json"
    assert cli.main(["move", "0.2", "0.1", "0.15", "--rrd", str(rrd), "--summary", str(summ)]) == 0
    capsys.readouterr()
    result = run(move_app.move_scenario((0.0, 0.0, 0.0), (0.2, 0.1, 0.15), json.loads(summ.read_text())["t_sync"],
                                        base=move_app.machine()))
    tool = result.body_names.index("z_carriage")  # no body named tool*: the last body, as for the target
    server = rr.server.Server(host="127.0.0.1", datasets={"run": [rrd]})
    try:
        dataset = server.client().get_dataset("run")
        df = dataset.filter_contents(["/world/gantry/tool_path"]).reader(index=None).to_pandas()  # static
    finally:
        server.shutdown()
    col = "/world/gantry/tool_path:LineStrips3D:strips"
    strips = [s for s in df[col] if s is not None]
    pts = np.array([np.asarray(p) for p in strips[0][0]], dtype=np.float32)
    from tmc_mujoco.viz import entities, recording, world

    idx = entities.decimated_indices(result.time.size, round(1.0 / (world.WORLD_RATE_HZ * 1e-3)))
    np.testing.assert_array_equal(pts, result.body_pos[idx, tool].astype(np.float32))
    # It runs from the start to the target: home + the commanded displacement.
    home = result.body_pos[0, tool]
    np.testing.assert_allclose(pts[-1], home + np.array([0.2, 0.1, 0.15]), atol=1e-6)
    # The hook is opt-in: a default recording has no tool path.
    plain = recording.write_rrd(result, tmp_path / "plain.rrd")
    server = rr.server.Server(host="127.0.0.1", datasets={"plain": [plain]})
    try:
        paths = {str(getattr(c, "entity_path", "")) for c in server.client().get_dataset("plain").schema()}
    finally:
        server.shutdown()
    assert "/world/gantry/target" in paths and "/world/gantry/tool_path" not in paths


def test_axis_at_rest_to_rounding_holds_with_full_bounds():
    """A velocity of 1e-18 m/s left by the integrator is not a move to stretch: the axis keeps scale 1, so it can
    still resist a load while the others move (by hand: its own T* is ~1e-9 s, far below T_sync)."""
    sp = plan_synchronized([X, Z], [(0.0, 0.0), (0.0, 1e-18)], [0.3, 0.0])
    assert sp.scales[1] == 1.0 and sp.own_times[1] < 1e-6 * sp.t_sync
    assert sp.arrival_times[1] == sp.own_times[1]


def test_synchronized_hold_rejects_a_load(tmp_path):
    """sync_demo with a 20 N push while x holds: x returns to its set-point with its full force."""
    from dataclasses import replace

    from tmc_mujoco import scenario as scen
    from tmc_mujoco.resources import scenarios_dir

    base = scen.load(scenarios_dir() / "sync_demo.toml")
    ref = base.axes["x"].reference
    hold_steps = [i for i in range(1, len(ref)) if ref[i][1] == ref[i - 1][1]]
    assert hold_steps, "sync_demo has a step where x keeps its set-point"
    t0 = base.axes["x"].reference[hold_steps[0]][0]
    sc = replace(base, disturbances=(scen.Disturbance("x", t0 + 0.5, t0 + 0.55, 20.0),))
    r = run(sc)
    x = r.axes["x"]
    mm = run_metrics(r)["x"][hold_steps[0]]
    assert mm.arrival_time is not None and abs(mm.final_error[0]) <= 1e-6
    k = int(round((t0 + 0.55) / r.control_period))
    assert np.abs(x.control[k : k + 100]).max() > 1.0  # it pushes back with real force


def test_simulate_summary_of_a_synchronized_scenario_plans_t_sync(tmp_path):
    """simulate on sync_demo: per move analytic_time is the common T_sync (independently: the max of the axes'
    own T* from the same states), own_time each axis's own T*, and every moving axis arrives within 2 ticks."""
    out = tmp_path / "s.json"
    assert cli.main(["simulate", "--scenario", "sync_demo", "--no-rrd", "--summary", str(out)]) == 0
    data = json.loads(out.read_text())
    axes = data["axes"]
    n_moves = len(axes["x"]["moves"])
    for k in range(n_moves):
        moves = [axes[n]["moves"][k] for n in gantry.GANTRY_AXES]
        # each axis's own T* planned here from the summary's model and move, not read from the summary
        for n, mv in zip(gantry.GANTRY_AXES, moves, strict=True):
            ax = axes[n]
            limits = {"v_max": ax["v_max"] if ax["v_max"] is not None else math.inf, "coulomb": ax["coulomb"]}
            own = AxisModel(ax["a"], ax["b"], ax["u_max"], ax["u_min"], **limits).plan(
                tuple(mv["x0"]), mv["target"]).duration
            assert mv["own_time"] == pytest.approx(own, rel=1e-12, abs=1e-15), (n, k)
            mv["own_time"] = own
        t_sync = max(mv["own_time"] for mv in moves)
        for mv in moves:
            if mv["own_time"] <= sync.HOLD_FRACTION * t_sync:
                assert mv["analytic_time"] == mv["own_time"]
                continue
            assert mv["analytic_time"] == pytest.approx(t_sync, rel=1e-12)
            assert 0.0 <= mv["arrival_time"] - mv["analytic_time"] <= 2 * data["control_period"] + 1e-12


@pytest.mark.parametrize("mode", ["callback", "batched"])
def test_move_whose_short_axis_friction_keeps_from_slowing_waits_and_arrives_together(tmp_path, mode):
    """(0,0,0) -> (0.1, 0.4, -0.05) on the frictional gantry: z cannot be slowed to T_sync by scaling its bounds
    (its weak upward bound must beat the friction), so it waits at rest and then moves; every axis arrives within
    2 ticks of T_sync (the slowest own T*, planned here from the summary's models)."""
    out = tmp_path / "s.json"
    assert cli.main(["move", "0.1", "0.4", "-0.05", "--no-rrd", "--mode", mode, "--summary", str(out)]) == 0
    data = json.loads(out.read_text())
    own = {}
    for n, ax in data["axes"].items():
        model = AxisModel(ax["a"], ax["b"], ax["u_max"], ax["u_min"], coulomb=ax["coulomb"],
                          v_max=math.inf if ax["v_max"] is None else ax["v_max"])
        own[n] = model.plan((0.0, 0.0), [0.1, 0.4, -0.05]["xyz".index(n)]).duration
    t_sync = max(own.values())
    assert own["z"] < 0.3 * t_sync
    for n, ax in data["axes"].items():
        mv = ax["moves"][0]
        assert 0.0 <= mv["arrival_time"] - t_sync <= 2 * data["control_period"] + 1e-12, n
        assert abs(mv["final_error"][0]) <= 1e-9 and mv["switches"] <= 2, n


def test_a_synchronized_moves_executed_plan_is_the_one_the_axes_ran():
    """What the recording and the figures draw (switch point, switch time, curve) for a synchronized move is its
    executed plan (scaled bounds, after any wait): its switch falls within a tick of the measured input's first sign
    change, which the own full-bound plan's does not for a scaled axis."""
    from tmc_mujoco.apps.move import move_scenario
    from tmc_mujoco.sim.run import run

    for goal in ((0.3, -0.2, 0.15), (0.1, 0.4, -0.05)):
        res = run(move_scenario((0.0, 0.0, 0.0), goal, 0.7))
        h = res.control_period
        scaled_or_delayed = 0
        for name, trace in res.axes.items():
            mv = trace.moves[0]
            u = np.asarray(trace.control)
            first = int(np.flatnonzero(u[1:] * u[:-1] < 0.0)[0]) + 1  # the tick the input changes sign
            t_switch = mv.t_start + mv.delay + mv.executed.switch_time
            assert abs(res.time[first] - t_switch) <= 1.5 * h, (goal, name)
            if mv.sync_plan is not None or mv.delay:
                scaled_or_delayed += 1
                assert abs(res.time[first] - (mv.t_start + mv.plan.switch_time)) > 5 * h, (goal, name)
        assert scaled_or_delayed >= 1
