"""Road networks: random generation with SUMO's ``netgenerate``/``netconvert`` and their
conversion to WOMD map features.

A network is drawn from a seed (a grid, spider or random town, or a corridor: an arterial with
side streets; 1-3 lanes per direction; several speed limits; traffic-light, priority,
priority-stop and all-way-stop junctions; sidewalks, crossings and sometimes bike lanes),
built by SUMO, then read back from its ``.net.xml`` into a
:class:`RoadMap`: the static :class:`~golfer.scenario.MapFeatures` of every scenario cut from it
plus the tables the simulation needs to fill tracks and dynamic signal states.
"""

from __future__ import annotations

import heapq
import itertools
import subprocess
import xml.etree.ElementTree as ET
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from golfer.constants import (
    MAP_POINT_SPACING_M,
    MPH_TO_MPS,
    LaneType,
    MapFeatureKind,
    RoadEdgeType,
    RoadLineType,
)
from golfer.csr import RaggedArray, offsets_from_counts
from golfer.errors import GolferError
from golfer.scenario import MapFeatures
from golfer.sim import _sumo
from golfer.sim.grid import Grid, write_plain
from golfer.sim.pieces import cut_map
from golfer.sim.polyline import offset_left, parse_shape, resample

LAYOUTS = ("grid", "spider", "rand", "corridor")
TOWN_LAYOUT_WEIGHTS = (0.45, 0.3, 0.25)
"""Shares of the town layouts (grid, spider, rand) among the networks that are no corridor."""
CORRIDOR_SHARE = 0.8
"""Share of the networks that are a corridor: a straight arterial (3 lanes each way, 50-70 km/h)
through 5-8 junctions with one-lane or two-lane side streets, and through traffic along it
(:data:`golfer.sim.runner.THROUGH_PER_S`). The towns' random trips load every junction of their
short blocks past what it passes, and their moving vehicles drive at half the real files'
speed; an arterial passes its traffic at the real files' speeds (docs/data.md)."""
CORRIDOR_JUNCTION_WEIGHTS = (0.3, 0.0, 0.7, 0.0)
"""Junction-type shares along a corridor: lights at some crossings, stop signs on the side
streets elsewhere; no all-way stops or plain priority junctions on an arterial."""
ARTERY_LANES = 3
"""Lanes each way of an arterial: with 2 its junctions pass fewer vehicles, and the scenes hold
fewer moving ones than the real files (docs/data.md)."""
ARTERY_SPEEDS_MPS = (13.89, 16.67, 19.44)
ARTERY_SPEED_WEIGHTS = (0.3, 0.4, 0.3)
SIDE_STREET_SPEEDS_MPS = (8.33, 11.11, 13.89)
SIDE_STREET_SPEED_WEIGHTS = (0.3, 0.4, 0.3)
SIDE_STREET_TWO_LANE_SHARE = 0.3
_SIDE_NODE_PREFIXES = ("top", "bottom")
"""netgenerate's names of the nodes a grid's attached side streets end at."""
JUNCTION_TYPES = ("traffic_light", "priority", "priority_stop", "allway_stop")
JUNCTION_WEIGHTS = (0.30, 0.10, 0.45, 0.15)
"""Shares of the junction types among a network's junctions of 3+ roads (quotas, see
:func:`junction_kinds`): as in US towns, most unsignalised junctions have stop signs."""
PROTECTED_SHARE = 0.75
"""Share of the networks whose signals give each road its own phase (netconvert's ``incoming``
layout): turns meet no oncoming traffic (they still yield to people on the crosswalk), and a
left-turn arrow is red through the other roads' phases. The other networks let opposite roads
go together (``opposites``), left turns yielding to oncoming traffic on the round green."""
INCOMING_GREEN_S = 12
"""Green time of each road's phase in the ``incoming`` layout: with netconvert's default greens a
cycle lasts 90 s (``--tls.cycle.time``), and each road of a four-road junction stands at red for
over 60 s of it, the time after which SUMO teleports the cars at its head
(``--time-to-teleport``)."""
SPEEDS_MPS = (8.33, 11.11, 13.89, 16.67, 19.44, 25.0)
"""Edge speed limits drawn per road (30, 40, 50, 60, 70 and 90 km/h)."""
SPEED_WEIGHTS = (0.05, 0.15, 0.3, 0.2, 0.15, 0.15)
FREEWAY_MIN_SPEED_MPS = 22.0
"""Lanes at least this fast are ``FREEWAY`` lanes, slower ones ``SURFACE_STREET``."""
DEFAULT_LANE_WIDTH_M = 3.2
PARKING_VCLASS = "custom1"
"""SUMO class of the kerbside parking lanes: no simulated vehicle may use them."""
PARKING_LANE_WIDTH_M = 2.4
PARKING_MAX_SPEED_MPS = 17.0
"""Roads at most this fast may have a parking lane along each kerb."""
BUMP_SHARE_RANGE = (0.5, 0.9)
"""Share of the slow roads (at most :data:`BUMP_MAX_ROAD_SPEED_MPS`) with a speed bump halfway
along, drawn per network."""
BUMP_MAX_ROAD_SPEED_MPS = 13.9
BUMP_MIN_EDGE_M = 50.0
BUMP_LENGTH_M = 4.0
BUMP_SPEED_MPS = 4.17
"""Speed limit over a bump (15 km/h): SUMO drivers brake for it as for any slower lane."""
BUMP_SUFFIX = "-bump"
"""Id suffix of the short edge a bump sits on (netconvert splits the road around it)."""


WALK_MAX_M = 300.0
"""Farthest a walk goes, between the middles of its first and last edges (straight line)."""
TRIP_MAX_M = 700.0
"""Longest trip, from the start of its first edge to the end of its last: trips across a whole
network take minutes, so traffic would still be building up when the recording starts, while
short ones reach a steady density within the warm-up."""


