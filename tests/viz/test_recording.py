"""recording.write_rrd: entity layout, exact round trip, switching curves on s = 0, the frame tree, atomic writes.

The recording is read back through a local Rerun server (``rerun.dataframe`` is gone in 0.41; the server needs
datafusion from ``rerun-sdk[catalog]``, in the test extra). Body poses are checked against scipy's rotations, not
the recording's own quaternion code.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from scipy.spatial.transform import Rotation

from tmc_mujoco import scenario
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.metrics import move_metrics
from tmc_mujoco.resources import scenarios_dir
from tmc_mujoco.result import AxisTrace, GeomInfo, Move, RunResult
from tmc_mujoco.sim import run as sim
from tmc_mujoco.viz import recording

DT = 1e-3  # control period [s]
T_END = 2.0  # run length [s]
DECIMATE = 3
# MuJoCo w-x-y-z: 90 deg about z, to check the conversion to Rerun's x-y-z-w.
QUAT_Z90 = (np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4))
# A fixed frame tilted 30 deg about x (w-x-y-z), so that local poses need the rotation, not just a subtraction.
QUAT_X30 = (np.cos(np.pi / 12), np.sin(np.pi / 12), 0.0, 0.0)
FRAME_POS = np.array([0.0, 0.0, 0.2])
HOME = np.array([0.1, 0.0, 0.5])  # tool position [m] at zero joint positions
# Bodies: world (root) -> frame (fixed) -> x_carriage -> z_tool; entity paths follow the tree.
BODIES = ("world", "frame", "x_carriage", "z_tool")
PARENTS = (-1, 0, 1, 2)
ENTITIES = (
    "/world/gantry",
    "/world/gantry/frame",
    "/world/gantry/frame/x_carriage",
    "/world/gantry/frame/x_carriage/z_tool",
)


def _trace(name: str, model: AxisModel, targets: list[float], time: np.ndarray) -> AxisTrace:
    """Signals of an axis that follows the exact plans, move by move, switching targets at equal intervals."""
    n = time.size
    pos, vel, ctrl, ref = (np.zeros(n) for _ in range(4))
    bounds = np.linspace(0.0, T_END, len(targets) + 1)
    moves, x0 = [], (0.0, 0.0)
    for k, target in enumerate(targets):
        t0, t1 = bounds[k], bounds[k + 1]
        plan = model.plan(x0, target)
        # Later moves overwrite the tick at t0: the new set-point is commanded from that tick on.
        sel = (time >= t0 - 1e-12) & (time <= t1 + 1e-12)
        state = plan.state_at(time[sel] - t0)
        pos[sel], vel[sel] = state[:, 0], state[:, 1]
        ctrl[sel] = plan.control_at(time[sel] - t0)
        ref[sel] = target
        moves.append(Move(k, float(t0), float(t1), x0, target, plan))
        x0 = tuple(float(x) for x in plan.state_at(t1 - t0))
    s = model.switching_function(pos, vel, ref)
    return AxisTrace(name, f"{name}_slide", model, 0.0, pos, vel, ctrl, np.zeros(n), ref, s, tuple(moves))


def make_result() -> RunResult:
    time = np.round(np.arange(0.0, T_END + DT / 2, DT), 12)
    axes = {
        "x": _trace("x", AxisModel(-2.0, 0.1, 40.0), [0.3, -0.1], time),
        "z": _trace("z", AxisModel(-1.5, 0.3, 20.0, -10.0), [0.2, 0.05], time),
    }
    n = time.size
    x, z = axes["x"].position, axes["z"].position
    body_pos = np.zeros((n, 4, 3))
    body_pos[:, 1] = FRAME_POS
    body_pos[:, 2] = np.stack([x, np.zeros(n), np.full(n, 0.5)], axis=-1)
    body_pos[:, 3] = HOME + np.stack([x, np.zeros(n), z], axis=-1)
    body_quat = np.zeros((n, 4, 4))
    body_quat[:, 0] = body_quat[:, 2] = (1.0, 0.0, 0.0, 0.0)
    body_quat[:, 1] = QUAT_X30
    body_quat[:, 3] = QUAT_Z90
    geoms = (
        GeomInfo("world", "base", "box", (1.0, 0.1, 0.02), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.5, 0.5, 0.5, 1.0)),
        GeomInfo(
            "x_carriage", "x_box", "box", (0.1, 0.2, 0.05), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.2, 0.4, 0.8, 1.0)
        ),
        GeomInfo("z_tool", "", "box", (0.02, 0.02, 0.1), (0.0, 0.0, -0.1), QUAT_Z90, (0.8, 0.3, 0.2, 1.0)),
    )
    return RunResult(
        scenario="synthetic",
        model_path="none.xml",
        controller="exact",
        timestep=DT,
        control_period=DT,
        duration=T_END,
        time=time,
        qpos=np.stack([x, z], axis=-1),
        qvel=np.stack([axes["x"].velocity, axes["z"].velocity], axis=-1),
        ctrl=np.stack([axes["x"].control, axes["z"].control], axis=-1),
        axes=axes,
        body_names=BODIES,
        body_parents=PARENTS,
        body_pos=body_pos,
        body_quat=body_quat,
        geoms=geoms,
    )


@pytest.fixture(scope="module")
def result() -> RunResult:
    return make_result()


@pytest.fixture(scope="module")
def camera():
    times = np.array([0.0, 1.0, 2.0])
    images = np.zeros((3, 8, 12, 3), dtype=np.uint8)
    images[:, :, :, 0] = np.arange(3)[:, None, None] * 100
    return times, images


@pytest.fixture(scope="module")
def rrd(result, camera, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "run.rrd"
    assert recording.write_rrd(result, path, decimate=DECIMATE, camera_frames=camera) == path
    return path


@pytest.fixture(scope="module")
def dataset(rrd):
    server = rr.server.Server(host="127.0.0.1", datasets={"run": [rrd]})
    try:
        yield server.client().get_dataset("run")
    finally:
        server.shutdown()


def read(dataset, entity: str, component: str):
    """(times [s], values) of the rows where ``entity`` has ``component`` (latest-at filled rows are dropped)."""
    df = dataset.filter_contents([entity]).reader(index="sim_time").to_pandas()
    col = f"{entity}:{component}"
    assert col in df.columns, f"{col} not in {list(df.columns)}"
    df = df[df[col].notna()]
    t = df["sim_time"].to_numpy().astype("timedelta64[ns]").astype(np.int64) * 1e-9
    return t, list(df[col])


def schema_paths(dataset) -> set[str]:
    return {str(col.entity_path) for col in dataset.schema() if getattr(col, "entity_path", None) is not None}


def read_transforms(dataset, entity: str):
    """(times [s] or None if static, translations (K, 3), quaternions x-y-z-w (K, 4)) of a Transform3D entity."""
    t, trans = read(dataset, entity, "Transform3D:translation")
    if t.size:
        _, quats = read(dataset, entity, "Transform3D:quaternion")
        times = t
    else:  # a fixed body: one static transform
        df = dataset.filter_contents([entity]).reader(index=None).to_pandas()
        trans = [v for v in df[f"{entity}:Transform3D:translation"] if v is not None]
        quats = [v for v in df[f"{entity}:Transform3D:quaternion"] if v is not None]
        assert len(trans) == len(quats) == 1
        times = None
    return times, np.array([v[0] for v in trans], dtype=float), np.array([v[0] for v in quats], dtype=float)


def compose_world_poses(dataset, result: RunResult, entities, t_query):
    """World poses ((M, nbody, 3), Rotation per body) at ``t_query`` from the logged LOCAL transforms (latest-at).

    The root entity ``/world/gantry`` must carry no transform; each body's pose is its parent's pose times its own.
    """
    pos = np.zeros((len(t_query), len(entities), 3))
    rot = [Rotation.identity(len(t_query))] * len(entities)
    for b, entity in enumerate(entities):
        p = result.body_parents[b]
        if entity == "/world/gantry":
            assert p == -1
            for root in ("/world", "/world/gantry"):
                for index in ("sim_time", None):
                    df = dataset.filter_contents([root]).reader(index=index).to_pandas()
                    assert not [c for c in df.columns if "Transform3D" in c], df.columns
            continue
        times, trans, quats = read_transforms(dataset, entity)
        k = np.zeros(len(t_query), dtype=int) if times is None else np.searchsorted(times, t_query + 1e-9) - 1
        assert np.all(k >= 0)
        local_r = Rotation.from_quat(quats[k])  # scipy: x-y-z-w, like Rerun
        if p == -1:
            pos[:, b], rot[b] = trans[k], local_r
        else:
            pos[:, b] = pos[:, p] + rot[p].apply(trans[k])
            rot[b] = rot[p] * local_r
    return pos, rot


def assert_poses_match(result, t_query, pos, rot, *, atol=2e-6):
    ticks = np.round(np.asarray(t_query) / result.control_period).astype(int)
    np.testing.assert_allclose(result.time[ticks], t_query, atol=1e-9)
    for b in range(len(result.body_names)):
        np.testing.assert_allclose(
            pos[:, b], result.body_pos[ticks, b], rtol=0, atol=atol, err_msg=result.body_names[b]
        )
        want = Rotation.from_quat(np.asarray(result.body_quat)[ticks, b][:, [1, 2, 3, 0]])
        assert np.all((rot[b].inv() * want).magnitude() <= 1e-6), result.body_names[b]


def ulp32(x):
    x = np.abs(np.asarray(x, dtype=np.float32))
    return np.spacing(x).astype(float)


def s_bound(model: AxisModel, x1_32, x2_32):
    """Bound on |s| of a float32-rounded point of the curve: half an ulp in each coordinate times the slope of s.

    ``ds/dx1 = 1``, ``ds/dx2 = -dGamma/dv = -v/(a v + A)`` with the branch's acceleration; safety factor 2.
    """
    v = np.asarray(x2_32, dtype=float)
    acc = np.where(v < 0.0, model.acc_pos, model.acc_neg)
    slope = np.abs(v / (model.a * v + acc))
    return 2.0 * (ulp32(x1_32) / 2 + slope * ulp32(x2_32) / 2)


# --- tests -----------------------------------------------------------------------------------------------------
def test_rrd_verify_accepts_file(rrd):
    rerun_bin = Path(sys.executable).parent / "rerun"
    proc = subprocess.run([str(rerun_bin), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert not list(rrd.parent.glob("*.tmp"))


def test_entities_exist(dataset, result):
    paths = schema_paths(dataset)
    expected = {"/world/gantry/target", "/world/camera", *ENTITIES[1:]}
    # Geoms under their body's entity; the world body is world/gantry itself.
    expected |= {
        "/world/gantry/base",
        "/world/gantry/frame/x_carriage/x_box",
        "/world/gantry/frame/x_carriage/z_tool/geom_2",
    }
    for name, trace in result.axes.items():
        for signal in ("position", "reference", "velocity", "control", "switching_function"):
            expected.add(f"/plots/{name}/{signal}")
        expected |= {f"/phase/{name}/trajectory", f"/phase/{name}/state", f"/events/{name}"}
        for move in trace.moves:
            for what in ("switching_curve", "switch_point", "target"):
                expected.add(f"/phase/{name}/{what}/move_{move.index}")
    assert expected <= paths, sorted(expected - paths)
    # No flat world-pose bodies any more, and the world body is not an entity of its own.
    assert not {"/world/gantry/x_carriage", "/world/gantry/z_tool", "/world/gantry/world"} & paths


@pytest.mark.parametrize("axis", ["x", "z"])
def test_series_round_trip_exactly(dataset, result, axis):
    idx = recording.decimated_indices(result.time.size, DECIMATE)
    assert idx[-1] == result.time.size - 1
    trace = result.axes[axis]
    for signal in ("position", "velocity", "control", "reference"):
        t, values = read(dataset, f"/plots/{axis}/{signal}", "Scalars:scalars")
        got = np.array([v[0] for v in values], dtype=float)
        np.testing.assert_allclose(t, result.time[idx], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(got, getattr(trace, signal)[idx])


@pytest.mark.parametrize("axis", ["x", "z"])
def test_trajectory_grows_on_sim_time(dataset, result, axis):
    """phase/{axis}/trajectory: one (x1, x2) point per decimated tick, at that tick's sim_time (the path so far)."""
    trace = result.axes[axis]
    idx = recording.decimated_indices(result.time.size, DECIMATE)
    expect = np.stack([trace.position[idx], trace.velocity[idx]], axis=-1).astype(np.float32)
    for entity in ("trajectory", "state"):
        t, rows = read(dataset, f"/phase/{axis}/{entity}", "Points2D:positions")
        np.testing.assert_allclose(t, result.time[idx], rtol=0, atol=1e-9)
        assert all(len(r) == 1 for r in rows)  # one point per row: the state at that tick
        np.testing.assert_array_equal(np.array([np.asarray(r[0]) for r in rows], dtype=np.float32), expect)
    # Only points: no strip of the move's future path.
    df = dataset.filter_contents([f"/phase/{axis}/trajectory"]).reader(index=None).to_pandas()
    assert not [c for c in df.columns if "LineStrips2D" in c]


