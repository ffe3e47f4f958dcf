"""``tmc-mujoco move`` and ``simulate`` on a synchronized scenario: the summary's T_sync, scales and arrival times
against plans made here from the summary's own models, the refusals outside the workspace, the tool path recorded.
"""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from tmc_mujoco import AxisModel, cli
from tmc_mujoco.apps import gantry
from tmc_mujoco.apps import move as move_app
from tmc_mujoco.core import sync
from tmc_mujoco.core.sync import plan_synchronized
from tmc_mujoco.resources import models_dir
from tmc_mujoco.sim.model import identify_axes, load_model
from tmc_mujoco.sim.run import run


@pytest.fixture(scope="module")
def gantry_ids():
    return identify_axes(load_model(models_dir() / "cartesian3.xml"), {n: n for n in gantry.GANTRY_AXES})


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
