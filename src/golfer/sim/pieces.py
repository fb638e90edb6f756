"""Long map polylines cut into WOMD-length pieces, with every reference to them remapped.

SUMO draws a lane, road line or road edge per edge (often 100 m and more); WOMD's lanes are cut
wherever the lane graph changes and average about 20 m, its road lines and edges a few tens of
metres. Cutting ours into pieces of :data:`PIECE_MEAN_M` on average brings the per-kind counts
and lengths of the simulated maps near the real ones (``golfer stats``) without moving a point.

Legend: F features before the cut, F' after, V points of one feature.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from golfer.constants import MapFeatureKind
from golfer.csr import RaggedArray
from golfer.scenario import MapFeatures

PIECE_MEAN_M = {
    MapFeatureKind.LANE: 42.0,
    MapFeatureKind.ROAD_LINE: 110.0,
    MapFeatureKind.ROAD_EDGE: 24.0,
}
"""Mean drawn piece length per kind (kinds not named are kept whole; pieces come out shorter,
as the end of a feature cuts the last one). Piece lengths are drawn
exponentially, as WOMD's lane lengths spread (the real files: median 13 m, mean 22 m, a tenth
over 50 m), not cut equal."""
MIN_PIECE_M = 4.0
"""No piece is shorter, save a whole feature that is."""


class _Draw(Protocol):
    def exponential(self, scale: float) -> float: ...


@dataclass(frozen=True, eq=False)
class Pieces:
    """A map whose long polylines are cut, and where each old feature went.

    Attributes:
        features: the cut map; ids are ``arange(F')``, pieces of one feature consecutive and
            in order along it, neighbouring pieces sharing their end point.
        first: (F,) int64 id of each old feature's first piece.
        last: (F,) int64 id of its last piece.
        starts: (F',) int64 index of each piece's first point among its old feature's points.
    """

    features: MapFeatures
    first: np.ndarray
    last: np.ndarray
    starts: np.ndarray


def _arc(points_xy: np.ndarray) -> np.ndarray:
    """(V,) arc length at each point of a polyline (V, 2)."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points_xy, axis=0), axis=1))])


def draw_fractions(length_m: float, mean_length_m: float, rng: _Draw) -> np.ndarray:
    """Where to cut a polyline of ``length_m``, as fractions of it: piece lengths drawn from
    an exponential of mean ``mean_length_m``, none under :data:`MIN_PIECE_M`."""
    at, cuts = 0.0, list[float]()
    while True:
        at += max(float(rng.exponential(mean_length_m)), MIN_PIECE_M)
        if at > length_m - MIN_PIECE_M:
            return np.array(cuts) / max(length_m, 1e-9)
        cuts.append(at)


def _arcs(points: RaggedArray) -> list[np.ndarray]:
    """(V,) arc length at each point of every polyline of ``points`` (F rows of (V, >= 2)), as
    :func:`_arc` gives them, its norms taken in one go."""
    xy = points.values[:, :2]
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1) if len(xy) > 1 else np.zeros(0)
    zero = np.zeros(1)
    return [
        np.concatenate([zero, np.cumsum(seg[lo : max(hi - 1, lo)])])
        for lo, hi in zip(points.offsets[:-1].tolist(), points.offsets[1:].tolist())
    ]


def cut_at(points_xy: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """Point indices ``[0, ..., V - 1]`` cutting a polyline (V, 2) at ``fractions`` of its arc
    length, strictly increasing (every piece at least two points long)."""
    return _cut_arc(_arc(points_xy), fractions)


def _cut_arc(arc: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """:func:`cut_at` of a polyline with arc lengths ``arc`` (V,)."""
    v = len(arc)
    if v <= 2:
        return np.array([0, v - 1], dtype=np.int64)
    inner = np.unique(np.clip(np.searchsorted(arc, fractions * arc[-1]), 1, v - 2))
    return np.concatenate([[0], inner, [v - 1]]).astype(np.int64)


def cut_indices(points_xy: np.ndarray, mean_length_m: float, rng: _Draw) -> np.ndarray:
    """Point indices where one polyline (V, 2) is cut (:func:`draw_fractions`, :func:`cut_at`)."""
    return cut_at(points_xy, draw_fractions(float(_arc(points_xy)[-1]), mean_length_m, rng))


def _side_by_side(features: MapFeatures) -> list[list[int]]:
    """Groups of features linked as left/right neighbours (the lanes of one road), each sorted;
    every other feature alone. Groups in order of their first feature."""
    parent = list(range(features.num_features))

    def root(f: int) -> int:
        while parent[f] != f:
            parent[f] = parent[parent[f]]
            f = parent[f]
        return f

    for table in (features.left_neighbors, features.right_neighbors):
        for f, nb in zip(table.row_index().tolist(), table.values[:, 0].tolist()):
            parent[root(max(f, nb))] = root(min(f, nb))
    groups: dict[int, list[int]] = {}
    for f in range(features.num_features):
        groups.setdefault(root(f), []).append(f)
    return list(groups.values())


@dataclass(frozen=True, eq=False)
class _Layout:
    """Where the pieces of every old feature lie (see :class:`Pieces`)."""

    cuts: list[np.ndarray]
    first: np.ndarray
    last: np.ndarray
    owner: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    xy: list[np.ndarray]
    """(V, 2) points of every old feature (looked up per piece, so listed once)."""
    nearest: dict[tuple[int, int], int] = field(default_factory=dict)
    """(old feature, piece) -> the piece of that feature nearest to the piece's middle."""

    @classmethod
    def of(cls, features: MapFeatures, mean_m: dict[MapFeatureKind, float], rng: _Draw) -> _Layout:
        pts = features.points_xyz
        arcs = _arcs(pts)
        cuts: list[np.ndarray] = [np.zeros(0, np.int64)] * features.num_features
        for group in _side_by_side(features):
            mean = mean_m.get(MapFeatureKind(int(features.kinds[group[0]])))
            lengths = [float(arcs[f][-1]) for f in group]
            # Lanes side by side are cut at the same fractions, so piece k of one lane has
            # piece k of the next as its neighbour.
            fractions = draw_fractions(max(lengths), mean, rng) if mean is not None else np.zeros(0)
            for f in group:
                n = len(arcs[f]) if len(pts[f]) else 0
                cuts[f] = (
                    _cut_arc(arcs[f], fractions)
                    if n >= 2
                    else np.array([0, max(n - 1, 0)], dtype=np.int64)
                )
        counts = np.array([len(c) - 1 for c in cuts], dtype=np.int64)
        last = np.cumsum(counts) - 1
        return cls(
            cuts=cuts,
            first=last - counts + 1,
            last=last,
            owner=np.repeat(np.arange(len(cuts)), counts),
            starts=np.concatenate([c[:-1] for c in cuts]) if cuts else np.zeros(0, np.int64),
            ends=np.concatenate([c[1:] for c in cuts]) if cuts else np.zeros(0, np.int64),
            xy=[p[:, :2] for p in pts],
        )

    def piece_at(self, feature: int, point: int) -> int:
        """The piece of old ``feature`` that holds its point ``point``."""
        k = int(np.searchsorted(self.cuts[feature], point, side="right")) - 1
        return int(self.first[feature]) + min(max(k, 0), len(self.cuts[feature]) - 2)


def _nearest_piece(features: MapFeatures, layout: _Layout, feature: int, piece: int) -> int:
    """The piece of old ``feature`` nearest to the middle point of ``piece``."""
    key = (feature, piece)
    if key not in layout.nearest:
        # A piece's lanes and lines all ask for it, beside and along (each asked many times).
        pts, xy = layout.xy[feature], _mid(features, layout, piece)
        point = int(np.argmin(((pts - xy) ** 2).sum(axis=1)))
        layout.nearest[key] = layout.piece_at(feature, point)
    return layout.nearest[key]


def _matching_piece(features: MapFeatures, layout: _Layout, piece: int, other: int) -> int:
    """The piece of neighbour ``other`` beside ``piece``: the same-numbered one where both
    lanes have as many pieces (they were cut at the same fractions), else the nearest."""
    f = int(layout.owner[piece])
    if len(layout.cuts[f]) == len(layout.cuts[other]):
        return int(layout.first[other] + piece - layout.first[f])
    return _nearest_piece(features, layout, other, piece)


def _mid(features: MapFeatures, layout: _Layout, piece: int) -> np.ndarray:
    """(2,) the middle point of a piece."""
    f, a, b = layout.owner[piece], layout.starts[piece], layout.ends[piece]
    return np.asarray(layout.xy[f][(a + b) // 2])


def _segments(
    features: MapFeatures, layout: _Layout, piece: int, rows: np.ndarray
) -> list[tuple[int, ...]]:
    """Boundary rows ``(start, end, feature, type)`` (M, 4) of an old feature, restricted to
    ``piece`` and pointing at the nearest piece of each boundary feature."""
    if len(rows) == 0:
        return []
    a, b = int(layout.starts[piece]), int(layout.ends[piece])
    out: list[tuple[int, ...]] = []
    for start, end, other, kind in rows.tolist():
        lo, hi = max(start, a), min(end, b)
        if lo <= hi:
            out.append((lo - a, hi - a, _nearest_piece(features, layout, other, piece), kind))
    return out


def _links(features: MapFeatures, layout: _Layout) -> tuple[RaggedArray, RaggedArray, RaggedArray]:
    """(entry, exit, stop-sign) lane lists of the pieces: a piece's entry is the piece before
    it, the first piece enters from the old entries' last pieces, and so on; stop signs control
    the last piece of their lane (their stop line ends it)."""
    entry, exit_, stop = [], [], []
    lane = features.kinds == MapFeatureKind.LANE
    for p, f in enumerate(layout.owner.tolist()):
        first, last = p == layout.first[f], p == layout.last[f]
        inner = lane[f]
        entry.append(
            layout.last[features.entry_lane_ids[f]].tolist() if first or not inner else [p - 1]
        )
        exit_.append(
            layout.first[features.exit_lane_ids[f]].tolist() if last or not inner else [p + 1]
        )
        stop.append(layout.last[features.stop_sign_lane_ids[f]].tolist() if first else [])
    return (
        RaggedArray.from_rows(entry, np.int64),
        RaggedArray.from_rows(exit_, np.int64),
        RaggedArray.from_rows(stop, np.int64),
    )


def _neighbours(
    features: MapFeatures, layout: _Layout, side: str
) -> tuple[list[list[tuple[int, ...]]], list[list[tuple[int, ...]]]]:
    """Neighbour rows of every piece on ``side`` (``left``/``right``) and, per row, its
    boundary rows: the nearest piece of each old neighbour, over both pieces' whole length."""
    table: RaggedArray = getattr(features, f"{side}_neighbors")
    first_row = 0 if side == "left" else len(features.left_neighbors.values)
    row_of = table.offsets[:-1] + first_row
    rows, bounds = [], []
    for p, f in enumerate(layout.owner.tolist()):
        mine: list[tuple[int, ...]] = []
        for k, value in enumerate(table[f].tolist()):
            q = _matching_piece(features, layout, p, value[0])
            span = int(layout.ends[q] - layout.starts[q])
            mine.append((q, 0, int(layout.ends[p] - layout.starts[p]), 0, span))
            nb_rows = features.neighbor_boundaries[int(row_of[f]) + k]
            bounds.append(_segments(features, layout, p, nb_rows))
        rows.append(mine)
    return rows, bounds


def cut_map(
    features: MapFeatures,
    mean_length_m: dict[MapFeatureKind, float] | None = None,
    rng: _Draw | None = None,
) -> Pieces:
    """``features`` (ids ``arange(F)``) with the polylines of the kinds in ``mean_length_m``
    (default :data:`PIECE_MEAN_M`) cut into pieces; ``rng`` draws their lengths (default: a
    fixed seed, so one network always gives one map)."""
    layout = _Layout.of(
        features,
        PIECE_MEAN_M if mean_length_m is None else mean_length_m,
        np.random.default_rng(0x9E7) if rng is None else rng,
    )
    owner, pts = layout.owner, features.points_xyz
    base = pts.offsets[owner]
    counts = layout.ends - layout.starts + 1
    # Piece p's points are its feature's points starts[p] .. ends[p], gathered in one index.
    index = np.repeat(base + layout.starts - np.cumsum(counts) + counts, counts) + np.arange(
        counts.sum()
    )
    entry, exit_, stop = _links(features, layout)
    left_n, left_nb = _neighbours(features, layout, "left")
    right_n, right_nb = _neighbours(features, layout, "right")
    boundaries = {}
    for side in ("left", "right"):
        table: RaggedArray = getattr(features, f"{side}_boundaries")
        rows = np.split(table.values, table.offsets[1:-1]) if len(owner) else []
        boundaries[side] = RaggedArray.from_rows(
            [_segments(features, layout, p, rows[f]) for p, f in enumerate(owner.tolist())],
            np.int64,
            (4,),
        )
    cut = MapFeatures(
        ids=np.arange(len(owner), dtype=np.int64),
        kinds=features.kinds[owner],
        types=features.types[owner],
        points_xyz=RaggedArray.from_counts(counts, pts.values[index]),
        speed_limit_mph=features.speed_limit_mph[owner],
        interpolating=features.interpolating[owner],
        entry_lane_ids=entry,
        exit_lane_ids=exit_,
        stop_sign_lane_ids=stop,
        left_boundaries=boundaries["left"],
        right_boundaries=boundaries["right"],
        left_neighbors=RaggedArray.from_rows(left_n, np.int64, (5,)),
        right_neighbors=RaggedArray.from_rows(right_n, np.int64, (5,)),
        neighbor_boundaries=RaggedArray.from_rows(left_nb + right_nb, np.int64, (4,)),
    )
    return Pieces(features=cut, first=layout.first, last=layout.last, starts=layout.starts)
