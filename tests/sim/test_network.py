from __future__ import annotations

import dataclasses
import itertools
import re
import subprocess
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from golfer.constants import MPH_TO_MPS, LaneType, MapFeatureKind
from golfer.sim.network import (
    ARTERY_LANES,
    ARTERY_SPEEDS_MPS,
    BUMP_SPEED_MPS,
    BUMP_SUFFIX,
    INCOMING_GREEN_S,
    JUNCTION_TYPES,
    SPEEDS_MPS,
    TRIP_MAX_M,
    WALK_MAX_M,
    RoadMap,
    _reach,
    _walk_reach,
    arterial_routes,
    build_network,
    draw_spec,
    junction_kinds,
    netconvert_command,
    read_road_map,
)
from golfer.sim.pieces import PIECE_MEAN_M

from .conftest import HAVE_SUMO, needs_sumo


def test_draw_spec_is_deterministic_and_varies() -> None:
    assert draw_spec(3) == draw_spec(3)
    layouts = Counter(draw_spec(s).layout for s in range(200))
    assert layouts.keys() == {"grid", "spider", "rand", "corridor"}
    assert 0.7 < layouts["corridor"] / 200 < 0.9  # CORRIDOR_SHARE of 0.8
    assert {draw_spec(s).signal_layout for s in range(30)} == {"incoming", "opposites"}
    # Corridors let both directions of the arterial go together.
    assert {draw_spec(s).signal_layout for s in range(30) if s in _CORRIDORS} == {"opposites"}


_CORRIDORS = [s for s in range(30) if draw_spec(s).layout == "corridor"]


def _side_street(edge_id: str) -> bool:
    """netgenerate names a grid's attached side streets after their ends, top<i> and bottom<i>
    (bumps split them into edges named after the road)."""
    return "top" in edge_id or "bottom" in edge_id


@needs_sumo
def test_a_corridor_is_a_three_lane_arterial_with_side_streets(tmp_path: Path) -> None:
    spec = draw_spec(_CORRIDORS[0])
    net = build_network(spec, tmp_path)
    root = ET.parse(net).getroot()
    artery, side = [], []
    for edge in root.iter("edge"):
        if edge.get("function"):
            continue
        lanes = edge.findall("lane")
        cars = [ln for ln in lanes if "passenger" not in (ln.get("disallow") or "").split()]
        cars = [ln for ln in cars if ln.get("allow") in (None, "")]
        row = side if _side_street(edge.get("id", "")) else artery
        row.append((edge, cars, int(edge.get("priority", "0"))))
    assert artery and side
    speeds = {
        float(cars[0].get("speed", "0"))
        for e, cars, _ in artery
        if BUMP_SUFFIX not in e.get("id", "")
    }
    assert len(speeds) == 1 and round(speeds.pop(), 2) in ARTERY_SPEEDS_MPS
    for edge, cars, _ in artery:
        assert len(cars) == ARTERY_LANES, edge.get("id")
        assert BUMP_SUFFIX not in edge.get("id", "")
    assert all(1 <= len(cars) <= 2 for _, cars, _ in side)
    # The arterial is the major road at every junction along it.
    assert min(p for *_, p in artery) > max(p for *_, p in side)
    row_types = {
        j.get("type")
        for j in root.iter("junction")
        if j.get("type") != "internal" and re.fullmatch(r"[A-Z]0", j.get("id", ""))
    }
    assert row_types and row_types <= {"traffic_light", "priority_stop"}, row_types
    road = read_road_map(net)
    for edge, cars, _ in artery:
        length = sum(float(ln.get("length", "0")) for ln in cars)
        assert road.vehicle_lane_m[edge.get("id", "")] == pytest.approx(length)
    # The through traffic's routes: every arterial edge once, end to end, each way.
    ends = {e.get("id"): (e.get("from"), e.get("to")) for e, *_ in artery}
    east, west = arterial_routes(spec)
    assert sorted(east + west) == sorted(ends)
    for route in (east, west):
        for a, b in itertools.pairwise(route):
            assert ends[a][1] == ends[b][0]
    assert ends[east[0]][0] == ends[west[-1]][1] == "left0"
    assert arterial_routes(draw_spec(7)) == ()  # a town


