"""Objects that stand still: parked cars along kerbs and in lots beside the road, and pedestrians
standing on sidewalks.

Legend: P static objects, V points of one polyline, N map points. SUMO never moves them (no
simulated vehicle may use a parking lane), so they are drawn once per network and added to every
window; what moves around them is SUMO's traffic. They cost no simulation time, which is how a
scenario reaches WOMD's density (most real tracks are parked cars and standing people).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from golfer.constants import MAP_POINT_SPACING_M, MapFeatureKind, RoadEdgeType
from golfer.csr import RaggedArray
from golfer.scenario import MapFeatures
from golfer.sim.polyline import resample
from golfer.sim.traffic import KIND_INDEX

SLOT_LENGTH_M = 6.0
"""Kerb length per parking space."""
END_CLEARANCE_M = 6.0
"""No parking this close to either end of a lane (junctions and crossings)."""
OCCUPANCY_RANGE = (0.3, 0.7)
"""Share of spaces taken, drawn per network: fuller kerbs leave too few of a scene's vehicles
moving (against the three real scenes of ``../shared/womd``, see docs/data.md)."""
LOT_SLOT_WIDTH_M = 2.8
"""Kerb length per space of a lot row (cars stand across it, nose in or out)."""
LOT_SETBACK_M = (5.0, 8.0)
"""Distance of a lot row from the road edge beside it, drawn per network."""
LOT_SHARE_RANGE = (0.2, 0.5)
"""Share of road-edge pieces with a lot row beside them, drawn per network."""
LOT_OCCUPANCY_RANGE = (0.3, 0.8)
LOT_PIECE_M = 30.0
"""Road edges are cut into pieces this long; each piece has a lot row or not."""
LOT_LANE_CLEARANCE_M = 6.0
"""A lot space keeps this far from every lane centre line (roads, junctions)."""
LOT_EDGE_CLEARANCE_M = 3.0
"""... and this far from every road edge and crosswalk point."""
LOT_DEPTH_M = 7.0
"""Depth across a lot row of the outline drawn round it (a road edge, as WOMD maps draw the
edges of parking lots): the cars' length and a margin."""
STANDING_PER_M_RANGE = (1.0 / 90.0, 1.0 / 40.0)
"""Pedestrians standing on the sidewalks per metre of sidewalk, drawn per network."""


@dataclass(frozen=True, eq=False)
class StaticObjects:
    """Objects of one network that stand still for the whole simulation.

    Attributes:
        x, y: (P,) float64 box centre, metres.
        heading: (P,) float32 radians, counterclockwise from +x.
        kind: (P,) int64 index into :data:`golfer.sim.traffic.ALL_KINDS`.
    """

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    kind: np.ndarray

    @property
    def num_objects(self) -> int:
        return int(self.x.shape[0])

    @classmethod
    def none(cls) -> StaticObjects:
        return cls(np.zeros(0), np.zeros(0), np.zeros(0, np.float32), np.zeros(0, np.int64))

    @classmethod
    def concat(cls, parts: Sequence[StaticObjects]) -> StaticObjects:
        if not parts:
            return cls.none()
        return cls(
            x=np.concatenate([p.x for p in parts]),
            y=np.concatenate([p.y for p in parts]),
            heading=np.concatenate([p.heading for p in parts]).astype(np.float32),
            kind=np.concatenate([p.kind for p in parts]).astype(np.int64),
        )


def _arc(shape: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments (V - 1, 2), their lengths (V - 1,) and the arc length at each point (V,)."""
    seg = np.diff(shape[:, :2], axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    return seg, seg_len, np.concatenate([[0.0], np.cumsum(seg_len)])


def _along(shape: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(S, 2) points at arc lengths ``s`` of the (V, 2) polyline ``shape`` and their headings."""
    seg, seg_len, arc = _arc(shape)
    index = np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(seg) - 1)
    t = (s - arc[index]) / np.where(seg_len[index] > 0, seg_len[index], 1.0)
    xy = shape[index, :2] + seg[index] * t[:, None]
    return xy, np.arctan2(seg[index, 1], seg[index, 0])


