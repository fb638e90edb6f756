from __future__ import annotations

import numpy as np

from golfer.constants import SignalState
from golfer.scenario import MapFeatures
from golfer.sim.engine import signal_states
from golfer.sim.network import RoadMap


def _road(link_tls: list[int], link_index: list[int]) -> RoadMap:
    n = len(link_tls)
    return RoadMap(
        map=MapFeatures.empty(),
        lane_ids={},
        lane_edge={},
        tls_ids=("a", "b"),
        link_tls=np.array(link_tls, dtype=np.int64),
        link_index=np.array(link_index, dtype=np.int64),
        link_lane_id=np.zeros(n, dtype=np.int64),
        link_stop_xyz=np.zeros((n, 3)),
        junction_types=(),
        vehicle_edges=(),
        bike_edges=(),
        walk_edges=(),
    )


def test_sumo_link_characters_map_to_womd_states() -> None:
    road = _road([0, 0, 0, 1, 1, 1, 1], [0, 1, 2, 0, 1, 2, 9])
    states = signal_states(["rGy", "gsO"], road)
    expected = [
        SignalState.STOP,
        SignalState.GO,
        SignalState.CAUTION,
        SignalState.GO,
        SignalState.FLASHING_STOP,
        SignalState.UNKNOWN,
        SignalState.UNKNOWN,  # link index beyond the state string
    ]
    np.testing.assert_array_equal(states, expected)