class NetworkBuildError(GolferError):
    """SUMO could not build a network from the drawn parameters (the caller draws again)."""


@dataclass(frozen=True)
class NetworkSpec:
    """Parameters a network was drawn with (for provenance and summaries)."""

    seed: int
    layout: str
    bike_lanes: bool
    args: tuple[str, ...]
    signal_layout: str = "opposites"


def draw_spec(seed: int) -> NetworkSpec:
    """Draw the netgenerate arguments of network ``seed`` (deterministic)."""
    rng = np.random.default_rng([seed, 0x4E7])
    layout = LAYOUTS[int(rng.choice(3, p=TOWN_LAYOUT_WEIGHTS))]
    # A stream of its own, so that every town network keeps the spec it had before corridors.
    if np.random.default_rng([seed, 0xC0D]).random() < CORRIDOR_SHARE:
        layout = "corridor"
    args = _layout_args(layout, rng)
    bike_lanes = bool(rng.random() < 0.4)
    signal_layout = "incoming" if rng.random() < PROTECTED_SHARE else "opposites"
    if layout == "corridor":
        # One phase per road would leave each arterial direction a quarter of the cycle.
        signal_layout = "opposites"
    return NetworkSpec(
        seed=seed,
        layout=layout,
        bike_lanes=bike_lanes,
        args=tuple(args),
        signal_layout=signal_layout,
    )


def arterial_routes(spec: NetworkSpec) -> tuple[tuple[str, ...], ...]:
    """The edge ids of corridor ``spec``'s arterial in driving order, one route each way (none
    for a town): netgenerate names a grid's row nodes ``A0``, ``B0``, ... between its ends
    ``left0`` and ``right0``, and an edge after the two nodes it joins."""
    if spec.layout != "corridor":
        return ()
    count = next(int(a.split("=")[1]) for a in spec.args if a.startswith("--grid.x-number="))
    nodes = ["left0", *(f"{chr(ord('A') + i)}0" for i in range(count)), "right0"]
    east = tuple(a + b for a, b in itertools.pairwise(nodes))
    west = tuple(b + a for a, b in itertools.pairwise(nodes))[::-1]
    return east, west


def _layout_args(layout: str, rng: np.random.Generator) -> list[str]:
    """netgenerate's arguments of ``layout``, drawn from ``rng``."""
    if layout == "corridor":
        # A grid one junction deep: the row is the arterial, the attached roads its side streets.
        return [
            "--grid",
            f"--grid.x-number={rng.integers(5, 9)}",
            "--grid.y-number=1",
            f"--grid.x-length={rng.uniform(150, 260):.1f}",
            f"--grid.attach-length={rng.uniform(90, 130):.1f}",
        ]
    if layout == "grid":
        args = [
            "--grid",
            f"--grid.x-number={rng.integers(3, 5)}",
            f"--grid.y-number={rng.integers(2, 4)}",
            f"--grid.x-length={rng.uniform(125, 210):.1f}",
            f"--grid.y-length={rng.uniform(125, 210):.1f}",
            f"--grid.attach-length={rng.uniform(85, 125):.1f}",
        ]
    elif layout == "spider":
        args = [
            "--spider",
            f"--spider.arm-number={rng.integers(3, 6)}",
            f"--spider.circle-number={rng.integers(1, 3)}",
            f"--spider.space-radius={rng.uniform(110, 180):.1f}",
            f"--spider.attach-length={rng.uniform(85, 125):.1f}",
        ]
        if rng.random() < 0.3:
            args.append("--spider.omit-center")
    else:
        args = [
            "--rand",
            f"--rand.iterations={rng.integers(12, 25)}",
            "--rand.min-distance=110",
            "--rand.max-distance=225",
            "--rand.min-angle=50",
        ]
        if rng.random() < 0.4:
            args.append("--rand.grid")
    return args


def junction_kinds(
    count: int, rng: np.random.Generator, weights: tuple[float, ...] = JUNCTION_WEIGHTS
) -> list[str]:
    """SUMO types of ``count`` junctions in random order, ``weights`` (one per
    :data:`JUNCTION_TYPES`) as quotas (the remainders drawn), so that every network mixes the
    types as the weights say: a draw per junction gives a network of a few junctions none of a
    type now and then."""
    exact = np.asarray(weights) * count
    quota = np.floor(exact).astype(np.int64)
    rest = int(count - quota.sum())
    if rest:
        extra = exact - quota
        quota[rng.choice(len(quota), size=rest, replace=False, p=extra / extra.sum())] += 1
    kinds = np.repeat(np.arange(len(quota)), quota)
    rng.shuffle(kinds)
    return [JUNCTION_TYPES[k] for k in kinds]


def _run(cmd: list[str], cwd: Path) -> None:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["(no output)"]
        raise NetworkBuildError(f"{Path(cmd[0]).name} failed: {tail[0]}")


def _add_parking_lane(edge: ET.Element, lanes: int) -> None:
    """Make lane 0 of ``edge`` a kerbside parking lane (its ``lanes`` driving lanes follow)."""
    edge.set("numLanes", str(lanes + 1))
    lane = ET.SubElement(edge, "lane")
    lane.set("index", "0")
    lane.set("allow", PARKING_VCLASS)
    lane.set("width", f"{PARKING_LANE_WIDTH_M}")


class _Road(NamedTuple):
    """What is drawn per road (both directions of a pair of nodes)."""

    lanes: int
    speed_mps: float
    artery: bool = False