def test_junction_kinds_are_quotas_of_the_weights() -> None:
    rng = np.random.default_rng(0)
    # (0.30, 0.10, 0.45, 0.15) of 20 junctions are whole numbers: exactly 6, 2, 9 and 3.
    assert Counter(junction_kinds(20, rng)) == dict(zip(JUNCTION_TYPES, (6, 2, 9, 3), strict=True))
    # Of 10: 3, 1, 4 and 1, and the last one priority_stop or allway_stop (both 0.5 over).
    for _ in range(20):
        got = Counter(junction_kinds(10, rng))
        assert (got["traffic_light"], got["priority"]) == (3, 1)
        assert sorted((got["priority_stop"], got["allway_stop"])) in ([1, 5], [2, 4])
        assert got["priority_stop"] + got["allway_stop"] == 6
    assert junction_kinds(0, rng) == []
    orders = {tuple(junction_kinds(6, np.random.default_rng(s))) for s in range(10)}
    assert len(orders) > 1  # shuffled, not in type order


def _approaches_per_green_phase(net: Path) -> list[int]:
    """For every phase of every light: how many incoming roads have a green (or yielding) link."""
    root = ET.parse(net).getroot()
    road_of_link = {
        (c.get("tl"), int(c.get("linkIndex", "0"))): c.get("from", "")
        for c in root.iter("connection")
        if c.get("tl") and not c.get("from", "").startswith(":")  # not the crosswalks
    }
    out = []
    for light in root.iter("tlLogic"):
        for phase in light.iter("phase"):
            state = phase.get("state", "")
            roads = {
                road_of_link[light.get("id"), i]
                for i, char in enumerate(state)
                if char in "Gg" and (light.get("id"), i) in road_of_link
            }
            out.append(len(roads))
    return out


@needs_sumo
def test_incoming_layout_gives_each_approach_its_own_phase(tmp_path: Path) -> None:
    nets = {}
    for layout in ("incoming", "opposites"):
        spec = dataclasses.replace(draw_spec(7), signal_layout=layout)
        nets[layout] = build_network(spec, tmp_path / layout)
    # Turns meet no oncoming traffic: one road at a time has green ...
    assert max(_approaches_per_green_phase(nets["incoming"])) == 1
    # ... where the other layout lets opposite roads go together.
    assert max(_approaches_per_green_phase(nets["opposites"])) >= 2
    longest = {
        layout: max(float(p.get("duration", "0")) for p in ET.parse(net).getroot().iter("phase"))
        for layout, net in nets.items()
    }
    # Short greens, or each road would stand at red past SUMO's 60 s until teleports.
    assert longest["incoming"] == INCOMING_GREEN_S < longest["opposites"]


@needs_sumo
def test_faster_roads_have_priority(tmp_path: Path) -> None:
    root = ET.parse(build_network(draw_spec(7), tmp_path)).getroot()
    edges = [
        (float(e.findall("lane")[-1].get("speed", "0")), int(e.get("priority", "0")))
        for e in root.iter("edge")
        if not e.get("function") and BUMP_SUFFIX not in e.get("id", "")
    ]
    assert len({speed for speed, _ in edges}) > 1
    for speed, priority in edges:
        # At a priority junction the faster road is the major one; the slower ones yield.
        assert all(priority > p for s, p in edges if s < speed - 0.01)


@pytest.fixture(scope="module")
def road(tmp_path_factory: pytest.TempPathFactory) -> RoadMap:
    if not HAVE_SUMO:
        pytest.skip("eclipse-sumo/libsumo not installed")
    spec = draw_spec(7)  # a network with every junction type, parking and bumps
    net = build_network(spec, Path(tmp_path_factory.mktemp("net")))
    return read_road_map(net)


@needs_sumo
def test_lanes_are_connected_and_typed(road: RoadMap) -> None:
    m = road.map
    lanes = m.kinds == MapFeatureKind.LANE
    ids = set(m.ids[lanes].tolist())
    assert set(m.entry_lane_ids.values.tolist()) <= ids
    assert set(m.exit_lane_ids.values.tolist()) <= ids
    # Junction lanes are interpolating and join an entry to an exit.
    inner = np.flatnonzero(lanes & m.interpolating)
    assert inner.size > 0
    assert all(
        m.entry_lane_ids.lengths()[i] >= 1 and m.exit_lane_ids.lengths()[i] >= 1 for i in inner
    )
    assert set(m.types[lanes].tolist()) <= {
        LaneType.FREEWAY,
        LaneType.SURFACE_STREET,
        LaneType.BIKE_LANE,
    }
    # Speed limits are stored in mph; a road's lanes carry one of the drawn limits.
    assert np.all(m.speed_limit_mph[lanes] > 0)
    road_lanes = lanes & ~m.interpolating & (m.types != LaneType.BIKE_LANE)
    mps = m.speed_limit_mph[road_lanes].astype(np.float64) * MPH_TO_MPS
    limits = np.array([*SPEEDS_MPS, BUMP_SPEED_MPS])  # bumps sit on short slow edges
    assert np.all(np.min(np.abs(mps[:, None] - limits[None]), axis=1) < 0.01)


