from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np

from golfer.constants import SignalState
from golfer.scenario import MapFeatures
from golfer.sim.engine import _record, signal_states
from golfer.sim.network import RoadMap
from golfer.sim.traffic import ALL_KINDS, KIND_INDEX


def _road(link_tls: list[int], link_index: list[int], arrow: list[bool] | None = None) -> RoadMap:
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
        link_arrow=np.array(arrow if arrow is not None else [False] * n, dtype=np.bool_),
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


def test_left_turn_links_read_arrows() -> None:
    road = _road([0] * 6, list(range(6)), arrow=[True] * 5 + [False])
    states = signal_states(["rGgysG"], road)
    expected = [
        SignalState.ARROW_STOP,
        SignalState.ARROW_GO,  # protected
        SignalState.GO,  # permissive: the round green light
        SignalState.ARROW_CAUTION,
        SignalState.FLASHING_STOP,
        SignalState.GO,  # straight on
    ]
    np.testing.assert_array_equal(states, expected)


class _FakeLib:
    """Just enough of libsumo for ``_record``: one car and one pedestrian, both present at once."""

    VAR_POSITION, VAR_ANGLE, VAR_SPEED, VAR_LANE_ID = range(4)

    def __init__(self) -> None:
        self.steps = 0
        car = {0: (10.0, 0.0), 1: 90.0, 2: 5.0, 3: "e_0"}  # front bumper, heading east
        ped = {0: (1.0, 2.0), 1: 0.0, 2: 1.2}  # heading north
        self.vehicle = SimpleNamespace(
            subscribe=lambda *a: None,
            getTypeID=lambda vid: "car",
            getAllSubscriptionResults=lambda: {"c": car},
        )
        self.person = SimpleNamespace(
            subscribe=lambda *a: None, getAllSubscriptionResults=lambda: {"p": ped}
        )
        self.simulation = SimpleNamespace(
            step=self._step,
            getDepartedIDList=lambda: ["c"] if self.steps == 1 else [],
            getDepartedPersonIDList=lambda: ["p"] if self.steps == 1 else [],
        )
        self.trafficlight = SimpleNamespace()

    def _step(self) -> None:
        self.steps += 1


def test_record_moves_cars_from_front_bumper_to_centre() -> None:
    road = dataclasses.replace(_road([], []), tls_ids=(), lane_ids={"e_0": 7}, lane_edge={"e_0": 3})
    rec = _record(_FakeLib(), road, warmup_s=0.0, record_s=0.2)  # type: ignore[arg-type]
    assert rec.num_steps == 2 and rec.step_offsets.tolist() == [0, 2, 4]
    car_half_length = ALL_KINDS[KIND_INDEX["car"]].length_m / 2.0
    np.testing.assert_allclose(rec.x[:2], [10.0 - car_half_length, 1.0], atol=1e-12)
    np.testing.assert_allclose(rec.y[:2], [0.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(rec.heading[:2], [0.0, np.pi / 2], atol=1e-6)
    assert rec.lane[:2].tolist() == [7, -1] and rec.edge[:2].tolist() == [3, -1]
    assert rec.kind.tolist() == [KIND_INDEX["car"], KIND_INDEX["ped"]]
