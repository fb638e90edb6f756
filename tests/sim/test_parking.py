"""Parked cars along a straight kerb and in lots beside a road; people on a sidewalk."""

from __future__ import annotations

import numpy as np
from golfer_testing.maps import unconnected_map

from golfer.constants import MapFeatureKind
from golfer.geometry import wrap_angle
from golfer.scenario import MapFeatures
from golfer.sim.parking import (
    END_CLEARANCE_M,
    LOT_DEPTH_M,
    LOT_LANE_CLEARANCE_M,
    LOT_SLOT_WIDTH_M,
    OCCUPANCY_RANGE,
    SLOT_LENGTH_M,
    STANDING_PER_M_RANGE,
    park_cars,
    park_lots,
    standing_pedestrians,
)
from golfer.sim.traffic import KIND_INDEX


def test_parked_cars_stand_in_their_spaces_along_the_kerb() -> None:
    # An eastward 106 m lane: (106 - 2 * 10) // 6.5 = 13 spaces; a northward 40 m lane: 3.
    lanes = [
        np.array([[0.0, 0.0], [50.0, 0.0], [106.0, 0.0]]),
        np.array([[0.0, 10.0], [0.0, 50.0]]),
    ]
    spaces = int((106 - 2 * END_CLEARANCE_M) // SLOT_LENGTH_M) + int(
        (40 - 2 * END_CLEARANCE_M) // SLOT_LENGTH_M
    )
    counts = []
    for seed in range(20):
        cars = park_cars(lanes, np.random.default_rng(seed))
        counts.append(cars.num_objects)
        east = np.abs(cars.y) < 1.0
        assert np.all(cars.kind == KIND_INDEX["car"])
        assert np.all(
            (cars.x[east] > END_CLEARANCE_M - 1) & (cars.x[east] < 106 - END_CLEARANCE_M + 1)
        )
        assert np.all(np.abs(cars.heading[east]) < 0.2)
        assert np.all(np.abs(cars.heading[~east] - np.pi / 2) < 0.2)
        assert np.all(np.abs(cars.x[~east]) < 1.0)
        # Never two cars in one space.
        assert len(np.unique(np.round(cars.x[east] / SLOT_LENGTH_M))) == east.sum()
    assert max(counts) <= spaces
    assert OCCUPANCY_RANGE[0] * spaces * 0.5 < np.mean(counts) < OCCUPANCY_RANGE[1] * spaces * 1.2
    assert park_cars([], np.random.default_rng(0)).num_objects == 0


def _straight_road_map() -> MapFeatures:
    """An eastward lane along y = 0 (x 0-200 m) between road edges at y = -1.6 and y = 1.6."""
    xs = np.arange(0.0, 200.5, 0.5)
    lines = [np.stack([xs, np.full_like(xs, y), np.zeros_like(xs)], axis=1) for y in (0, -1.6, 1.6)]
    kinds = [MapFeatureKind.LANE, MapFeatureKind.ROAD_EDGE, MapFeatureKind.ROAD_EDGE]
    return unconnected_map([0, 1, 2], kinds, [2, 1, 1], lines)


def test_lot_cars_stand_across_rows_clear_of_the_road() -> None:
    features = _straight_road_map()
    counts = []
    for seed in range(10):
        cars = park_lots(features, np.random.default_rng(seed)).cars
        counts.append(cars.num_objects)
        assert np.all(cars.kind == KIND_INDEX["car"])
        assert np.all(np.abs(cars.y) > LOT_LANE_CLEARANCE_M - 0.5)  # off the road (+ jitter)
        # Across the row: heading close to +-90 degrees.
        assert np.all(np.abs(np.abs(wrap_angle(cars.heading.astype(np.float64))) - np.pi / 2) < 0.3)
        xy = np.stack([cars.x, cars.y], axis=1)
        gaps = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) + np.eye(len(xy)) * 1e9
        assert gaps.min() > LOT_SLOT_WIDTH_M * 0.9 - 0.9  # one car per space (+ jitter)
    assert max(counts) > 0


def test_lot_rows_are_outlined_round_their_cars_and_join_the_map_as_road_edges() -> None:
    features = _straight_road_map()
    for seed in range(10):
        lots = park_lots(features, np.random.default_rng(seed))
        boxes = []
        for outline in lots.outlines:
            np.testing.assert_allclose(outline[0], outline[-1])  # closed
            steps = np.hypot(*np.diff(outline, axis=0).T)
            assert steps.max() <= 0.5 + 1e-9
            lo, hi = outline.min(axis=0), outline.max(axis=0)
            # A row along the road: LOT_DEPTH_M across it, two spaces or more along it.
            assert abs(hi[1] - lo[1] - LOT_DEPTH_M) < 1e-6
            assert hi[0] - lo[0] >= 2 * LOT_SLOT_WIDTH_M - 1e-6
            assert lo[1] > 1.6 or hi[1] < -1.6  # beyond the road edges
            boxes.append((lo, hi))
        cars = lots.cars
        inside = [
            any(np.all((p >= lo - 0.31) & (p <= hi + 0.31)) for lo, hi in boxes)
            for p in np.stack([cars.x, cars.y], axis=1)
        ]
        # Every car stands in an outlined row but those of one-space rows (not outlined).
        assert np.mean(inside) > 0.8
        joined = lots.on_map(features)
        n = len(lots.outlines)
        np.testing.assert_array_equal(joined.ids, np.arange(3 + n))
        assert np.all(joined.kinds[3:] == MapFeatureKind.ROAD_EDGE)
        np.testing.assert_array_equal(
            joined.points_xyz.lengths()[3:], [len(o) for o in lots.outlines]
        )
        assert joined.left_boundaries.num_rows == 3 + n
        np.testing.assert_array_equal(joined.points_xyz.values[:, 2], 0.0)


def test_standing_pedestrians_stand_on_the_sidewalks() -> None:
    sidewalk = np.array([[0.0, 5.0], [300.0, 5.0]])
    counts = []
    for seed in range(20):
        people = standing_pedestrians([sidewalk], np.random.default_rng(seed))
        counts.append(people.num_objects)
        assert np.all(people.kind == KIND_INDEX["ped"])
        assert np.all((people.x > -2.0) & (people.x < 302.0) & (np.abs(people.y - 5.0) < 2.5))
    lo, hi = STANDING_PER_M_RANGE
    assert lo * 300 * 0.5 < np.mean(counts) < hi * 300 * 1.5
    assert standing_pedestrians([], np.random.default_rng(0)).num_objects == 0
