from __future__ import annotations

import itertools

import numpy as np
import pytest

from golfer.sim.polyline import offset_left, parse_shape, resample


def test_resample_straight_line_hits_every_half_metre() -> None:
    points = np.array([[0.0, 0.0], [2.0, 0.0]])
    out, offsets = resample(points, np.array([0, 2]), 0.5)
    np.testing.assert_allclose(out, [[0, 0], [0.5, 0], [1, 0], [1.5, 0], [2, 0]])
    np.testing.assert_array_equal(offsets, [0, 5])


def test_resample_keeps_polylines_apart_and_ends() -> None:
    # An L of 1 m + 1 m and, right after it, a far away 0.2 m segment.
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [50.0, 50.0], [50.2, 50.0]])
    out, offsets = resample(points, np.array([0, 3, 5]), 0.5)
    np.testing.assert_array_equal(offsets, [0, 5, 7])
    np.testing.assert_allclose(out[:5], [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]])
    np.testing.assert_allclose(out[5:], [[50, 50], [50.2, 50]])


def test_resample_spacing_never_exceeds_target() -> None:
    rng = np.random.default_rng(0)
    points = np.cumsum(rng.normal(size=(40, 2)) * 3.0, axis=0)
    out, offsets = resample(points, np.array([0, 15, 40]), 0.5)
    for a, b in itertools.pairwise(offsets):
        step = np.linalg.norm(np.diff(out[a:b], axis=0), axis=1)
        assert step.max() <= 0.5 + 1e-9
    np.testing.assert_allclose(out[[0, offsets[1] - 1, offsets[1], -1]], points[[0, 14, 15, 39]])


def test_resample_rejects_single_point_polylines() -> None:
    with pytest.raises(ValueError):
        resample(np.zeros((3, 2)), np.array([0, 1, 3]), 0.5)


def test_offset_left_of_eastward_line_moves_north() -> None:
    line = np.array([[0.0, 0.0], [10.0, 0.0]])
    np.testing.assert_allclose(offset_left(line, 1.5), [[0, 1.5], [10, 1.5]])
    np.testing.assert_allclose(offset_left(line, -2.0), [[0, -2.0], [10, -2.0]])


def test_parse_shape_drops_z() -> None:
    np.testing.assert_allclose(parse_shape("1,2 3.5,4,9"), [[1, 2], [3.5, 4]])
