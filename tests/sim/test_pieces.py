from __future__ import annotations

import numpy as np

from golfer.constants import MapFeatureKind, RoadLineType
from golfer.csr import RaggedArray
from golfer.scenario import MapFeatures
from golfer.sim.pieces import cut_indices, cut_map


def _line(x0: float, x1: float, y: float) -> np.ndarray:
    """Points 0.5 m apart along y = const, with z = 0."""
    x = np.linspace(x0, x1, round(abs(x1 - x0) / 0.5) + 1)
    return np.stack([x, np.full_like(x, y), np.zeros_like(x)], axis=1)


class _Mean:
    """Draws the mean every time: pieces of exactly the mean length."""

    def exponential(self, scale: float) -> float:
        return scale


def test_cut_indices_follow_the_drawn_lengths() -> None:
    line = _line(0.0, 100.0, 0.0)[:, :2]  # 201 points
    np.testing.assert_array_equal(cut_indices(line, 25.0, _Mean()), [0, 50, 100, 150, 200])
    # The last piece would be 10 m: kept, as it is above the 4 m minimum.
    np.testing.assert_array_equal(cut_indices(line, 30.0, _Mean()), [0, 60, 120, 180, 200])
    np.testing.assert_array_equal(cut_indices(line, 100.0, _Mean()), [0, 200])
    # A remainder under 4 m joins the piece before; tiny draws are raised to 4 m.
    np.testing.assert_array_equal(cut_indices(line, 49.0, _Mean()), [0, 98, 200])
    np.testing.assert_array_equal(cut_indices(line[:21], 1.0, _Mean()), [0, 8, 20])
    # Random draws: strictly increasing cuts, every piece at least 4 m but the whole line.
    rng = np.random.default_rng(0)
    for _ in range(50):
        cuts = cut_indices(line, 20.0, rng)
        assert cuts[0] == 0 and cuts[-1] == 200 and np.all(np.diff(cuts) >= 8)


def _map() -> MapFeatures:
    """Lane 0 (x 0..100 m) exits into lane 1 (x 100..110); road line 2 on lane 0's left;
    stop sign 3 controls lane 0; lane 0 and lane 4 (beside it, y = -3.5) are neighbours."""
    shapes = [
        _line(0, 100, 0),
        _line(100, 110, 0),
        _line(0, 100, 1.75),
        np.array([[100.0, -2.0, 0.0]]),
        _line(0, 100, -3.5),
    ]
    kinds = [
        MapFeatureKind.LANE,
        MapFeatureKind.LANE,
        MapFeatureKind.ROAD_LINE,
        MapFeatureKind.STOP_SIGN,
        MapFeatureKind.LANE,
    ]
    n = len(shapes)
    line = RoadLineType.BROKEN_SINGLE_WHITE
    return MapFeatures(
        ids=np.arange(n, dtype=np.int64),
        kinds=np.array(kinds, dtype=np.int8),
        types=np.zeros(n, np.int8),
        points_xyz=RaggedArray.from_counts([len(s) for s in shapes], np.concatenate(shapes)),
        speed_limit_mph=np.zeros(n, np.float32),
        interpolating=np.zeros(n, np.bool_),
        entry_lane_ids=RaggedArray.from_rows([[], [0], [], [], []], np.int64),
        exit_lane_ids=RaggedArray.from_rows([[1], [], [], [], []], np.int64),
        stop_sign_lane_ids=RaggedArray.from_rows([[], [], [], [0], []], np.int64),
        left_boundaries=RaggedArray.from_rows(
            [[(0, 200, 2, line)], [], [], [], []], np.int64, (4,)
        ),
        right_boundaries=RaggedArray.empty(n, (4,)),
        left_neighbors=RaggedArray.from_rows(
            [[], [], [], [], [(0, 0, 200, 0, 200)]], np.int64, (5,)
        ),
        right_neighbors=RaggedArray.from_rows(
            [[(4, 0, 200, 0, 200)], [], [], [], []], np.int64, (5,)
        ),
        neighbor_boundaries=RaggedArray.from_rows([[], []], np.int64, (4,)),
    )


def test_cut_map_keeps_points_and_remaps_every_reference() -> None:
    pieces = cut_map(_map(), {MapFeatureKind.LANE: 25.0, MapFeatureKind.ROAD_LINE: 50.0}, _Mean())
    m = pieces.features
    # Lane 0 -> pieces 0..3 (25 m each), lane 1 -> 4, line 2 -> 5, 6, sign 3 -> 7, lane 4 -> 8..11.
    np.testing.assert_array_equal(pieces.first, [0, 4, 5, 7, 8])
    np.testing.assert_array_equal(pieces.last, [3, 4, 6, 7, 11])
    np.testing.assert_array_equal(m.ids, np.arange(12))
    np.testing.assert_array_equal(
        m.points_xyz.lengths(), [51, 51, 51, 51, 21, 101, 101, 1, 51, 51, 51, 51]
    )
    np.testing.assert_allclose(m.points_xyz[1][[0, -1], 0], [25.0, 50.0])  # shared end points
    # Connectivity runs along the pieces; the old exit of lane 0 leaves from its last piece.
    assert [m.exit_lane_ids[p].tolist() for p in range(5)] == [[1], [2], [3], [4], []]
    assert [m.entry_lane_ids[p].tolist() for p in range(5)] == [[], [0], [1], [2], [3]]
    assert m.entry_lane_ids[5].size == 0 and m.exit_lane_ids[6].size == 0  # lines link nothing
    assert m.stop_sign_lane_ids[7].tolist() == [3]  # the stop line ends the lane
    # Each lane piece's boundary is the nearest line piece, over the piece's own points.
    t = int(RoadLineType.BROKEN_SINGLE_WHITE)
    assert [m.left_boundaries[p].tolist() for p in range(4)] == [
        [[0, 50, 5, t]],
        [[0, 50, 5, t]],
        [[0, 50, 6, t]],
        [[0, 50, 6, t]],
    ]
    assert [m.right_neighbors[p].tolist() for p in range(4)] == [
        [[8 + p, 0, 50, 0, 50]] for p in range(4)
    ]
    assert [m.left_neighbors[8 + p].tolist() for p in range(4)] == [
        [[p, 0, 50, 0, 50]] for p in range(4)
    ]
    assert len(m.neighbor_boundaries) == 8
