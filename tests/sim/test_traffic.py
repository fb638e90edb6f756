"""Demand: trips only where a route goes, and a network that starts out full."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from golfer.sim.traffic import BIKE_TOP_SPEED_MPS, DRIVER_PROFILES, PREFILL_S, write_demand


def _demand(
    tmp_path: Path,
    vehicles_per_s: float = 2.0,
    kerb_lanes: tuple[tuple[str, float], ...] = (),
) -> ET.Element:
    path = tmp_path / "demand.rou.xml"
    write_demand(
        path,
        seed=1,
        duration_s=100.0,
        vehicle_reach={"a": ("b", "c"), "b": ("c",), "c": ()},
        bike_reach={"a": ("b",), "b": ()},
        walk_reach={"w1": ("w2",), "w2": ("w1",)},
        vehicles_per_s=vehicles_per_s,
        pedestrians_per_s=1.0,
        kerb_lanes=kerb_lanes,
    )
    return ET.parse(path).getroot()


def _cars_only(tmp_path: Path, **kwargs: Any) -> ET.Element:
    """The demand of ``kwargs`` with no bicycle lanes and no pedestrians, 100 s long."""
    path = tmp_path / "demand.rou.xml"
    write_demand(
        path,
        seed=1,
        duration_s=100.0,
        bike_reach={},
        walk_reach={},
        pedestrians_per_s=0.0,
        **kwargs,
    )
    return ET.parse(path).getroot()


def test_trips_join_reachable_edges_only(tmp_path: Path) -> None:
    root = _demand(tmp_path)
    pairs = {(t.get("from"), t.get("to")) for t in root.iter("trip")}
    bikes = {(t.get("from"), t.get("to")) for t in root.iter("trip") if t.get("type") == "bike"}
    assert pairs - bikes <= {("a", "b"), ("a", "c"), ("b", "c")}
    assert bikes <= {("a", "b")}
    walks = {(w.get("from"), w.get("to")) for w in root.iter("walk")}
    assert walks == {("w1", "w2"), ("w2", "w1")}


def test_trip_ends_are_as_likely_as_their_lane_length(tmp_path: Path) -> None:
    root = _cars_only(
        tmp_path,
        vehicle_reach={"a": ("b", "c"), "b": ("a", "c"), "c": ("a", "b")},
        vehicles_per_s=20.0,
        # "c" has no car lane length (it would be, say, a bump's few metres): never an end.
        vehicle_lane_m={"a": 300.0, "b": 100.0, "c": 0.0},
    )
    trips = [(t.get("from"), t.get("to")) for t in root.iter("trip")]
    assert set(trips) == {("a", "b"), ("b", "a")}
    n = len(trips)
    # Starts: a with 300 / 400 of the chance.
    assert abs(trips.count(("a", "b")) - 0.75 * n) < 4 * np.sqrt(n * 0.75 * 0.25)


def test_through_traffic_drives_its_route_end_to_end(tmp_path: Path) -> None:
    root = _cars_only(
        tmp_path,
        vehicle_reach={"e1": ("e2",), "e2": ("e3",), "e3": ()},
        vehicles_per_s=0.0,
        through_routes=(("e1", "e2", "e3"), ("w1", "w2")),
        through_per_s=2.0,
    )
    trips = list(root.iter("trip"))
    ends = {(t.get("id", "")[:2], t.get("to")) for t in trips}
    assert ends == {("a0", "e3"), ("a1", "w2")}
    assert {t.get("type") for t in trips} <= {"car", "truck", "bus"}
    east = [t for t in trips if t.get("to") == "e3"]
    # 2/s over the 60 s before the start and the 100 s: Poisson.
    assert abs(len(east) - 2.0 * 160.0) < 4 * np.sqrt(2.0 * 160.0)
    on_the_way = {t.get("from") for t in east if float(t.get("depart", "nan")) == 0.0}
    later = {t.get("from") for t in east if float(t.get("depart", "nan")) > 0.0}
    # Those of the minute before are somewhere along the route, never on its last edge.
    assert on_the_way == {"e1", "e2"}
    assert later == {"e1"}


def test_the_minute_before_the_start_departs_at_once(tmp_path: Path) -> None:
    root = _demand(tmp_path, vehicles_per_s=5.0)
    departs = np.array([float(t.get("depart", "nan")) for t in root.iter("trip")])
    assert np.all(np.diff(departs) >= 0)  # SUMO reads route files in departure order
    # Poisson counts: 5/s over the 60 s prefill at 0, then 5/s over the 100 s.
    at_start = int((departs == 0.0).sum())
    assert abs(at_start - 5.0 * PREFILL_S) < 4 * np.sqrt(5.0 * PREFILL_S)
    assert abs(len(departs) - 5.0 * (PREFILL_S + 100.0)) < 4 * np.sqrt(5.0 * 160.0)


def test_kerb_stops_lie_on_the_last_edge_of_their_trip(tmp_path: Path) -> None:
    # Every edge has a kerb lane; "c" is too short to stop on (2 x 15 m margins).
    kerbs = (("a_0", 100.0), ("b_1", 80.0), ("c_0", 20.0))
    root = _demand(tmp_path, vehicles_per_s=20.0, kerb_lanes=kerbs)
    stopping = [t for t in root.iter("trip") if t.find("stop") is not None]
    assert stopping, "no trip stopped"
    for trip in stopping:
        stop = trip.find("stop")
        assert stop is not None and trip.get("type") in ("car", "truck")
        # A stop off the route would make SUMO route through it (or fail to).
        assert stop.get("lane") == {"b": "b_1", "c": "c_0"}[trip.get("to", "")]
        assert 15.0 <= float(stop.get("endPos", "nan")) <= 65.0
    assert {t.get("to") for t in stopping} == {"b"}


def test_every_rider_profile_has_its_own_top_speed_and_no_other_kind_one(tmp_path: Path) -> None:
    root = _demand(tmp_path)
    bikes = root.findall("vTypeDistribution[@id='bike']/vType")
    tops = [float(v.get("maxSpeed", "nan")) for v in bikes]
    assert len(tops) == DRIVER_PROFILES == len(set(tops))
    assert all(BIKE_TOP_SPEED_MPS[0] <= top <= BIKE_TOP_SPEED_MPS[1] for top in tops)
    cars = root.findall("vTypeDistribution[@id='car']/vType")
    assert cars and all(v.get("maxSpeed") is None for v in cars)