@needs_sumo
def test_map_points_are_half_a_metre_apart(road: RoadMap) -> None:
    m = road.map
    owner = m.points_xyz.row_index()
    step = np.linalg.norm(np.diff(m.points_xyz.values[:, :2], axis=0), axis=1)
    same = owner[1:] == owner[:-1]
    polyline = np.isin(m.kinds, [MapFeatureKind.LANE, MapFeatureKind.ROAD_LINE])[owner[1:]]
    assert step[same & polyline].max() <= 0.5 + 1e-6


@needs_sumo
def test_crosswalks_stop_signs_and_signals(road: RoadMap) -> None:
    m = road.map
    cross = np.flatnonzero(m.kinds == MapFeatureKind.CROSSWALK)
    assert cross.size > 0 and np.all(m.points_xyz.lengths()[cross] == 4)
    signs = np.flatnonzero(m.kinds == MapFeatureKind.STOP_SIGN)
    assert signs.size > 0
    assert np.all(m.stop_sign_lane_ids.lengths()[signs] == 1)
    lane_ids = set(m.ids[m.kinds == MapFeatureKind.LANE].tolist())
    assert set(m.stop_sign_lane_ids.values.tolist()) <= lane_ids
    assert len(road.link_tls) > 0 and set(road.link_lane_id.tolist()) <= lane_ids
    # The stop point of a signal link is the start of the junction lane it controls.
    first = m.points_xyz.values[m.points_xyz.offsets[road.link_lane_id]]
    np.testing.assert_allclose(road.link_stop_xyz[:, :2], first[:, :2], atol=1e-6)
    assert {"traffic_light", "allway_stop"} <= set(road.junction_types)


@needs_sumo
def test_lane_boundaries_and_neighbours(road: RoadMap) -> None:
    m = road.map
    kinds = dict(zip(m.ids.tolist(), m.kinds.tolist()))
    road_lanes = np.flatnonzero((m.kinds == MapFeatureKind.LANE) & ~m.interpolating)
    # Every lane of a road has a boundary on each side: a road line or a road edge.
    assert np.all(m.left_boundaries.lengths()[road_lanes] >= 1)
    assert np.all(m.right_boundaries.lengths()[road_lanes] >= 1)
    for rows in (m.left_boundaries, m.right_boundaries, m.neighbor_boundaries):
        assert {kinds[i] for i in rows.values[:, 2].tolist()} <= {
            MapFeatureKind.ROAD_LINE,
            MapFeatureKind.ROAD_EDGE,
        }
    counts = m.points_xyz.lengths()
    owner = m.left_neighbors.row_index()
    nb = m.left_neighbors.values
    assert len(nb) > 0 and {kinds[i] for i in nb[:, 0].tolist()} == {MapFeatureKind.LANE}
    # Ranges cover both lanes fully.
    np.testing.assert_array_equal(nb[:, 2], counts[owner] - 1)
    np.testing.assert_array_equal(nb[:, 4], counts[nb[:, 0]] - 1)
    # Neighbourhood is symmetric: my left neighbour has me as its right neighbour.
    right_pairs = set(
        zip(
            m.right_neighbors.row_index().tolist(),
            m.right_neighbors.values[:, 0].tolist(),
        )
    )
    assert {(int(b), int(a)) for a, b in zip(owner, nb[:, 0])} == right_pairs
    assert len(m.neighbor_boundaries) == len(m.left_neighbors.values) + len(
        m.right_neighbors.values
    )


@needs_sumo
def test_polylines_are_cut_into_womd_length_pieces(road: RoadMap) -> None:
    m = road.map
    owner = m.points_xyz.row_index()
    seg = np.linalg.norm(np.diff(m.points_xyz.values[:, :2], axis=0), axis=1)
    length = np.bincount(
        owner[1:][owner[1:] == owner[:-1]], seg[owner[1:] == owner[:-1]], len(m.ids)
    )
    for kind, mean in PIECE_MEAN_M.items():
        # A feature's end cuts its last piece short, so pieces average under the drawn mean.
        assert length[m.kinds == kind].mean() <= mean
    lanes_cut = (m.kinds == MapFeatureKind.LANE).sum()
    assert lanes_cut > len(set(road.lane_ids.values()))  # some SUMO lanes became several
    # A SUMO lane maps to its first piece; the pieces after it enter from the one before.
    lanes = np.array(sorted(set(road.lane_ids.values())))
    nxt = [int(f) for f in lanes if m.exit_lane_ids[int(f)].tolist() == [int(f) + 1]]
    assert nxt and all(m.entry_lane_ids[f + 1].tolist() == [f] for f in nxt)


