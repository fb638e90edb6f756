from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np

from golfer.constants import SignalState
from golfer.scenario import MapFeatures
from golfer.sim.engine import SUMO_STEP_S, Recording, Simulation, midpoints, signal_states, truncate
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
        SignalState.ARROW_CAUTION,  # permissive: the flashing yellow arrow
        SignalState.ARROW_CAUTION,
        SignalState.FLASHING_STOP,
        SignalState.GO,  # straight on
    ]
    np.testing.assert_array_equal(states, expected)


class _FakeLib:
    """Just enough of libsumo for a :class:`Simulation`: one car and one pedestrian, both present at once."""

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
    rec = Simulation.warmed_up(_FakeLib(), road, 0.0).record(0.2)  # type: ignore[arg-type]
    assert rec.num_steps == 2 and rec.step_offsets.tolist() == [0, 2, 4]
    car_half_length = ALL_KINDS[KIND_INDEX["car"]].length_m / 2.0
    np.testing.assert_allclose(rec.x[:2], [10.0 - car_half_length, 1.0], atol=1e-12)
    np.testing.assert_allclose(rec.y[:2], [0.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(rec.heading[:2], [0.0, np.pi / 2], atol=1e-6)
    assert rec.lane[:2].tolist() == [7, -1] and rec.edge[:2].tolist() == [3, -1]
    assert rec.kind.tolist() == [KIND_INDEX["car"], KIND_INDEX["ped"]]


def _two_step_recording() -> Recording:
    """Object 0 at both steps (moving 2 m east, turning from 170 to -170 degrees); object 1
    only at the first."""
    return Recording(
        step_offsets=np.array([0, 2, 3], dtype=np.int64),
        obj=np.array([1, 0, 0], dtype=np.int64),
        x=np.array([5.0, 0.0, 2.0]),
        y=np.array([5.0, 1.0, 1.0]),
        heading=np.radians([0.0, 170.0, -170.0]).astype(np.float32),
        speed=np.array([0.0, 4.0, 6.0], dtype=np.float32),
        lane=np.array([-1, 7, 8], dtype=np.int64),
        edge=np.array([-1, 3, 3], dtype=np.int64),
        kind=np.array([KIND_INDEX["car"], KIND_INDEX["ped"]], dtype=np.int64),
        signals=np.array([[SignalState.GO], [SignalState.STOP]], dtype=np.int8),
    )


def test_midpoints_interpolate_objects_present_at_both_steps() -> None:
    rec = midpoints(_two_step_recording())
    assert rec.num_steps == 3 and rec.step_offsets.tolist() == [0, 2, 3, 4]
    # The step between holds object 0 only, halfway, heading through 180 degrees (not 0).
    assert rec.obj[2] == 0
    assert (rec.x[2], rec.y[2], rec.speed[2]) == (1.0, 1.0, 5.0)
    assert abs(abs(float(rec.heading[2])) - np.pi) < 1e-6
    assert (rec.lane[2], rec.edge[2]) == (7, 3)  # the earlier step's
    assert rec.signals[:, 0].tolist() == [SignalState.GO, SignalState.GO, SignalState.STOP]
    # The SUMO steps themselves are unchanged.
    assert rec.obj[rec.step_offsets[0] : rec.step_offsets[1]].tolist() == [1, 0]
    assert rec.x[3] == 2.0 and rec.kind.tolist() == _two_step_recording().kind.tolist()


def test_truncate_keeps_the_first_steps() -> None:
    rec = truncate(midpoints(_two_step_recording()), 2)
    assert rec.num_steps == 2 and rec.step_offsets.tolist() == [0, 2, 3]
    assert len(rec.x) == 3 and rec.signals.shape == (2, 1)


class _WarmLib(_FakeLib):
    """``_FakeLib`` whose car and pedestrian are already out there when the warm-up ends."""

    def __init__(self) -> None:
        super().__init__()
        self.subscribed: list[tuple[str, int]] = []
        self.vehicle.getIDList = lambda: ["c"]
        self.person.getIDList = lambda: ["p"]
        self.vehicle.subscribe = lambda vid, _: self.subscribed.append((vid, self.steps))
        self.person.subscribe = lambda pid, _: self.subscribed.append((pid, self.steps))
        self.simulation.getDepartedIDList = lambda: []
        self.simulation.getDepartedPersonIDList = lambda: []


def test_nobody_is_subscribed_before_the_warmup_ends() -> None:
    road = dataclasses.replace(_road([], []), tls_ids=(), lane_ids={"e_0": 7}, lane_edge={"e_0": 3})
    lib = _WarmLib()
    warm_steps = round(1.0 / SUMO_STEP_S)
    rec = Simulation.warmed_up(lib, road, 1.0).record(0.4)  # type: ignore[arg-type]
    # Both are subscribed at the last warm-up step, then recorded at every 10 Hz step.
    assert lib.subscribed == [("c", warm_steps), ("p", warm_steps)]
    assert rec.num_steps == 4 and np.diff(rec.step_offsets).tolist() == [2, 2, 2, 2]


class _MovingLib(_FakeLib):
    """``_FakeLib`` whose car drives 1 m a step and whose light changes every third step."""

    def __init__(self, fail_at: int | None = None) -> None:
        super().__init__()
        self.fail_at = fail_at
        self.vehicle.getAllSubscriptionResults = lambda: {
            "c": {0: (10.0 + self.steps, 0.0), 1: 90.0, 2: 5.0, 3: "e_0"}
        }
        # The car is out there from the start; nobody else comes.
        self.vehicle.getIDList = lambda: ["c"]
        self.person.getIDList = lambda: []
        self.person.getAllSubscriptionResults = lambda: {}
        self.simulation.getDepartedIDList = lambda: []
        self.simulation.getDepartedPersonIDList = lambda: []
        self.trafficlight = SimpleNamespace(
            getRedYellowGreenState=lambda tls: "G" if self.steps % 3 else "r"
        )

    def _step(self) -> None:
        if self.steps == self.fail_at:
            raise RuntimeError("a TraCI error")
        super()._step()


def _lit_road() -> RoadMap:
    road = _road([0], [0])
    return dataclasses.replace(road, tls_ids=("a",), lane_ids={"e_0": 7}, lane_edge={"e_0": 3})


def test_recording_on_in_two_parts_gives_the_one_go_recording() -> None:
    road = _lit_road()
    parts, one_go = _MovingLib(), _MovingLib()
    sim = Simulation.warmed_up(parts, road, 0.4)  # type: ignore[arg-type]
    first = sim.record(0.4)
    # 2 warm-up steps, then 3 SUMO steps give the 4 recorded 10 Hz steps of 0.4 s.
    assert parts.steps == 2 + 3 and first.num_steps == 4
    rest = sim.record(1.0)
    whole = Simulation.warmed_up(one_go, road, 0.4).record(1.0)  # type: ignore[arg-type]
    assert parts.steps == one_go.steps == 2 + 6 and whole.num_steps == 10
    for name in ("step_offsets", "obj", "x", "y", "heading", "speed", "lane", "edge", "signals"):
        np.testing.assert_array_equal(getattr(rest, name), getattr(whole, name))
        np.testing.assert_array_equal(getattr(truncate(whole, 4), name), getattr(first, name))
    # The car's centre moves 0.5 m every 10 Hz step (1 m a SUMO step) and the light reads
    # STOP at every third SUMO step.
    car = whole.obj == 0
    np.testing.assert_allclose(np.diff(whole.x[car]), 0.5)
    assert whole.signals[::2, 0].tolist() == [
        SignalState.STOP if s % 3 == 0 else SignalState.GO for s in range(3, 8)
    ]


def test_a_sumo_error_while_recording_is_a_sumo_error() -> None:
    import pytest

    from golfer.sim.engine import SumoError

    sim = Simulation.warmed_up(_MovingLib(fail_at=4), _lit_road(), 0.4)  # type: ignore[arg-type]
    sim.record(0.2)
    with pytest.raises(SumoError, match="SUMO failed at 2 recorded steps"):
        sim.record(1.0)
