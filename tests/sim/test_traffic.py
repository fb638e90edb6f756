"""Demand: trips only where a route goes, and a network that starts out full."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from golfer.sim.traffic import PREFILL_S, write_demand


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


def test_trips_join_reachable_edges_only(tmp_path: Path) -> None:
    root = _demand(tmp_path)
    pairs = {(t.get("from"), t.get("to")) for t in root.iter("trip")}
    bikes = {(t.get("from"), t.get("to")) for t in root.iter("trip") if t.get("type") == "bike"}
    assert pairs - bikes <= {("a", "b"), ("a", "c"), ("b", "c")}
    assert bikes <= {("a", "b")}
    walks = {(w.get("from"), w.get("to")) for w in root.iter("walk")}
    assert walks == {("w1", "w2"), ("w2", "w1")}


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