def _draw_road(spec: NetworkSpec, ends: tuple[str, str], rng: np.random.Generator) -> _Road:
    """Lanes and speed of the road between ``ends``; a corridor's arterial is drawn once per
    network (:func:`_artery`), its side streets one-lane or two-lane and slow."""
    if spec.layout != "corridor":
        lanes = int(rng.choice(3, p=[0.2, 0.4, 0.4])) + 1
        return _Road(lanes, float(SPEEDS_MPS[int(rng.choice(len(SPEEDS_MPS), p=SPEED_WEIGHTS))]))
    if not any(end.startswith(_SIDE_NODE_PREFIXES) for end in ends):
        return _artery(spec)
    lanes = 1 + int(rng.random() < SIDE_STREET_TWO_LANE_SHARE)
    pick = int(rng.choice(len(SIDE_STREET_SPEEDS_MPS), p=SIDE_STREET_SPEED_WEIGHTS))
    return _Road(lanes, SIDE_STREET_SPEEDS_MPS[pick])


def _artery(spec: NetworkSpec) -> _Road:
    """The lanes and speed of corridor ``spec``'s arterial (the same all along it)."""
    rng = np.random.default_rng([spec.seed, 0x9A4])
    speed = ARTERY_SPEEDS_MPS[int(rng.choice(len(ARTERY_SPEEDS_MPS), p=ARTERY_SPEED_WEIGHTS))]
    return _Road(ARTERY_LANES, speed, artery=True)


def _set_road(edge: ET.Element, road: _Road, parking: bool) -> None:
    """Write ``road``'s lanes, speed, priority and parking lane (``parking``) into ``edge``."""
    edge.set("numLanes", str(road.lanes))
    edge.set("speed", f"{road.speed_mps:.2f}")
    # The faster (then wider) road is the major one: its traffic keeps going at priority
    # junctions and the minor roads get the stop signs (netgenerate gives every edge the
    # same priority). An arterial is the major road at every junction along it.
    priority = SPEEDS_MPS.index(road.speed_mps) * 4 + road.lanes + (100 if road.artery else 0)
    edge.set("priority", str(priority))
    edge.attrib.pop("type", None)
    if parking and road.speed_mps <= PARKING_MAX_SPEED_MPS:
        _add_parking_lane(edge, road.lanes)


def _randomise_plain(spec: NetworkSpec, prefix: Path) -> None:
    """Draw per-road lane counts, speeds and parking lanes and per-junction types in the plain
    XML files (networks with bike lanes get no parking lanes: SUMO would put the bike lane on
    the kerb side of them)."""
    rng = np.random.default_rng([spec.seed, 0x9A1])
    parking_rng = np.random.default_rng([spec.seed, 0x9A2])
    parking_share = 0.0 if spec.bike_lanes else float(parking_rng.uniform(0.6, 1.0))
    nodes_tree = ET.parse(f"{prefix}.nod.xml")
    edges_tree = ET.parse(f"{prefix}.edg.xml")
    edges = edges_tree.getroot().findall("edge")
    neighbours: dict[str, set[str]] = defaultdict(set)
    road_of: dict[frozenset[str], _Road] = {}
    parking_of: dict[frozenset[str], bool] = {}
    for edge in edges:
        a, b = edge.get("from", ""), edge.get("to", "")
        neighbours[a].add(b)
        neighbours[b].add(a)
        key = frozenset((a, b))
        if key not in road_of:
            road_of[key] = _draw_road(spec, (a, b), rng)
            parking_of[key] = bool(parking_rng.random() < parking_share)
        _set_road(edge, road_of[key], parking_of[key])
    _add_bumps(spec, nodes_tree.getroot(), edges, road_of)
    nodes = nodes_tree.getroot().findall("node")
    is_junction = [len(neighbours[n.get("id", "")]) >= 3 for n in nodes]
    weights = CORRIDOR_JUNCTION_WEIGHTS if spec.layout == "corridor" else JUNCTION_WEIGHTS
    # Drawn in node order, one kind per junction; the other nodes (ends, bends) are priority.
    kinds = iter(junction_kinds(sum(is_junction), rng, weights))
    for node, junction in zip(nodes, is_junction, strict=True):
        node.attrib.pop("tl", None)
        node.set("type", next(kinds) if junction else "priority")
    nodes_tree.write(f"{prefix}.nod.xml")
    edges_tree.write(f"{prefix}.edg.xml")


def _add_bumps(
    spec: NetworkSpec,
    nodes: ET.Element,
    edges: list[ET.Element],
    road_of: dict[frozenset[str], _Road],
) -> None:
    """Split a drawn share of the slow roads (no arterial) around a speed bump halfway along
    (both directions): a short edge ``<id>-bump`` with the bump's speed limit."""
    rng = np.random.default_rng([spec.seed, 0x9A3])
    share = float(rng.uniform(*BUMP_SHARE_RANGE))
    xy = {n.get("id", ""): (float(n.get("x", "0")), float(n.get("y", "0"))) for n in nodes}
    bumped = {
        key
        for key, road in sorted(road_of.items(), key=lambda kv: sorted(kv[0]))
        if road.speed_mps <= BUMP_MAX_ROAD_SPEED_MPS and not road.artery and rng.random() < share
    }
    for edge in edges:
        a, b = edge.get("from", ""), edge.get("to", "")
        if frozenset((a, b)) not in bumped or edge.get("shape"):
            continue
        length = float(np.hypot(xy[b][0] - xy[a][0], xy[b][1] - xy[a][1]))
        if length < BUMP_MIN_EDGE_M:
            continue
        edge_id, speed = edge.get("id", ""), edge.get("speed", "13.89")
        start = length / 2.0 - BUMP_LENGTH_M / 2.0
        # Both directions split at the same two nodes, named by the road's sorted ends.
        names = [f"{min(a, b)}.{max(a, b)}{BUMP_SUFFIX}{i}" for i in (0, 1)]
        if a > b:
            names.reverse()
        for pos, node, after, limit in (
            (start, names[0], edge_id + BUMP_SUFFIX, f"{BUMP_SPEED_MPS:.2f}"),
            (start + BUMP_LENGTH_M, names[1], edge_id + "-after", speed),
        ):
            split = ET.SubElement(edge, "split")
            split.set("pos", f"{pos:.2f}")
            split.set("id", node)
            split.set("speed", limit)
            split.set("idAfter", after)


