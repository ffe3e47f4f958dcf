"""recording.write_rrd end to end: a file `rerun rrd verify` accepts, a real MuJoCo run recorded and read back,
atomic writes, and inputs checked before anything is written."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from readback import assert_poses_match, compose_world_poses, read, schema_paths

from tmc_mujoco import metrics as metrics_module
from tmc_mujoco import scenario
from tmc_mujoco.metrics import run_metrics
from tmc_mujoco.resources import scenarios_dir
from tmc_mujoco.sim import run as sim
from tmc_mujoco.viz import recording, world
from tmc_mujoco.viz.entities import decimated_indices


def test_rrd_verify_accepts_file(rrd):
    rerun_bin = Path(sys.executable).parent / "rerun"
    proc = subprocess.run([str(rerun_bin), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert not list(rrd.parent.glob("*.tmp"))


# --- a real run -------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def gantry(tmp_path_factory):
    """The bundled demo scenario (all its moves: x 3, y 3, z 4), simulated in MuJoCo, recorded and served."""
    sc = dataclasses.replace(scenario.load(scenarios_dir() / "gantry.toml"), duration=10.0)
    result = sim.run(sc)
    path = recording.write_rrd(result, tmp_path_factory.mktemp("gantry") / "gantry.rrd")
    server = rr.server.Server(host="127.0.0.1", datasets={"gantry": [path]})
    try:
        yield result, server.client().get_dataset("gantry")
    finally:
        server.shutdown()


def test_real_run_has_every_documented_entity(gantry):
    result, dataset = gantry
    paths = schema_paths(dataset)
    assert [len(result.axes[a].moves) for a in "xyz"] == [3, 3, 4]
    expected = {
        "/world/gantry/target",
        "/world/gantry/frame",
        "/world/gantry/frame/x_carriage",
        "/world/gantry/frame/x_carriage/y_carriage",
        "/world/gantry/frame/x_carriage/y_carriage/z_carriage",
        "/world/gantry/frame/rail_p",
        "/world/gantry/frame/x_carriage/y_carriage/z_carriage/tool",
    }
    expected |= {"/" + e for e in world.geom_entities(result)}
    n_switch = 0
    for name, trace in result.axes.items():
        expected |= {
            f"/plots/{name}/{s}" for s in ("position", "reference", "velocity", "control", "switching_function")
        }
        expected |= {f"/phase/{name}/state", f"/phase/{name}/trajectory", f"/events/{name}"}
        for move in trace.moves:
            assert move.plan is not None
            expected |= {f"/phase/{name}/{w}/move_{move.index}" for w in ("switching_curve", "switch_point", "target")}
            if 0.0 < move.plan.switch_time < move.plan.duration:
                n_switch += 1
                _, sw = read(dataset, f"/phase/{name}/switch_point/move_{move.index}", "Points2D:positions")
                np.testing.assert_array_equal(np.asarray(sw[0][0]), np.float32(move.plan.switch_state))
    assert n_switch >= 8  # every real move but the zero-length first z move switches
    assert expected <= paths, sorted(expected - paths)
    assert not any(p.startswith("/world/gantry/world") for p in paths)
    # Each axis's events name every move.
    for name, trace in result.axes.items():
        _, texts = read(dataset, f"/events/{name}", "TextLog:text")
        for move in trace.moves:
            # The dataframe reader keeps one row per time: z move 0 (already at its target) starts and arrives at
            # t = 0 and only the arrival is read back.
            what = "start" if move.plan.duration > 0 else "arrived"
            assert any(str(m).startswith(f"{name} move {move.index} {what}") for row in texts for m in row)


def test_real_run_signals_and_poses_match_the_result(gantry):
    result, dataset = gantry
    every = decimated_indices(result.time.size, 1)
    sampled = every[::997]
    for name, trace in result.axes.items():
        t, values = read(dataset, f"/plots/{name}/position", "Scalars:scalars")
        np.testing.assert_allclose(t, result.time, atol=1e-9)
        np.testing.assert_array_equal(np.array([v[0] for v in values])[sampled], trace.position[sampled])
        t, pts = read(dataset, f"/phase/{name}/trajectory", "Points2D:positions")
        np.testing.assert_allclose(t, result.time, atol=1e-9)
        got = np.array([np.asarray(pts[i][0]) for i in sampled], dtype=np.float32)
        want = np.stack([trace.position[sampled], trace.velocity[sampled]], axis=-1).astype(np.float32)
        np.testing.assert_array_equal(got, want)
    entities = tuple("/" + e for e in world.body_entities(result))
    t, _ = read(dataset, entities[-1], "Transform3D:translation")
    t_query = t[::53]
    pos, rot = compose_world_poses(dataset, result, entities, t_query)
    assert_poses_match(result, t_query, pos, rot)
    # The carriages move in the recording, not only in the result.
    assert np.ptp(pos[:, -1], axis=0).min() > 0.1


# --- atomic writes -----------------------------------------------------------------------------------------------
def _fail(*args, **kwargs):
    raise RuntimeError("injected failure")


def test_failing_write_leaves_no_file(result, tmp_path, monkeypatch):
    monkeypatch.setattr(recording, "log_world", _fail)
    with pytest.raises(RuntimeError, match="injected"):
        recording.write_rrd(result, tmp_path / "out.rrd")
    assert list(tmp_path.iterdir()) == []


def test_failing_write_keeps_existing_file(result, tmp_path, monkeypatch):
    path = tmp_path / "out.rrd"
    recording.write_rrd(result, path, decimate=50)
    before = path.read_bytes()
    monkeypatch.setattr(recording, "log_events", _fail)
    with pytest.raises(RuntimeError, match="injected"):
        recording.write_rrd(result, path, decimate=7)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["out.rrd"]
    # A successful write replaces it with a complete new file.
    monkeypatch.undo()
    recording.write_rrd(result, path, decimate=7)
    assert path.read_bytes() != before
    assert [p.name for p in tmp_path.iterdir()] == ["out.rrd"]


def test_decimate_validated(result, tmp_path):
    with pytest.raises(ValueError, match="decimate"):
        recording.write_rrd(result, tmp_path / "out.rrd", decimate=0)
    assert list(tmp_path.iterdir()) == []


# --- inputs --------------------------------------------------------------------------------------------------------
def test_given_metrics_are_shown_not_recomputed(result, tmp_path, monkeypatch):
    """The events carry the caller's arrival times as they are; no metrics are computed when they are given."""
    given = run_metrics(result)
    shift = 0.123  # [s]: an arrival no measurement of this run would give
    given["x"][0] = dataclasses.replace(given["x"][0], arrival_time=given["x"][0].arrival_time + shift)
    monkeypatch.setattr(recording, "run_metrics", _fail)
    monkeypatch.setattr(metrics_module, "move_metrics", _fail)
    path = recording.write_rrd(result, tmp_path / "m.rrd", decimate=500, metrics=given)
    server = rr.server.Server(host="127.0.0.1", datasets={"m": [path]})
    try:
        t, texts = read(server.client().get_dataset("m"), "/events/x", "TextLog:text")
    finally:
        server.shutdown()
    move = result.axes["x"].moves[0]
    arrived = [ti for ti, s in zip(t, texts, strict=True) if str(s[0]).startswith("x move 0 arrived")]
    assert arrived == [pytest.approx(move.t_start + given["x"][0].arrival_time, abs=1e-9)]


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda m: {"x": m["x"]}, r"metrics has no axis 'z'; axes in metrics: x"),
        (lambda m: {**m, "z": m["z"][:1]}, r"metrics of axis 'z' have 1 moves, not moves \[1\]"),
    ],
)
def test_incomplete_metrics_are_an_error_before_any_file(result, tmp_path, change, match):
    with pytest.raises(ValueError, match=match):
        recording.write_rrd(result, tmp_path / "out.rrd", metrics=change(run_metrics(result)))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("frames", "match"),
    [
        ((np.zeros(2), np.zeros((3, 4, 4, 3), dtype=np.uint8)), r"shapes \(2,\) and \(3, 4, 4, 3\)"),
        ((np.zeros(3), np.zeros((3, 4, 4), dtype=np.uint8)), r"images \(K, H, W, 3\)"),
        ((np.zeros(3), np.zeros((3, 4, 4, 3))), "uint8 RGB, got dtype float64"),
    ],
)
def test_bad_camera_frames_are_an_error_before_any_file(result, tmp_path, frames, match):
    with pytest.raises(ValueError, match=match):
        recording.write_rrd(result, tmp_path / "out.rrd", camera_frames=frames)
    assert list(tmp_path.iterdir()) == []