def test_blueprint_shows_trajectory_from_start_to_cursor(rrd, result):
    """The default blueprint gives each phase view's trajectory the visible time range (-inf, cursor] on sim_time."""
    ranges = recording.trajectory_time_range().ranges.as_arrow_array()
    assert ranges.to_pylist()[0]["timeline"] == "sim_time"
    bounds = ranges.field("range")
    start, end = bounds.field("start"), bounds.field("end")
    # Union type codes: 1 CursorRelative, 3 Infinite; the end is the cursor itself (offset 0 ns).
    assert start.type.field(start.type_codes[0].as_py()).name == "Infinite"
    assert end.type.field(end.type_codes[0].as_py()).name == "CursorRelative" and end[0].as_py() == 0
    rerun_bin = Path(sys.executable).parent / "rerun"
    out = subprocess.run([str(rerun_bin), "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=60).stdout
    for axis in result.axes:
        lines = [ln for ln in out.splitlines() if f"/ViewContents/overrides/phase/{axis}/trajectory/" in ln]
        assert len(lines) == 1 and "VisibleTimeRanges:ranges" in lines[0], lines
    assert "overrides/phase/x/state" not in out  # the state stays latest-at


@pytest.mark.parametrize("axis", ["x", "z"])
def test_switching_curves_and_switch_points_lie_on_s_zero(dataset, result, axis):
    trace = result.axes[axis]
    model = trace.model
    for move in trace.moves:
        t, strips = read(dataset, f"/phase/{axis}/switching_curve/move_{move.index}", "LineStrips2D:strips")
        assert t[0] == pytest.approx(move.t_start, abs=1e-9)
        branches = [np.array([np.asarray(p) for p in s], dtype=np.float32) for s in strips[0]]
        assert len(branches) == 2
        assert np.all(branches[0][:, 1] <= 0) and np.all(branches[1][:, 1] >= 0)
        pts = np.concatenate(branches)
        # The curve covers the velocities the move visits.
        mi = recording.move_indices(result.time, move)
        assert pts[:, 1].min() <= trace.velocity[mi].min() and pts[:, 1].max() >= trace.velocity[mi].max()
        x1, x2 = pts[:, 0].astype(float), pts[:, 1].astype(float)
        s = model.switching_function(x1, x2, move.target)
        bound = s_bound(model, pts[:, 0], pts[:, 1])
        assert np.all(np.abs(s) <= bound), np.max(np.abs(s) / bound)

        _, sw = read(dataset, f"/phase/{axis}/switch_point/move_{move.index}", "Points2D:positions")
        sw = np.asarray(sw[0][0], dtype=np.float32)
        np.testing.assert_array_equal(sw, np.asarray(move.plan.switch_state, dtype=np.float32))
        s_sw = model.switching_function(float(sw[0]), float(sw[1]), move.target)
        assert abs(s_sw) <= s_bound(model, sw[:1], sw[1:])[0]

        _, tg = read(dataset, f"/phase/{axis}/target/move_{move.index}", "Points2D:positions")
        np.testing.assert_array_equal(np.asarray(tg[0][0]), np.float32([move.target, 0.0]))


def test_curve_stays_inside_feasible_band():
    """a > 0: the drawn curve is finite and strictly inside (lo, hi), and on s = 0 in float64."""
    model = AxisModel(1.0, 2.0, 3.0)  # the paper's axis: band (-6, 6) m/s
    trace = AxisTrace("p", "p", model, 0.0, *(np.zeros(1) for _ in range(6)), ())
    neg, pos = recording.curve_velocities(trace, np.array([-10.0, 10.0]))
    lo, hi = model.velocity_bounds
    for v in (neg, pos):
        assert np.all((v > lo) & (v < hi))
        pts = recording.switching_curve(trace, 0.5, v)
        assert np.all(np.isfinite(pts))
        s = model.switching_function(pts[:, 0], pts[:, 1], 0.5)
        assert np.all(np.abs(s) <= 4 * np.spacing(np.abs(pts[:, 0]) + 1.0))


def test_world_transforms_follow_the_tree(dataset, result):
    """Local transforms composed along body_parents give back the world poses of the RunResult."""
    t, quats = read(dataset, ENTITIES[3], "Transform3D:quaternion")
    assert 0.009 <= np.min(np.diff(t)) and np.max(np.diff(t)) <= 0.0101  # about 100 Hz
    # z_tool in x_carriage: rotated 90 deg about z; x_carriage in the tilted frame: the inverse tilt.
    np.testing.assert_allclose(quats[0][0], np.array(QUAT_Z90)[[1, 2, 3, 0]], rtol=1e-7)
    times, trans, quats = read_transforms(dataset, ENTITIES[1])
    assert times is None  # the frame is fixed: one static transform
    np.testing.assert_allclose(trans[0], FRAME_POS, atol=1e-7)
    np.testing.assert_allclose(quats[0], np.array(QUAT_X30)[[1, 2, 3, 0]], atol=1e-7)
    _, quats = read(dataset, ENTITIES[2], "Transform3D:quaternion")
    np.testing.assert_allclose(np.abs(quats[0][0]), np.abs(np.array(QUAT_X30)[[1, 2, 3, 0]]), atol=1e-7)
    t_query = t[::17]
    pos, rot = compose_world_poses(dataset, result, ENTITIES, t_query)
    assert_poses_match(result, t_query, pos, rot)


def test_target_in_world_coordinates(dataset, result):
    t, targets = read(dataset, "/world/gantry/target", "Points3D:positions")
    np.testing.assert_allclose(t, [0.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(np.asarray(targets[0][0]), HOME + [0.3, 0.0, 0.2], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(targets[1][0]), HOME + [-0.1, 0.0, 0.05], rtol=1e-6)


def test_local_poses_invert_composition():
    rng = np.random.default_rng(0)
    qp, qc = rng.normal(size=(50, 4)), rng.normal(size=(50, 4))
    pp, pc = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    trans, quat = recording.local_poses(pp, qp, pc, qc)
    rp = Rotation.from_quat(qp[:, [1, 2, 3, 0]])
    np.testing.assert_allclose(pp + rp.apply(trans), pc, atol=1e-12)
    got = rp * Rotation.from_quat(quat[:, [1, 2, 3, 0]])
    assert np.all((got.inv() * Rotation.from_quat(qc[:, [1, 2, 3, 0]])).magnitude() < 1e-12)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=-1), 1.0, atol=1e-12)


def test_entity_paths_of_bodies_and_geoms(result):
    assert recording.body_entities(result) == tuple(e.lstrip("/") for e in ENTITIES)
    # Flat results (no body_parents) keep every body a root under world/gantry; a root named like one of the
    # recording's own entities is renamed; a geom named like a child body does not inherit its transform.
    flat = dataclasses.replace(
        result,
        body_names=("world", "target", "x"),
        body_parents=(),
        body_pos=result.body_pos[:, :3],
        body_quat=result.body_quat[:, :3],
    )
    assert recording.body_entities(flat) == ("world/gantry", "world/gantry/target_body", "world/gantry/x")
    box = ("box", (0.1, 0.1, 0.1), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0))
    clash = dataclasses.replace(
        result,
        geoms=(
            GeomInfo("frame", "x_carriage", *box),
            GeomInfo("world", "tool_path", *box),
            GeomInfo("frame", "post", *box),
            GeomInfo("frame", "post", *box),
        ),
    )
    assert recording.geom_entities(clash) == (
        "world/gantry/frame/geom_0",
        "world/gantry/geom_1",
        "world/gantry/frame/post",
        "world/gantry/frame/geom_3",
    )


@pytest.mark.parametrize(
    ("parents", "match"),
    [
        ((-1, 0), "body_parents has 2 entries for 4 bodies"),
        ((-1, 0, 7, 2), "parent index 7"),
        ((-1, 0, 2, 2), "body .x_carriage.: parent index 2 is not"),
        ((-1, 2, 1, 0), "cycle"),
    ],
)
def test_bad_body_parents_are_errors(result, tmp_path, parents, match):
    with pytest.raises(ValueError, match=match):
        recording.write_rrd(dataclasses.replace(result, body_parents=parents), tmp_path / "t.rrd", decimate=500)
    assert list(tmp_path.iterdir()) == []


def test_events(dataset, result):
    for name, trace in result.axes.items():
        t, texts = read(dataset, f"/events/{name}", "TextLog:text")
        texts = [str(x[0]) for x in texts]
        for move in trace.moves:
            start = [s for s in texts if s.startswith(f"{name} move {move.index} start")]
            assert len(start) == 1 and f"T* = {move.plan.duration:.9f} s" in start[0]
            assert any(s.startswith(f"{name} move {move.index} switch") for s in texts)
            prefix = f"{name} move {move.index} arrived"
            arrived = [(ti, s) for ti, s in zip(t, texts, strict=True) if s.startswith(prefix)]
            assert len(arrived) == 1
            t_arr = move.t_start + move_metrics(result, trace, move).arrival_time
            # The exact plan reaches the target at T*, so arrival is the first tick within a tick of t_start + T*.
            assert move.t_start + move.plan.duration - DT <= t_arr <= move.t_start + move.plan.duration + DT
            assert arrived[0][0] == pytest.approx(t_arr, abs=1e-9)


def test_camera_frames(dataset, camera):
    t, _ = read(dataset, "/world/camera", "Image:buffer")
    np.testing.assert_allclose(t, camera[0], atol=1e-9)


def test_blueprint_is_shipped(rrd):
    # The blueprint travels as a second (blueprint) store in the same file.
    rerun_bin = Path(sys.executable).parent / "rerun"
    proc = subprocess.run([str(rerun_bin), "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "ViewportBlueprint" in proc.stdout and "ContainerBlueprint" in proc.stdout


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
    expected |= {"/" + e for e in recording.geom_entities(result)}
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
    every = recording.decimated_indices(result.time.size, 1)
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
    entities = tuple("/" + e for e in recording.body_entities(result))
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
    monkeypatch.setattr(recording, "_log_world", _fail)
    with pytest.raises(RuntimeError, match="injected"):
        recording.write_rrd(result, tmp_path / "out.rrd")
    assert list(tmp_path.iterdir()) == []


def test_failing_write_keeps_existing_file(result, tmp_path, monkeypatch):
    path = tmp_path / "out.rrd"
    recording.write_rrd(result, path, decimate=50)
    before = path.read_bytes()
    monkeypatch.setattr(recording, "_log_events", _fail)
    with pytest.raises(RuntimeError, match="injected"):
        recording.write_rrd(result, path, decimate=7)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["out.rrd"]
    # A successful write replaces it with a complete new file.
    monkeypatch.undo()
    recording.write_rrd(result, path, decimate=7)
    assert path.read_bytes() != before
    assert [p.name for p in tmp_path.iterdir()] == ["out.rrd"]


@pytest.mark.parametrize("kind", ["box", "sphere", "ellipsoid", "cylinder", "capsule", "plane", "mesh"])
def test_every_geom_kind_is_logged(result, tmp_path, kind):
    """Each MuJoCo geom type maps to an archetype without Rerun warnings (write_rrd turns those into errors)."""
    geom = GeomInfo("z_tool", "g", kind, (0.1, 0.2, 0.3), (0.0, 0.0, 0.1), QUAT_Z90, (1.0, 0.0, 0.0, 0.5))
    short = dataclasses.replace(result, geoms=(geom,))
    assert recording.write_rrd(short, tmp_path / "g.rrd", decimate=500).stat().st_size > 0


def test_bad_input_is_an_error_not_a_partial_file(result, tmp_path):
    geom = GeomInfo("z_tool", "g", "box", (0.1, 0.2, 0.3), (0.0, 0.1), QUAT_Z90, (1.0, 0.0, 0.0, 0.5))
    with pytest.raises(ValueError, match=r"geom 'g' of body 'z_tool': pos must be 3 finite numbers, got \(0.0, 0.1\)"):
        recording.write_rrd(dataclasses.replace(result, geoms=(geom,)), tmp_path / "g.rrd", decimate=500)
    assert list(tmp_path.iterdir()) == []


def test_decimate_validated(result, tmp_path):
    with pytest.raises(ValueError, match="decimate"):
        recording.write_rrd(result, tmp_path / "out.rrd", decimate=0)
    assert list(tmp_path.iterdir()) == []
