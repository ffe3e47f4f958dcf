"""project_polyline on hand-solvable cases: distance, segment and arc length to a corner polyline in 2D and 3D."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmc_mujoco.core.path import project_polyline

# an L: (0, 0) -> (3, 0) -> (3, 4); arc length 3 at the corner, 7 at the end
L_SHAPE = [(0.0, 0.0), (3.0, 0.0), (3.0, 4.0)]


def test_points_beside_each_leg_and_beyond_the_ends():
    points = [(1.0, 0.5), (3.5, 2.0), (-1.0, 0.0), (3.0, 6.0), (4.0, -1.0)]
    dist, seg, s = project_polyline(points, L_SHAPE)
    # above the first leg; right of the second; before the start; past the end; outside the corner (sqrt 2 away)
    np.testing.assert_allclose(dist, [0.5, 0.5, 1.0, 2.0, math.sqrt(2.0)], rtol=1e-15)
    np.testing.assert_array_equal(seg[:4], [0, 1, 0, 1])
    np.testing.assert_allclose(s, [1.0, 5.0, 0.0, 7.0, 3.0], rtol=1e-15)


def test_at_the_corner_the_later_segment_once_left_along_it():
    dist, seg, s = project_polyline([(3.0, 0.0), (3.0, 1e-3), (3.0 - 1e-3, 0.0)], L_SHAPE)
    np.testing.assert_allclose(dist, 0.0, atol=1e-18)
    assert list(seg) == [0, 1, 0]
    np.testing.assert_allclose(s, [3.0, 3.0 + 1e-3, 3.0 - 1e-3], rtol=1e-15)


def test_a_diagonal_in_3d():
    # the unit diagonal of a cube; (1, 0, 0) is sqrt(2/3) from it, its foot at arc length 1/sqrt(3)
    dist, seg, s = project_polyline([(1.0, 0.0, 0.0)], [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0)])
    assert dist[0] == pytest.approx(math.sqrt(2.0 / 3.0), rel=1e-15)
    assert seg[0] == 0 and s[0] == pytest.approx(1.0 / math.sqrt(3.0), rel=1e-15)


def test_a_very_short_segment_keeps_its_length():
    # 1e-160 m: its squared length underflows to 0, its length does not
    dist, _, s = project_polyline([(5e-161, 1e-170)], [(0.0, 0.0), (1e-160, 0.0)])
    assert dist[0] == pytest.approx(1e-170, rel=1e-12) and s[0] == pytest.approx(5e-161, rel=1e-12)