def build_network(spec: NetworkSpec, workdir: Path) -> Path:
    """Build network ``spec`` in ``workdir`` with SUMO's tools (a grid's plain files written by
    :mod:`golfer.sim.grid`); returns the ``.net.xml`` path."""
    workdir.mkdir(parents=True, exist_ok=True)
    prefix = workdir / "plain"
    net = workdir / "net.net.xml"
    grid = Grid.from_args(spec.args)
    if grid is not None:
        write_plain(grid, prefix)  # what netgenerate would write, without starting it
    else:
        _run(netgenerate_command(spec, prefix), workdir)
    _randomise_plain(spec, prefix)
    _run(netconvert_command(spec, workdir, net), workdir)
    return net


def netgenerate_command(spec: NetworkSpec, prefix: Path) -> list[str]:
    """The ``netgenerate`` command that writes network ``spec``'s plain files at ``prefix``
    (for the layouts :mod:`golfer.sim.grid` does not write)."""
    return [
        _sumo.binary("netgenerate"),
        *spec.args,
        "--default.lanenumber=1",
        f"--plain-output-prefix={prefix}",
        f"--output-file={prefix.parent / 'raw.net.xml'}",
        *_common_args(spec),
    ]


def netconvert_command(
    spec: NetworkSpec,
    workdir: Path,
    out: Path,
    *,
    incoming_green_s: int | None = INCOMING_GREEN_S,
) -> list[str]:
    """The ``netconvert`` command that builds network ``spec`` from the plain files
    :func:`build_network` left in ``workdir`` into ``out`` (``incoming_green_s`` None:
    netconvert's default greens, for the tests that show why they are not used)."""
    prefix = workdir / "plain"
    cmd = [
        _sumo.binary("netconvert"),
        f"--node-files={prefix}.nod.xml",
        f"--edge-files={prefix}.edg.xml",
        "--sidewalks.guess",
        "--crossings.guess",
        "--junctions.corner-detail=5",
        "--tls.default-type=static",
        f"--tls.layout={spec.signal_layout}",
        f"--output-file={out}",
        *_common_args(spec),
    ]
    if spec.signal_layout == "incoming" and incoming_green_s is not None:
        cmd.append(f"--tls.green.time={incoming_green_s}")
    if spec.bike_lanes:
        cmd.append("--bikelanes.guess")
    return cmd


def _common_args(spec: NetworkSpec) -> list[str]:
    return ["--no-turnarounds", "--seed", str(spec.seed % 2**31), "--no-warnings"]


@dataclass(frozen=True, eq=False)
class RoadMap:
    """A network's WOMD map and the lookup tables that turn SUMO states into WOMD fields.

    Legend: L signal links, F map features.

    Attributes:
        map: the static map features (lanes, road lines, road edges, stop signs, crosswalks),
            polylines cut into WOMD-length pieces (:mod:`golfer.sim.pieces`).
        lane_ids: SUMO lane id -> WOMD id of the first piece of its lane (vehicle and bike
            lanes only).
        lane_edge: SUMO lane id -> index of its SUMO edge (for lane-change detection).
        tls_ids: traffic-light ids, in the order of ``link_tls``.
        link_tls: (L,) int64 index into ``tls_ids`` of each signal link.
        link_index: (L,) int64 position of the link in its light's state string.
        link_lane_id: (L,) int64 WOMD lane id of the junction lane the link controls (its
            first piece).
        link_stop_xyz: (L, 3) float64 stop point (start of that lane = end of its approach).
        link_arrow: (L,) bool the link turns left or back, so its light shows arrows.
        junction_types: SUMO type of every junction with 3+ roads.
        vehicle_edges: ids of normal edges that carry cars (origins/destinations of trips).
        bike_edges: ids of normal edges that allow bicycles.
        vehicle_reach: each of ``vehicle_edges`` -> the others a car can drive to from it
            within :data:`TRIP_MAX_M` (sorted); a trip to any other is too long or has no
            route (e.g. from the road into a dead end towards the inbound road out of it,
            with no turning round).
        bike_reach: the same for ``bike_edges`` and bicycles.
        walk_reach: each of ``walk_edges`` -> the others within :data:`WALK_MAX_M`.
        vehicle_lane_m: each of ``vehicle_edges`` -> the summed length of its car lanes, in
            metres (how often vehicle trips start and end on it).
        walk_edges: ids of normal edges with a sidewalk.
        parking_lanes: centre lines (V, 2) of the kerbside parking lanes (no map features: in
            WOMD, parked cars stand between the outer driving lane and the road edge).
        kerb_lanes: (SUMO lane id, length in metres) of the outermost car lane of every normal
            edge (where vehicles pull over for a short stop).
        sidewalks: centre lines (V, 2) of the sidewalks of normal edges (no map features, as in
            WOMD; people stand on them).
    """

    map: MapFeatures
    lane_ids: dict[str, int]
    lane_edge: dict[str, int]
    tls_ids: tuple[str, ...]
    link_tls: np.ndarray
    link_index: np.ndarray
    link_lane_id: np.ndarray
    link_stop_xyz: np.ndarray
    link_arrow: np.ndarray
    junction_types: tuple[str, ...]
    vehicle_edges: tuple[str, ...]
    bike_edges: tuple[str, ...]
    walk_edges: tuple[str, ...]
    vehicle_reach: dict[str, tuple[str, ...]] = field(default_factory=dict)
    bike_reach: dict[str, tuple[str, ...]] = field(default_factory=dict)
    walk_reach: dict[str, tuple[str, ...]] = field(default_factory=dict)
    vehicle_lane_m: dict[str, float] = field(default_factory=dict)
    parking_lanes: tuple[np.ndarray, ...] = ()
    kerb_lanes: tuple[tuple[str, float], ...] = ()
    sidewalks: tuple[np.ndarray, ...] = ()


