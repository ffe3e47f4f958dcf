"""world: the body tree as local transforms (checked against scipy by composing them), geoms, target, camera."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from readback import assert_poses_match, compose_world_poses, read, read_transforms
from synthetic_run import ENTITIES, FRAME_POS, HOME, QUAT_X30, QUAT_Z90

from tmc_mujoco.result import GeomInfo
from tmc_mujoco.viz import recording, world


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


def test_entity_paths_of_bodies_and_geoms(result):
    assert world.body_entities(result) == tuple(e.lstrip("/") for e in ENTITIES)
    # Flat results (no body_parents) keep every body a root under world/gantry; a root named like one of the
    # recording's own entities is renamed; a geom named like a child body does not inherit its transform.
    flat = dataclasses.replace(
        result,
        body_names=("world", "target", "x"),
        body_parents=(),
        body_pos=result.body_pos[:, :3],
        body_quat=result.body_quat[:, :3],
    )
    assert world.body_entities(flat) == ("world/gantry", "world/gantry/target_body", "world/gantry/x")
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
    assert world.geom_entities(clash) == (
        "world/gantry/frame/geom_0",
        "world/gantry/geom_1",
        "world/gantry/frame/post",
        "world/gantry/frame/geom_3",
    )


def test_camera_frames(dataset, camera):
    t, _ = read(dataset, "/world/camera", "Image:buffer")
    np.testing.assert_allclose(t, camera[0], atol=1e-9)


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