@needs_sumo
def test_speed_bumps_lie_across_slow_roads(road: RoadMap) -> None:
    m = road.map
    bumps = np.flatnonzero(m.kinds == MapFeatureKind.SPEED_BUMP)
    assert bumps.size > 0 and np.all(m.points_xyz.lengths()[bumps] == 4)
    lane_pts = m.points_xyz.values[
        np.repeat(m.kinds == MapFeatureKind.LANE, m.points_xyz.lengths()), :2
    ]
    for b in bumps:
        centre = m.points_xyz[int(b)][:, :2].mean(axis=0)
        assert np.hypot(*(lane_pts - centre).T).min() < 2.0  # over a lane
    # Drivers brake for the bump edge's limit; no trip starts or ends on it.
    assert not any(e.endswith(BUMP_SUFFIX) for e in road.vehicle_edges + road.walk_edges)
    bump_speeds = {
        round(float(s) * MPH_TO_MPS, 2)
        for s in m.speed_limit_mph[(m.kinds == MapFeatureKind.LANE) & ~m.interpolating]
    }
    assert round(BUMP_SPEED_MPS, 2) in bump_speeds


def test_trips_reach_only_what_a_short_route_reaches() -> None:
    # a -> b -> c -> far, and d -> a; nothing leads back to d, and far ends beyond the limit.
    edge_next = {"a": {"b"}, "b": {"c"}, "c": {"far"}, "d": {"a"}}
    length = {"a": 100.0, "b": 200.0, "c": 100.0, "d": 50.0, "far": TRIP_MAX_M}
    reach = _reach(edge_next, length, ["a", "b", "c", "d", "far"])
    assert reach["a"] == ("b", "c")  # c ends 400 m from a's start; far beyond TRIP_MAX_M
    assert reach["d"] == ("a", "b", "c")
    assert reach["far"] == ()  # a dead end: no trip starts there


def test_walks_join_sidewalks_within_reach() -> None:
    middles = {"a": (0.0, 0.0), "b": (WALK_MAX_M - 1.0, 0.0), "c": (WALK_MAX_M + 1.0, 0.0)}
    reach = _walk_reach(middles, ["c", "b", "a"])
    assert reach == {"a": ("b",), "b": ("a", "c"), "c": ("b",)}


@needs_sumo
def test_every_trip_of_the_network_has_a_route(road: RoadMap) -> None:
    assert road.vehicle_reach.keys() == set(road.vehicle_edges)
    starts = [e for e, ends in road.vehicle_reach.items() if ends]
    assert len(starts) > len(road.vehicle_edges) // 2
    # Roads into a dead end (the outer roads) start no trip: there is no turning round.
    assert len(starts) < len(road.vehicle_edges)
    assert set(road.walk_reach) == set(road.walk_edges)


def _red_s_per_road(net: Path) -> dict[tuple[str, str], float]:
    """(light, incoming road) -> seconds of its cycle with no green or yellow for the road."""
    root = ET.parse(net).getroot()
    links: dict[tuple[str, str], list[int]] = {}
    for c in root.iter("connection"):
        if c.get("tl") and not c.get("from", "").startswith(":"):
            links.setdefault((c.get("tl", ""), c.get("from", "")), []).append(
                int(c.get("linkIndex", "0"))
            )
    phases = {
        light.get("id", ""): [(float(p.get("duration", "0")), p.get("state", "")) for p in light]
        for light in root.iter("tlLogic")
    }
    return {
        key: sum(d for d, state in phases[key[0]] if not any(state[i] in "GgYy" for i in idx))
        for key, idx in links.items()
    }


@needs_sumo
def test_default_incoming_greens_leave_roads_red_past_the_teleport_time(tmp_path: Path) -> None:
    """Why INCOMING_GREEN_S: netconvert's default greens give every road of a four-road junction
    over 60 s of red (SUMO's --time-to-teleport), the chosen greens well under it."""
    spec = dataclasses.replace(draw_spec(7), signal_layout="incoming")
    ours = build_network(spec, tmp_path)
    default = tmp_path / "default.net.xml"
    cmd = netconvert_command(spec, tmp_path, default, incoming_green_s=None)
    subprocess.run(cmd, cwd=tmp_path, check=True, capture_output=True)
    for net, below in ((default, False), (ours, True)):
        red = _red_s_per_road(net)
        roads: Counter[str] = Counter(light for light, _ in red)
        four = [s for (light, _), s in red.items() if roads[light] == 4]
        assert four, "draw_spec(7) has a four-road signal"
        assert all((s < 60.0) is below for s in four), (net.name, four)
    cycles = {
        sum(float(p.get("duration", "0")) for p in light)
        for light in ET.parse(default).getroot().iter("tlLogic")
    }
    assert cycles == {90.0}  # netconvert's --tls.cycle.time