def _allowed(lane: ET.Element) -> set[str] | None:
    """The vehicle classes a lane allows (``None``: all but those disallowed)."""
    allow = lane.get("allow")
    return set(allow.split()) if allow is not None else None


def _lane_kind(lane: ET.Element) -> str:
    allow = _allowed(lane)
    if allow is not None:
        if allow <= {"pedestrian"}:
            return "sidewalk"
        if allow <= {"bicycle"}:
            return "bike"
        if allow <= {PARKING_VCLASS}:
            return "parking"
    disallow = set((lane.get("disallow") or "").split())
    return "sidewalk" if "passenger" in disallow and "bicycle" in disallow else "road"


def _allows(lane: ET.Element, vclass: str) -> bool:
    allow = _allowed(lane)
    if allow is not None:
        return vclass in allow
    return vclass not in set((lane.get("disallow") or "").split())


class _FeatureSink:
    """Collects map features of all kinds before they are packed into ``MapFeatures``."""

    def __init__(self) -> None:
        self.kinds: list[int] = []
        self.types: list[int] = []
        self.shapes: list[np.ndarray] = []
        self.speed_mph: list[float] = []
        self.interpolating: list[bool] = []
        self.stop_lanes: list[list[int]] = []

    def add(
        self,
        kind: MapFeatureKind,
        type_: int,
        shape: np.ndarray,
        *,
        speed_mph: float = 0.0,
        interpolating: bool = False,
        stop_lanes: tuple[int, ...] = (),
    ) -> int:
        self.kinds.append(int(kind))
        self.types.append(int(type_))
        self.shapes.append(shape)
        self.speed_mph.append(speed_mph)
        self.interpolating.append(interpolating)
        self.stop_lanes.append(list(stop_lanes))
        return len(self.kinds) - 1