def _slots(shape: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres (x, y) and headings of the parking spaces along one (V, 2) lane centre line."""
    length = _arc(shape)[2][-1]
    usable = length - 2.0 * END_CLEARANCE_M
    n = int(usable // SLOT_LENGTH_M)
    if n <= 0 or len(shape) < 2:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    s = END_CLEARANCE_M + (usable - n * SLOT_LENGTH_M) / 2.0 + SLOT_LENGTH_M * (np.arange(n) + 0.5)
    xy, heading = _along(shape, s)
    return xy[:, 0], xy[:, 1], heading


def park_cars(parking_lanes: Sequence[np.ndarray], rng: np.random.Generator) -> StaticObjects:
    """Fill a drawn share of the spaces of ``parking_lanes`` with slightly uneven parked cars."""
    if not parking_lanes:
        return StaticObjects.none()
    occupancy = rng.uniform(*OCCUPANCY_RANGE)
    parts = [_slots(shape) for shape in parking_lanes]
    x = np.concatenate([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    heading = np.concatenate([p[2] for p in parts])
    taken = rng.random(len(x)) < occupancy
    n = int(taken.sum())
    along = rng.uniform(-0.6, 0.6, n)
    across = rng.uniform(-0.25, 0.25, n)
    h = heading[taken]
    c, s = np.cos(h), np.sin(h)
    return StaticObjects(
        x=x[taken] + along * c - across * s,
        y=y[taken] + along * s + across * c,
        heading=(h + rng.normal(0.0, 0.03, n)).astype(np.float32),
        kind=np.full(n, KIND_INDEX["car"], dtype=np.int64),
    )


def _polylines(features: MapFeatures, kind: MapFeatureKind) -> list[np.ndarray]:
    """(V, 3) points of every feature of ``kind``."""
    return [features.points_xyz[int(f)] for f in np.flatnonzero(features.kinds == kind)]


def _clear_of(features: MapFeatures, xy: np.ndarray) -> np.ndarray:
    """(S,) bool: points ``xy`` (S, 2) clear of lanes, road edges and crosswalks."""
    ok = np.ones(len(xy), dtype=np.bool_)
    owner_kind = features.kinds[features.points_xyz.row_index()]
    for kinds, clearance in (
        ((MapFeatureKind.LANE,), LOT_LANE_CLEARANCE_M),
        ((MapFeatureKind.ROAD_EDGE, MapFeatureKind.CROSSWALK), LOT_EDGE_CLEARANCE_M),
    ):
        pts = features.points_xyz.values[np.isin(owner_kind, kinds), :2]
        if len(pts) and len(xy):
            ok &= cKDTree(pts).query(xy, distance_upper_bound=clearance)[0] > clearance
    return ok


def _lot_slots(
    features: MapFeatures, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres (S, 2), headings (S,) and row numbers (S,) of the lot spaces beside a drawn share
    of road edges (numbered by road edge and side, in order along it)."""
    share, setback = rng.uniform(*LOT_SHARE_RANGE), rng.uniform(*LOT_SETBACK_M)
    xy_parts, heading_parts, row_parts = [], [], []
    for number, shape in enumerate(_polylines(features, MapFeatureKind.ROAD_EDGE)):
        length = _arc(shape)[2][-1] if len(shape) >= 2 else 0.0
        for lo in np.arange(0.0, length - LOT_SLOT_WIDTH_M, LOT_PIECE_M):
            if rng.random() >= share:
                continue
            s = np.arange(
                lo + LOT_SLOT_WIDTH_M / 2, min(lo + LOT_PIECE_M, length), LOT_SLOT_WIDTH_M
            )
            xy, along = _along(shape, s)
            for side in (1.0, -1.0):  # the side facing away from the road survives the check
                normal = np.stack([-np.sin(along), np.cos(along)], axis=1) * side
                xy_parts.append(xy + setback * normal)
                heading_parts.append(along + side * np.pi / 2)
                row_parts.append(np.full(len(s), 2 * number + (side < 0)))
    if not xy_parts:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64)
    xy, heading = np.concatenate(xy_parts), np.concatenate(heading_parts)
    row = np.concatenate(row_parts)
    keep = _clear_of(features, xy)
    xy, heading, row = xy[keep], heading[keep], row[keep]
    # Rows of neighbouring edges may overlap: a space within one slot of an earlier one goes.
    taken = np.zeros(len(xy), dtype=np.bool_)
    for _, j in cKDTree(xy).query_pairs(LOT_SLOT_WIDTH_M * 0.9) if len(xy) else ():
        taken[j] = True
    return xy[~taken], heading[~taken], row[~taken]


