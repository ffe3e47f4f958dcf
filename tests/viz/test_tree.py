"""tree: local poses against scipy's rotations; a body_parents that is not a tree is an error and writes nothing."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tmc_mujoco.viz import recording, tree


def test_local_poses_invert_composition():
    rng = np.random.default_rng(0)
    qp, qc = rng.normal(size=(50, 4)), rng.normal(size=(50, 4))
    pp, pc = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    trans, quat = tree.local_poses(pp, qp, pc, qc)
    rp = Rotation.from_quat(qp[:, [1, 2, 3, 0]])
    np.testing.assert_allclose(pp + rp.apply(trans), pc, atol=1e-12)
    got = rp * Rotation.from_quat(quat[:, [1, 2, 3, 0]])
    assert np.all((got.inv() * Rotation.from_quat(qc[:, [1, 2, 3, 0]])).magnitude() < 1e-12)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=-1), 1.0, atol=1e-12)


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
