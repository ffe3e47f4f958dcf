"""The gantry simulation: exact sampled control in MuJoCo against the analytic times, and its error paths."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from tmc_mujoco import scenario as scen
from tmc_mujoco.cli import main
from tmc_mujoco.errors import RunFailed, ScenarioError
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.resources import models_dir, scenarios_dir
from tmc_mujoco.sim.run import run

REPO = Path(__file__).resolve().parents[2]


def check_exact(result, max_late_ticks=2.0):
    """Every move arrives within 2 control periods of T*, final error <= 1e-9 (scale), <= 2 switches, none after."""
    h = result.control_period
    for name, mms in run_metrics(result).items():
        for mm in mms:
            assert mm.analytic_time is not None, (name, mm)
            assert mm.arrival_time is not None, (name, mm)
            late = mm.arrival_time - mm.analytic_time
            # A sampled law cannot beat the continuous optimum; allow the tick rounding of the first sample only.
            assert -1e-9 <= late <= max_late_ticks * h + 1e-12, (name, mm.index, late / h)
            scale = max(1.0, abs(mm.target), abs(mm.x0[0]), abs(mm.x0[1]))
            assert abs(mm.final_error[0]) <= 1e-9 * scale, (name, mm)
            assert abs(mm.final_error[1]) <= 1e-9 * scale, (name, mm)
            assert mm.switches <= 2, (name, mm)
            assert mm.switches_after == 0, (name, mm)
            check_peaks(result.axes[name], result.axes[name].moves[mm.index], mm, h)


def check_peaks(trace, move, mm, h):
    """The peaks the summary reports, from the plan the move tracks: a move that starts at its target at rest holds
    (input 0, position the target); one from rest moves one way and stops, so its peak is its target; one that starts
    moving overshoots as its continuous plan does (the largest position of the plan on a fine grid). The sampled law
    leaves the continuous plan within a tick, so both hold to a tick's motion at the axis's largest acceleration,
    ``(|b|*max|u| + |a|*max|v|)*h^2`` (measured: 42 nm on the bundled gantry's y, 1.4 um on a random z). And a
    bang-bang law on its plant rides the bounds of its bang arcs."""
    plan, m = move.plan, trace.model
    if move.x0 == (move.target, 0.0):
        assert mm.peak_control == 0.0 and mm.peak_output == move.target
        return
    tick = (abs(m.b) * max(m.u_max, -m.u_min) + abs(m.a) * float(np.abs(trace.velocity).max())) * h * h
    if move.x0[1] == 0.0:
        extreme = move.target
    else:
        xs = plan.state_at(np.linspace(0.0, plan.duration, 20001))[:, 0]
        extreme = xs.max() if move.target >= move.x0[0] else xs.min()
    assert mm.peak_output == pytest.approx(extreme, abs=tick), (trace.name, mm, tick)
    bangs = {a.u for a in plan.arcs if a.kind in ("bang", "final")}
    assert mm.peak_control == pytest.approx(max(abs(u) for u in bangs), rel=1e-9), (trace.name, mm)


@pytest.mark.parametrize("name", ["gantry", "paper"])
def test_bundled_scenarios_arrive_at_the_analytic_times(name):
    result = run(scen.load(scenarios_dir() / f"{name}.toml"))
    check_exact(result)


def test_gantry_vertical_axis_uses_asymmetric_bounds_and_moves_both_ways():
    result = run(scen.load(scenarios_dir() / "gantry.toml"))
    z = result.axes["z"]
    assert z.model.u_max < -z.model.u_min  # lifting has less authority than lowering
    targets = [mv.target - mv.x0[0] for mv in z.moves]
    assert any(d > 0 for d in targets) and any(d < 0 for d in targets)
    # the actuator force is the controller input plus the gravity hold
    k = 1500
    assert result.ctrl[k][2] == pytest.approx(z.control[k] + z.u_hold, abs=1e-12)


def _random_model(rng, path: Path, n_axes: int):
    """A gantry-like chain of perpendicular slide joints with random masses, damping and limits."""
    axes = "xyz"[:n_axes]
    dirs = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}
    body = ""
    actuators = ""
    masses = rng.uniform(0.5, 20.0, n_axes)
    for i, ax in enumerate(axes):
        damping = rng.uniform(0.1, 3.0) * masses[i:].sum()
        limit = rng.uniform(5.0, 80.0) * masses[i:].sum() ** 0.5
        if ax == "z":
            limit = max(limit, 1.6 * masses[i:].sum() * 9.81)
        body += (f'<body name="b{ax}" pos="0 0 0"><joint name="{ax}" type="slide" axis="{dirs[ax]}" range="-1 1" '
                 f'damping="{damping}" armature="{rng.uniform(0, 0.1)}"/>'
                 f'<geom type="box" size="0.05 0.05 0.05" mass="{masses[i]}" contype="0" conaffinity="0"/>')
        lo = -limit * rng.uniform(0.5, 1.0)
        actuators += f'<motor joint="{ax}" gear="1" ctrlrange="{lo} {limit}"/>'
    body += "</body>" * n_axes
    xml = (f'<mujoco><compiler autolimits="true"/><option timestep="0.001" integrator="RK4"/>'
           f'<worldbody>{body}</worldbody><actuator>{actuators}</actuator>'
           f'<keyframe><key name="home"/></keyframe></mujoco>')
    path.write_text(xml)
    return axes


@pytest.mark.parametrize("seed", range(24))
def test_random_gantries_arrive_at_the_analytic_times(tmp_path, seed):
    from tmc_mujoco.sim.model import identify_axes, load_model

    rng = np.random.default_rng(seed)
    n_axes = int(rng.integers(1, 4))
    axes = _random_model(rng, tmp_path / "m.xml", n_axes)
    ids = identify_axes(load_model(tmp_path / "m.xml"), list(axes))
    period = 0.001 * int(rng.choice([1, 1, 2, 5]))
    init = {ax: (float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.3, 0.3))) for ax in axes}
    tgt = {ax: (float(rng.uniform(-0.8, 0.8)), float(rng.uniform(-0.8, 0.8))) for ax in axes}
    # Step times from the exact plans, so every move has time to arrive and rest.
    t_step = max(ids[ax].model.plan(init[ax], tgt[ax][0]).duration for ax in axes) + 0.2
    t_step = period * np.ceil(t_step / period)
    t_end = t_step + max(ids[ax].model.plan((tgt[ax][0], 0.0), tgt[ax][1]).duration for ax in axes) + 0.2
    spec = {"model": "m.xml", "duration": float(t_end), "control_period": period, "axes": {}}
    for ax in axes:
        spec["axes"][ax] = {"initial": list(init[ax]), "reference": [[0.0, tgt[ax][0]], [float(t_step), tgt[ax][1]]]}
    check_exact(run(scen.from_dict(spec, tmp_path, source="random")))


@pytest.mark.parametrize("mode", ["callback", "batched"])
def test_a_foreign_callback_is_set_aside_and_restored_after_a_run_and_a_failing_run(monkeypatch, mode):
    """MuJoCo's control callback is process-global: a run neither calls one installed before it nor loses it."""
    calls = []

    def foreign(m, d):
        calls.append(1)

    short = {"duration": 0.05, "axes": {"x": {"initial": [0.0, 0.0], "reference": [[0.0, 1.0]]}}}
    sc = scen.from_dict({"model": str(models_dir() / "paper_axis.xml"), **short})
    mujoco.set_mjcb_control(foreign)
    try:
        run(sc, mode=mode)
        assert calls == [] and mujoco.get_mjcb_control() is foreign

        from tmc_mujoco.control.exact import ExactSampled

        def boom(self, x1, x2):
            raise RuntimeError("controller failed")

        monkeypatch.setattr(ExactSampled, "__call__", boom)
        with pytest.raises(RuntimeError, match="controller failed"):
            run(sc, mode=mode)
        assert calls == [] and mujoco.get_mjcb_control() is foreign
    finally:
        mujoco.set_mjcb_control(None)


def test_control_is_latched_per_tick_not_per_rk4_stage():
    """With a 5 ms period the input is constant over 5 steps of 4 RK4 stages each, and the sampled state is the
    state at the tick (checked against the closed-form zero-order-hold transition of the axis)."""
    sc = scen.load(scenarios_dir() / "paper.toml")
    sc = scen.from_dict({"model": str(sc.model), "duration": 0.5, "control_period": 0.005, "controller": "lqr",
                         "axes": {"x": {"initial": [0.0, 0.0], "reference": [[0.0, 0.5]]}}})
    r = run(sc)
    ax = r.axes["x"]
    from tmc_mujoco.core.arcs import arc

    for k in range(0, len(r.time) - 1, 7):
        x, v = arc(ax.model.a, ax.model.b * ax.control[k], ax.position[k], ax.velocity[k], 0.005)
        assert x == pytest.approx(ax.position[k + 1], abs=1e-12)
        assert v == pytest.approx(ax.velocity[k + 1], abs=1e-12)


def test_paper_law_chatters_and_that_is_measured_not_hidden():
    result = run(scen.load(scenarios_dir() / "paper.toml"), controller="paper")
    mm = run_metrics(result)["x"][0]
    assert mm.switches > 100  # a sign flip nearly every tick along the curve
    assert mm.arrival_time is None  # it never settles within 1e-6 of the target


@pytest.mark.parametrize("mode", ["callback", "batched"])
@pytest.mark.parametrize("amplitude", [-2.0, 2.0])
def test_disturbance_is_an_external_load_the_actuator_limits_do_not_clip(mode, amplitude):
    """During a pulse the axis follows the closed-form arc under b*(u + d), even while u sits at a bound: a
    same-sign pulse on a saturated actuator still acts (the paper's "torque disturbance", additive on u). The paper's
    bang-bang law keeps the actuator on a bound (the exact law would plan around the load it measures)."""
    from tmc_mujoco.core.arcs import arc

    sc = scen.load(scenarios_dir() / "paper.toml")
    sc = scen.from_dict({"model": str(sc.model), "duration": 1.0, "controller": "paper",
                         "axes": {"x": {"initial": [0.0, 0.0], "reference": [[0.0, 1.5]]}},
                         "disturbances": [{"axis": "x", "start": 0.2, "stop": 0.3, "amplitude": amplitude}]})
    r = run(sc, mode=mode)
    ax = r.axes["x"]
    assert np.all(ax.disturbance[200:300] == amplitude) and not ax.disturbance[:200].any()
    assert not ax.disturbance[300:].any()
    assert np.all(np.abs(ax.control[200:300]) == 3.0)  # the actuator is saturated during the pulse
    assert np.all(r.ctrl[200:300, 0] == ax.control[200:300])  # the actuator's input excludes the load
    for k in range(200, 300):
        x, v = arc(ax.model.a, ax.model.b * (ax.control[k] + amplitude), ax.position[k], ax.velocity[k], 1e-3)
        assert x == pytest.approx(ax.position[k + 1], abs=1e-12)
        assert v == pytest.approx(ax.velocity[k + 1], abs=1e-12)


def test_mismatch_scales_the_controllers_model_only():
    """+20% on a and b inside the controller: the plant (and the recorded model) is unchanged, the controller's
    first switch moves, and the exact law still reaches the target by re-planning."""
    sc = scen.load(scenarios_dir() / "paper.toml")
    base = {"model": str(sc.model), "duration": 8.0, "axes": {"x": {"initial": [-3.0, 5.0], "reference": [[0.0, 2.0]]}}}
    nominal = run(scen.from_dict(base))
    mism = run(scen.from_dict({**base, "mismatch": {"a": 1.2, "b": 1.2}}))
    assert mism.axes["x"].model == nominal.axes["x"].model == scen_model_paper()
    u_n, u_m = nominal.axes["x"].control, mism.axes["x"].control
    first_switch = [int(np.flatnonzero(np.sign(u) != np.sign(u[0]))[0]) for u in (u_n, u_m)]
    assert first_switch[0] != first_switch[1]
    mm = run_metrics(mism)["x"][0]
    assert mm.arrival_time is not None and abs(mm.final_error[0]) <= 1e-6  # within the arrival tolerance


def scen_model_paper():
    from tmc_mujoco import AxisModel

    return AxisModel(1.0, 2.0, 3.0, -3.0)  # models/paper_axis.xml, by its README's hand computation


# --- the command line ------------------------------------------------------------------------------------------------


def _cli(args, cwd, capsys=None):
    proc = subprocess.run([sys.executable, "-m", "tmc_mujoco.cli", *args], cwd=cwd, capture_output=True, text=True,
                          env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    return proc


def test_simulate_cli_writes_summary_with_schema(tmp_path):
    out = tmp_path / "s.json"
    proc = _cli(["simulate", "--scenario", "paper", "--no-rrd", "--summary", str(out)], tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out.read_text())
    for key in ("scenario", "model", "controller", "timestep", "control_period", "duration", "axes"):
        assert key in data
    x = data["axes"]["x"]
    assert (x["a"], x["b"], x["u_min"], x["u_max"]) == (1.0, 2.0, -3.0, 3.0)
    mv = x["moves"][0]
    for key in ("t_start", "x0", "target", "analytic_time", "arrival_time", "final_error", "switches",
                "peak_output", "peak_control"):
        assert key in mv
    assert mv["x0"] == [-3.0, 5.0] and mv["target"] == 2.0
    # the values, not only the keys: T* of the paper's example from the 60-digit reference of tests/decimal_ref.py
    # (x1 - target = -5, x2 = 5, A = +-6, a = 1), the exact law arriving within two ticks of it, at rest
    from decimal_ref import min_time

    t_ref = float(min_time(1.0, 6.0, -6.0, -5.0, 5.0))
    assert (data["scenario"], data["controller"], data["control_period"], data["duration"]) == ("paper", "exact",
                                                                                                0.001, 20.0)
    assert mv["analytic_time"] == pytest.approx(t_ref, rel=1e-13)
    assert 0.0 <= mv["arrival_time"] - t_ref <= 2 * 0.001 + 1e-12
    assert max(map(abs, mv["final_error"])) <= 1e-9 and mv["switches"] <= 2
    assert "T*" in proc.stdout


def test_script_is_the_same_code_path(tmp_path):
    out = tmp_path / "s.json"
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "simulate_headless.py"), "--scenario", "paper",
                           "--no-rrd", "--summary", str(out)], cwd=tmp_path, capture_output=True, text=True,
                          env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    assert json.loads(out.read_text())["scenario"] == "paper"