@dataclass(eq=False)
class _Edges:
    """What the normal and crossing edges of a ``.net.xml`` give, as read edge by edge."""

    sink: _FeatureSink = field(default_factory=_FeatureSink)
    lane_edge: dict[str, int] = field(default_factory=dict)
    lane_ids: dict[str, int] = field(default_factory=dict)
    vehicle_edges: list[str] = field(default_factory=list)
    bike_edges: list[str] = field(default_factory=list)
    walk_edges: list[str] = field(default_factory=list)
    class_lanes: dict[str, set[str]] = field(
        default_factory=lambda: {"passenger": set(), "bicycle": set()}
    )
    """Ids of the road lanes (normal and internal) each trip vehicle class may drive on."""
    edge_length_m: dict[str, float] = field(default_factory=dict)
    """Normal edge id -> its length (its first lane's)."""
    edge_middle_xy: dict[str, tuple[float, float]] = field(default_factory=dict)
    """Normal edge id -> the middle point of its first lane."""
    edge_lanes: list[tuple[ET.Element, list[ET.Element]]] = field(default_factory=list)
    """Normal (and internal) edges with their road lanes in index order (kerb first)."""
    parking_lanes: list[np.ndarray] = field(default_factory=list)
    parking_width: dict[str, float] = field(default_factory=dict)
    kerb_lanes: list[tuple[str, float]] = field(default_factory=list)
    vehicle_lane_m: dict[str, float] = field(default_factory=dict)
    """Each of ``vehicle_edges`` -> the summed length of its lanes that cars may drive on."""
    sidewalks: list[np.ndarray] = field(default_factory=list)

    def add_crossing(self, edge: ET.Element) -> None:
        # netconvert guesses crossings at the nodes around a bump too; people still cross
        # there, but the map, as WOMD's, shows the bump, not a crosswalk.
        if BUMP_SUFFIX in edge.get("id", ""):
            return
        for lane in edge.findall("lane"):
            centre = parse_shape(lane.get("shape", ""))
            half = float(lane.get("width", "4")) / 2.0
            left = offset_left(centre[[0, -1]], half)
            right = offset_left(centre[[0, -1]], -half)
            polygon = np.stack([left[0], left[1], right[1], right[0]])
            self.sink.add(MapFeatureKind.CROSSWALK, 0, polygon)

    def add_lanes(self, edge: ET.Element, edge_number: int, lanes: list[ET.Element]) -> None:
        """Lane features of a normal or internal edge; parking lanes and sidewalks aside."""
        function = edge.get("function", "")
        road_lanes = []
        shapes = [parse_shape(lane.get("shape", "")) for lane in lanes]
        for lane, shape in zip(lanes, shapes, strict=True):
            kind = _lane_kind(lane)
            if kind == "sidewalk":
                if function == "":
                    self.sidewalks.append(shape)
                continue
            if kind == "parking":
                self.parking_lanes.append(shape)
                width = float(lane.get("width", PARKING_LANE_WIDTH_M))
                self.parking_width[edge.get("id", "")] = width
                continue
            if len(shape) < 2:
                continue
            lane_id = lane.get("id", "")
            speed = float(lane.get("speed", "13.89"))
            if kind == "bike":
                lane_type = LaneType.BIKE_LANE
            elif speed >= FREEWAY_MIN_SPEED_MPS:
                lane_type = LaneType.FREEWAY
            else:
                lane_type = LaneType.SURFACE_STREET
            self.lane_ids[lane_id] = self.sink.add(
                MapFeatureKind.LANE,
                lane_type,
                shape,
                speed_mph=speed / MPH_TO_MPS,
                interpolating=function == "internal",
            )
            self.lane_edge[lane_id] = edge_number
            for vclass, ids in self.class_lanes.items():
                if _allows(lane, vclass):
                    ids.add(lane_id)
            road_lanes.append(lane)
        if function == "":
            if lanes:
                first = shapes[0]
                self.edge_length_m[edge.get("id", "")] = float(lanes[0].get("length", "0"))
                middle = first[len(first) // 2] if len(first) else (0.0, 0.0)
                self.edge_middle_xy[edge.get("id", "")] = (float(middle[0]), float(middle[1]))
            bump = edge.get("id", "").endswith(BUMP_SUFFIX)
            if bump:
                self._add_bump(road_lanes)
            self._add_normal(edge, lanes, road_lanes, trips=not bump)

    def _add_bump(self, road_lanes: list[ET.Element]) -> None:
        """The speed-bump polygon over the lanes of a bump edge."""
        if not road_lanes:
            return
        ordered = sorted(road_lanes, key=lambda e: int(e.get("index", "0")))
        outer = []
        for lane, side in ((ordered[0], -1.0), (ordered[-1], 1.0)):
            half = float(lane.get("width", DEFAULT_LANE_WIDTH_M)) / 2.0
            outer.append(offset_left(parse_shape(lane.get("shape", ""))[[0, -1]], side * half))
        right, left = outer
        polygon = np.stack([right[0], right[1], left[1], left[0]])
        self.sink.add(MapFeatureKind.SPEED_BUMP, 0, polygon)

    def _add_normal(
        self,
        edge: ET.Element,
        lanes: list[ET.Element],
        road_lanes: list[ET.Element],
        *,
        trips: bool = True,
    ) -> None:
        """Trip origins and destinations (``trips``) and the kerb lane of a normal edge."""
        edge_id = edge.get("id", "")
        if trips:
            car_lanes = [lane for lane in lanes if _allows(lane, "passenger")]
            if car_lanes:
                self.vehicle_edges.append(edge_id)
                self.vehicle_lane_m[edge_id] = sum(float(ln.get("length", "0")) for ln in car_lanes)
            if any(_allows(lane, "bicycle") for lane in lanes):
                self.bike_edges.append(edge_id)
            if any(_lane_kind(lane) == "sidewalk" for lane in lanes):
                self.walk_edges.append(edge_id)
        if road_lanes:
            ordered = sorted(road_lanes, key=lambda e: int(e.get("index", "0")))
            self.edge_lanes.append((edge, ordered))
            kerb = next((ln for ln in ordered if _allows(ln, "passenger")), None)
            if kerb is not None:
                self.kerb_lanes.append((kerb.get("id", ""), float(kerb.get("length", "0"))))


def _read_edges(root: ET.Element) -> _Edges:
    edges = _Edges()
    for edge_number, edge in enumerate(root.iter("edge")):
        function = edge.get("function", "")
        if function == "crossing":
            edges.add_crossing(edge)
        elif function in ("", "internal"):
            edges.add_lanes(edge, edge_number, edge.findall("lane"))
    return edges


@dataclass(eq=False)
class _Boundaries:
    """Per lane feature: its (boundary feature, line type) on each side, and its same-direction
    neighbours as (neighbour, line between, line type)."""

    left_of: dict[int, list[tuple[int, int]]] = field(default_factory=lambda: defaultdict(list))
    right_of: dict[int, list[tuple[int, int]]] = field(default_factory=lambda: defaultdict(list))
    left_nb: dict[int, list[tuple[int, int, int]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    right_nb: dict[int, list[tuple[int, int, int]]] = field(
        default_factory=lambda: defaultdict(list)
    )


def _lane_boundaries(edges: _Edges) -> _Boundaries:
    """Road lines and road edges along normal edges, from the lane outlines; each lane records
    its boundaries and same-direction neighbours (point ranges are filled in after resampling)."""
    sink, out = edges.sink, _Boundaries()
    normal_pairs = {(e.get("from"), e.get("to")): e.get("id", "") for e, _ in edges.edge_lanes}
    yellow_of: dict[frozenset[str], int] = {}
    pending_yellow: list[tuple[int, frozenset[str]]] = []
    for edge, lanes in edges.edge_lanes:
        edge_id = edge.get("id", "")
        opposite = normal_pairs.get((edge.get("to"), edge.get("from")))
        for i, lane in enumerate(lanes):
            me = edges.lane_ids[lane.get("id", "")]
            shape = parse_shape(lane.get("shape", ""))
            half = float(lane.get("width", DEFAULT_LANE_WIDTH_M)) / 2.0
            if i == 0:
                # The kerb lies beyond the parking lane, where there is one.
                kerb_line = offset_left(shape, -half - edges.parking_width.get(edge_id, 0.0))
                curb = sink.add(MapFeatureKind.ROAD_EDGE, RoadEdgeType.BOUNDARY, kerb_line)
                out.right_of[me].append((curb, RoadLineType.UNKNOWN))
            if i + 1 < len(lanes):
                bike_side = _lane_kind(lane) == "bike" or _lane_kind(lanes[i + 1]) == "bike"
                line = (
                    RoadLineType.SOLID_SINGLE_WHITE
                    if bike_side
                    else RoadLineType.BROKEN_SINGLE_WHITE
                )
                between = sink.add(MapFeatureKind.ROAD_LINE, line, offset_left(shape, half))
                out.left_of[me].append((between, line))
                out.right_of[edges.lane_ids[lanes[i + 1].get("id", "")]].append((between, line))
            elif opposite is None:
                curb = sink.add(
                    MapFeatureKind.ROAD_EDGE, RoadEdgeType.BOUNDARY, offset_left(shape, half)
                )
                out.left_of[me].append((curb, RoadLineType.UNKNOWN))
            else:
                pair = frozenset((edge_id, opposite))
                if edge_id < opposite:
                    yellow_of[pair] = sink.add(
                        MapFeatureKind.ROAD_LINE,
                        RoadLineType.SOLID_SINGLE_YELLOW,
                        offset_left(shape, half),
                    )
                pending_yellow.append((me, pair))
    for me, pair in pending_yellow:
        if pair in yellow_of:
            out.left_of[me].append((yellow_of[pair], RoadLineType.SOLID_SINGLE_YELLOW))
    _add_neighbours(edges, out)
    return out


def _add_neighbours(edges: _Edges, out: _Boundaries) -> None:
    """Neighbours: lanes of one edge, the next index to the left, with the line between them."""
    for _, lanes in edges.edge_lanes:
        ids = [edges.lane_ids[lane.get("id", "")] for lane in lanes]
        for lo, hi in itertools.pairwise(ids):
            between, between_type = out.left_of[lo][0]
            out.left_nb[lo].append((hi, between, between_type))
            out.right_nb[hi].append((lo, between, between_type))


class _Link(NamedTuple):
    """One signal link: a junction lane a traffic light controls."""

    tls: str
    position: int
    """Index in the light's state string."""
    feature: int
    """Feature index of the junction lane."""
    stop_xy: np.ndarray
    arrow: bool


@dataclass(eq=False)
class _Connections:
    """Lane connectivity, signal links and which normal edge leads to which."""

    exits: dict[int, set[int]] = field(default_factory=lambda: defaultdict(set))
    entries: dict[int, set[int]] = field(default_factory=lambda: defaultdict(set))
    links: list[_Link] = field(default_factory=list)
    edge_next: dict[str, dict[str, set[str]]] = field(
        default_factory=lambda: defaultdict(lambda: defaultdict(set))
    )
    """Vehicle class -> normal edge -> the normal edges one junction on for that class."""


def _read_connections(root: ET.Element, edges: _Edges) -> _Connections:
    """Lane connectivity, signal links and stop signs (added to the sink) from the connections."""
    out = _Connections()
    lane_ids, sink = edges.lane_ids, edges.sink
    stop_lanes: dict[str, int] = {}
    for conn in root.iter("connection"):
        src = f"{conn.get('from')}_{conn.get('fromLane')}"
        via = conn.get("via")
        to_lane = f"{conn.get('to')}_{conn.get('toLane')}"
        dst = via if via else to_lane
        if src not in lane_ids or dst not in lane_ids:
            continue
        if not src.startswith(":") and not to_lane.startswith(":"):
            for vclass, ids in edges.class_lanes.items():
                if src in ids and to_lane in ids:
                    out.edge_next[vclass][conn.get("from", "")].add(conn.get("to", ""))
        a, b = lane_ids[src], lane_ids[dst]
        out.exits[a].add(b)
        out.entries[b].add(a)
        tls = conn.get("tl")
        if tls is not None and via:
            stop = sink.shapes[b][0]
            # SUMO directions "l" (left) and "t" (turn around) get arrow heads, as in the US.
            arrow = conn.get("dir", "") in ("l", "t")
            out.links.append(_Link(tls, int(conn.get("linkIndex", "0")), b, stop, arrow))
        # SUMO's link states: "s" stop (priority_stop minor road), "w" all-way stop.
        if not src.startswith(":") and conn.get("state", "") in ("s", "w"):
            stop_lanes[src] = a
    for _, feature in sorted(stop_lanes.items()):
        end = sink.shapes[feature][-1:]
        sink.add(MapFeatureKind.STOP_SIGN, 0, end, stop_lanes=(feature,))
    out.links.sort(key=lambda link: (link.tls, link.position))
    return out


def _reach(
    edge_next: dict[str, set[str]], length_m: dict[str, float], trip_edges: list[str]
) -> dict[str, tuple[str, ...]]:
    """Each trip edge -> the other trip edges whose end a route from its start reaches within
    :data:`TRIP_MAX_M` (sorted)."""
    trips = set(trip_edges)
    out: dict[str, tuple[str, ...]] = {}
    for origin in trip_edges:
        # Dijkstra over edges; an edge's distance is where it ends, from the origin's start.
        best = {origin: length_m.get(origin, 0.0)}
        heap = [(best[origin], origin)]
        while heap:
            at, edge = heapq.heappop(heap)
            if at > best[edge]:
                continue
            for nxt in edge_next.get(edge, ()):
                end = at + length_m.get(nxt, 0.0)
                if end <= TRIP_MAX_M and end < best.get(nxt, np.inf):
                    best[nxt] = end
                    heapq.heappush(heap, (end, nxt))
        out[origin] = tuple(sorted((best.keys() & trips) - {origin}))
    return out


def _walk_reach(
    middle_xy: dict[str, tuple[float, float]], walk_edges: list[str]
) -> dict[str, tuple[str, ...]]:
    """Each walk edge -> the other walk edges within :data:`WALK_MAX_M` of it (sorted)."""
    ordered = sorted(walk_edges)
    if not ordered:
        return {}
    xy = np.array([middle_xy.get(e, (0.0, 0.0)) for e in ordered])
    near = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2) <= WALK_MAX_M
    np.fill_diagonal(near, False)
    return {e: tuple(ordered[k] for k in np.flatnonzero(near[i])) for i, e in enumerate(ordered)}


def _resampled_points(sink: _FeatureSink) -> tuple[np.ndarray, np.ndarray]:
    """Every feature's points, polylines (lanes, lines, edges) resampled ~0.5 m apart, polygons
    and stop signs as they are: (offsets (F + 1,), points (N, 3) with z = 0)."""
    kinds = np.array(sink.kinds, dtype=np.int8)
    counts = np.array([len(s) for s in sink.shapes], dtype=np.int64)
    points = np.concatenate(sink.shapes) if sink.shapes else np.zeros((0, 2))
    polyline = np.isin(
        kinds, [MapFeatureKind.LANE, MapFeatureKind.ROAD_LINE, MapFeatureKind.ROAD_EDGE]
    )
    poly_idx = np.flatnonzero(polyline)
    sel = polyline[np.repeat(np.arange(len(counts)), counts)]  # (N,) points of polylines
    sub_offsets = offsets_from_counts(counts[poly_idx])
    new_pts, new_offsets = resample(points[sel], sub_offsets, MAP_POINT_SPACING_M)
    new_counts = counts.copy()
    new_counts[poly_idx] = np.diff(new_offsets)
    out_offsets = offsets_from_counts(new_counts)
    out_pts = np.zeros((out_offsets[-1], 3), dtype=np.float64)
    owner = np.repeat(np.arange(len(counts)), new_counts)
    is_poly_point = polyline[owner]
    out_pts[is_poly_point, :2] = new_pts
    out_pts[~is_poly_point, :2] = points[~sel]
    return out_offsets, out_pts


def _pack_features(edges: _Edges, bounds: _Boundaries, conns: _Connections) -> MapFeatures:
    """The sink's features with their points, connectivity, boundaries and neighbours."""
    sink = edges.sink
    out_offsets, out_pts = _resampled_points(sink)
    n = len(sink.kinds)
    last = np.diff(out_offsets) - 1  # index of each feature's last point after resampling

    def boundary_rows(table: dict[int, list[tuple[int, int]]]) -> RaggedArray:
        rows = [[(0, int(last[f]), b, t) for b, t in table.get(f, ())] for f in range(n)]
        return RaggedArray.from_rows(rows, np.int64, (4,))

    def neighbour_rows(table: dict[int, list[tuple[int, int, int]]]) -> list[list[tuple[int, ...]]]:
        return [
            [(nb, 0, int(last[f]), 0, int(last[nb])) for nb, _, _ in table.get(f, ())]
            for f in range(n)
        ]

    entry = RaggedArray.from_rows([sorted(conns.entries.get(f, ())) for f in range(n)], np.int64)
    exit_ = RaggedArray.from_rows([sorted(conns.exits.get(f, ())) for f in range(n)], np.int64)
    stop = RaggedArray.from_rows(sink.stop_lanes, np.int64)
    left_b, right_b = boundary_rows(bounds.left_of), boundary_rows(bounds.right_of)
    left_n = RaggedArray.from_rows(neighbour_rows(bounds.left_nb), np.int64, (5,))
    right_n = RaggedArray.from_rows(neighbour_rows(bounds.right_nb), np.int64, (5,))
    # One boundary segment per neighbour row: left rows first, then right rows.
    nb_bounds = [
        [(0, int(last[f]), line, line_type)]
        for table in (bounds.left_nb, bounds.right_nb)
        for f in range(n)
        for _, line, line_type in table.get(f, ())
    ]
    nb_b = RaggedArray.from_rows(nb_bounds, np.int64, (4,))
    return MapFeatures(
        ids=np.arange(n, dtype=np.int64),
        kinds=np.array(sink.kinds, dtype=np.int8),
        types=np.array(sink.types, dtype=np.int8),
        points_xyz=RaggedArray(out_offsets, out_pts),
        speed_limit_mph=np.array(sink.speed_mph, dtype=np.float32),
        interpolating=np.array(sink.interpolating, dtype=np.bool_),
        entry_lane_ids=entry,
        exit_lane_ids=exit_,
        stop_sign_lane_ids=stop,
        left_boundaries=left_b,
        right_boundaries=right_b,
        left_neighbors=left_n,
        right_neighbors=right_n,
        neighbor_boundaries=nb_b,
    )


def _junction_types(root: ET.Element, edges: _Edges) -> tuple[str, ...]:
    """SUMO type of every junction where 3+ roads meet, in junction-id order."""
    junction_type = {j.get("id", ""): j.get("type", "") for j in root.iter("junction")}
    roads_at: dict[str, set[str]] = defaultdict(set)
    for edge, _ in edges.edge_lanes:
        node_a, node_b = edge.get("from", ""), edge.get("to", "")
        roads_at[node_a].add(node_b)
        roads_at[node_b].add(node_a)
    return tuple(
        junction_type[node] for node in sorted(junction_type) if len(roads_at.get(node, ())) >= 3
    )


def read_road_map(net_path: Path) -> RoadMap:
    """Convert a SUMO ``.net.xml`` into a :class:`RoadMap` (map points ~0.5 m apart)."""
    root = ET.parse(net_path).getroot()
    edges = _read_edges(root)
    bounds = _lane_boundaries(edges)
    conns = _read_connections(root, edges)
    # Lanes, road lines and road edges are cut into WOMD-length pieces; SUMO lanes name the
    # first piece of theirs (lane changes are told apart by lane, so one id per SUMO lane).
    pieces = cut_map(_pack_features(edges, bounds, conns))
    links = conns.links
    tls_ids = tuple(sorted({link.tls for link in links}))
    tls_pos = {t: i for i, t in enumerate(tls_ids)}
    return RoadMap(
        map=pieces.features,
        lane_ids={lane: int(pieces.first[f]) for lane, f in edges.lane_ids.items()},
        lane_edge=edges.lane_edge,
        tls_ids=tls_ids,
        link_tls=np.array([tls_pos[link.tls] for link in links], dtype=np.int64),
        link_index=np.array([link.position for link in links], dtype=np.int64),
        link_lane_id=pieces.first[np.array([link.feature for link in links], dtype=np.int64)],
        link_stop_xyz=np.array(
            [[link.stop_xy[0], link.stop_xy[1], 0.0] for link in links], dtype=np.float64
        ).reshape(-1, 3),
        link_arrow=np.array([link.arrow for link in links], dtype=np.bool_),
        junction_types=_junction_types(root, edges),
        vehicle_edges=tuple(edges.vehicle_edges),
        bike_edges=tuple(edges.bike_edges),
        walk_edges=tuple(edges.walk_edges),
        vehicle_reach=_reach(
            conns.edge_next["passenger"], edges.edge_length_m, edges.vehicle_edges
        ),
        bike_reach=_reach(conns.edge_next["bicycle"], edges.edge_length_m, edges.bike_edges),
        walk_reach=_walk_reach(edges.edge_middle_xy, edges.walk_edges),
        vehicle_lane_m=edges.vehicle_lane_m,
        parking_lanes=tuple(edges.parking_lanes),
        kerb_lanes=tuple(edges.kerb_lanes),
        sidewalks=tuple(edges.sidewalks),
    )
