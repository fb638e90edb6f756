"""Parked cars along a straight kerb."""

from __future__ import annotations

import numpy as np

from golfer.sim.parking import END_CLEARANCE_M, OCCUPANCY_RANGE, SLOT_LENGTH_M, park_cars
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
        counts.append(cars.num_cars)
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
    assert park_cars([], np.random.default_rng(0)).num_cars == 0