def _outline(xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Closed outline (V, 2), points about 0.5 m apart, round the spaces ``xy`` (S, 2) of one
    row in order along it, cars standing along ``heading`` (S,): :data:`LOT_DEPTH_M` deep,
    half a space beyond the end ones."""
    across = np.stack([np.cos(heading), np.sin(heading)], axis=1) * (LOT_DEPTH_M / 2)
    ends = np.stack([-np.sin(heading[[0, -1]]), np.cos(heading[[0, -1]])], axis=1)
    # The row's direction at each end, pointing away from the other spaces.
    way = np.sign(np.sum(ends * (xy[-1] - xy[0]), axis=1, keepdims=True) + 1e-9)
    ends = ends * way * np.array([[-1.0], [1.0]]) * (LOT_SLOT_WIDTH_M / 2)
    line = np.concatenate([xy[:1] + ends[:1], xy, xy[-1:] + ends[1:]])
    off = np.concatenate([across[:1], across, across[-1:]])
    corners = np.concatenate([line + off, (line - off)[::-1], line[:1] + off[:1]])
    pts, _ = resample(corners, np.array([0, len(corners)]), MAP_POINT_SPACING_M)
    return pts


@dataclass(frozen=True, eq=False)
class Lots:
    """The parked cars of a network's lots and the outlines of the lot rows they stand in.

    Attributes:
        cars: the parked cars.
        outlines: closed (V, 2) outlines of the rows (each a road edge in the map), 0.5 m apart.
    """

    cars: StaticObjects
    outlines: tuple[np.ndarray, ...]

    def on_map(self, features: MapFeatures) -> MapFeatures:
        """``features`` (ids ``arange(F)``) with the outlines after them as road edges, ids
        ``F ..``, with no boundaries or neighbours of their own."""
        n, f = len(self.outlines), features.num_features
        if not n:
            return features
        xyz = np.concatenate([np.column_stack([o, np.zeros(len(o))]) for o in self.outlines])

        def grown(rows: RaggedArray) -> RaggedArray:
            return RaggedArray(
                np.concatenate([rows.offsets, np.full(n, rows.offsets[-1])]), rows.values
            )

        pts = features.points_xyz
        return MapFeatures(
            ids=np.arange(f + n, dtype=np.int64),
            kinds=np.concatenate([features.kinds, np.full(n, MapFeatureKind.ROAD_EDGE, np.int8)]),
            types=np.concatenate([features.types, np.full(n, RoadEdgeType.BOUNDARY, np.int8)]),
            points_xyz=RaggedArray(
                np.concatenate(
                    [pts.offsets, pts.offsets[-1] + np.cumsum([len(o) for o in self.outlines])]
                ),
                np.concatenate([pts.values, xyz]),
            ),
            speed_limit_mph=np.concatenate([features.speed_limit_mph, np.zeros(n, np.float32)]),
            interpolating=np.concatenate([features.interpolating, np.zeros(n, np.bool_)]),
            entry_lane_ids=grown(features.entry_lane_ids),
            exit_lane_ids=grown(features.exit_lane_ids),
            stop_sign_lane_ids=grown(features.stop_sign_lane_ids),
            left_boundaries=grown(features.left_boundaries),
            right_boundaries=grown(features.right_boundaries),
            left_neighbors=grown(features.left_neighbors),
            right_neighbors=grown(features.right_neighbors),
            neighbor_boundaries=features.neighbor_boundaries,
        )


def _rows(xy: np.ndarray, row: np.ndarray) -> list[np.ndarray]:
    """Indices of the spaces of each lot row of two or more: spaces ``xy`` (S, 2) of one road
    edge's side (``row`` (S,), grouped, in order along it) with no gap of a space between."""
    if len(xy) < 2:
        return []
    gap = np.hypot(*np.diff(xy, axis=0).T) > 1.5 * LOT_SLOT_WIDTH_M
    starts = np.flatnonzero(np.concatenate([[True], (np.diff(row) != 0) | gap]))
    return [part for part in np.split(np.arange(len(row)), starts[1:]) if len(part) >= 2]


def park_lots(features: MapFeatures, rng: np.random.Generator) -> Lots:
    """Cars parked across rows of lot spaces just beyond the road edges (never on a road), and
    the outline of every row of two spaces or more."""
    xy, heading, row = _lot_slots(features, rng)
    taken = rng.random(len(xy)) < rng.uniform(*LOT_OCCUPANCY_RANGE)
    n = int(taken.sum())
    flip = np.where(rng.random(n) < 0.5, np.pi, 0.0)  # nose in or out
    cars = StaticObjects(
        x=xy[taken, 0] + rng.uniform(-0.3, 0.3, n),
        y=xy[taken, 1] + rng.uniform(-0.3, 0.3, n),
        heading=(heading[taken] + flip + rng.normal(0.0, 0.05, n)).astype(np.float32),
        kind=np.full(n, KIND_INDEX["car"], dtype=np.int64),
    )
    return Lots(cars, tuple(_outline(xy[i], heading[i]) for i in _rows(xy, row)))


def standing_pedestrians(
    sidewalks: Sequence[np.ndarray], rng: np.random.Generator
) -> StaticObjects:
    """Pedestrians standing at random places of the ``sidewalks`` (V, 2) centre lines."""
    density = rng.uniform(*STANDING_PER_M_RANGE)
    xs, ys = [], []
    for shape in sidewalks:
        if len(shape) < 2:
            continue
        length = _arc(shape)[2][-1]
        n = int(rng.poisson(density * length))
        if n:
            xy, _ = _along(shape, np.sort(rng.uniform(0.0, length, n)))
            xs.append(xy[:, 0] + rng.normal(0.0, 0.4, n))
            ys.append(xy[:, 1] + rng.normal(0.0, 0.4, n))
    if not xs:
        return StaticObjects.none()
    x, y = np.concatenate(xs), np.concatenate(ys)
    return StaticObjects(
        x=x,
        y=y,
        heading=rng.uniform(-np.pi, np.pi, len(x)).astype(np.float32),
        kind=np.full(len(x), KIND_INDEX["ped"], dtype=np.int64),
    )