BAD = {
    "unknown joint": ('[axes.x]\njoint = "q"\nreference = [[0.0, 0.1]]\n', r"joint 'q' not found; joints: x, y, z"),
    "outside range": ('[axes.x]\njoint = "x"\nreference = [[0.0, 0.9]]\n', r"axes\.x\.reference\[0\].*range"),
    "period": ('control_period = 0.0025\n[axes.x]\njoint = "x"\nreference = [[0.0, 0.1]]\n',
               r"control_period.*not a multiple"),
    "unknown key": ('colour = 3\n[axes.x]\njoint = "x"\nreference = [[0.0, 0.1]]\n', r"colour: unknown key"),
    "wrong type": ('[axes.x]\njoint = "x"\ninitial = "zero"\nreference = [[0.0, 0.1]]\n', r"axes\.x\.initial"),
    "malformed": ('[axes.x\n', r"malformed TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scenarios_fail_with_one_line_and_write_nothing(tmp_path, case):
    body, pattern = BAD[case]
    model = models_dir() / "cartesian3.xml"
    (tmp_path / "bad.toml").write_text(f'model = "{model}"\nduration = 2.0\n' + body)
    out = tmp_path / "out"
    proc = _cli(["simulate", "bad.toml", "--rrd", str(out / "r.rrd"), "--summary", str(out / "s.json")], tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    import re

    assert re.search(pattern, lines[0]), lines[0]
    assert "Traceback" not in proc.stderr
    assert not out.exists()  # not even the folder the outputs would have gone to


def test_unstable_axis_initial_velocity_outside_band_is_refused(tmp_path):
    model = models_dir() / "paper_axis.xml"
    (tmp_path / "bad.toml").write_text(f'model = "{model}"\nduration = 2.0\n[axes.x]\ninitial = [0.0, 7.0]\n'
                                       'reference = [[0.0, 1.0]]\n')
    with pytest.raises(ScenarioError, match=r"axes\.x\.initial\[1\].*feasible band \(-6\.0, 6\.0\)"):
        run(scen.load(tmp_path / "bad.toml"))
    assert main(["simulate", str(tmp_path / "bad.toml"), "--no-rrd", "--summary", str(tmp_path / "s.json")]) == 2
    assert not (tmp_path / "s.json").exists()


def test_unknown_bundled_scenario_lists_the_bundled_ones(capsys):
    assert main(["simulate", "--scenario", "nope", "--no-rrd"]) == 2
    err = capsys.readouterr().err.strip()
    assert "nope" in err and "gantry" in err and "paper" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("name", ["gantry", "paper"])
def test_batched_mode_reproduces_the_callback_run(name):
    """Stepping held-input stretches in C gives the per-tick callback run (bitwise on the bundled scenarios)."""
    sc = scen.load(scenarios_dir() / f"{name}.toml")
    a = run(sc, mode="callback")
    b = run(sc, mode="batched")
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)
    for ax in a.axes:
        np.testing.assert_array_equal(a.axes[ax].control, b.axes[ax].control)
        np.testing.assert_array_equal(a.axes[ax].switching, b.axes[ax].switching)


def test_batched_mode_with_load_mismatch_and_joint_limit_is_bitwise_the_callback_run():
    """Where the plant leaves the controllers' prediction (model error, a load pushing a carriage into its joint
    limit) promises are refused and ticks computed: the same run, up to the same failure where y reaches its
    limit."""
    sc = scen.load(scenarios_dir() / "gantry.toml")
    spec = {"model": str(sc.model), "duration": 3.0, "mismatch": {"a": 1.2, "b": 0.9},
            "disturbances": [{"axis": "x", "start": 0.3, "stop": 0.4, "amplitude": 5.0},
                             {"axis": "y", "start": 1.6, "stop": 2.6, "amplitude": -400.0}],
            "axes": {n: {"initial": list(s.initial), "reference": [[0.0, s.reference[0][1]], [1.5, 0.05]]}
                     for n, s in sc.axes.items()}}
    s2 = scen.from_dict(spec)
    failures = []
    for mode in ("callback", "batched"):
        with pytest.raises(RunFailed, match=r"axis 'y' \(joint 'y'\) reached its joint limit at -0.4") as exc:
            run(s2, mode=mode)
        failures.append(str(exc.value))
    assert failures[0] == failures[1]  # the same step, the same position to the printed digits


def test_unknown_mode_is_refused():
    with pytest.raises(ScenarioError, match="unknown simulation mode 'fast'; modes: callback, batched"):
        run(scen.load(scenarios_dir() / "paper.toml"), mode="fast")
