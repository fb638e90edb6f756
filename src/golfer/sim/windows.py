"""Cut WOMD scenarios (9.1 s windows) out of one long SUMO recording.

Legend: A tracks, T steps (91), R rows of the recording, L signal links, K targets.
Every window picks its own self-driving car and its own targets, so windows that overlap in time
still differ in what is asked; windows of the same steps may be asked to share no track with
each other (their cars drive elsewhere); all work per window is vectorised over tracks and steps.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from golfer.constants import (
    CURRENT_TIME_INDEX,
    MAX_PREDICTION_AGENTS,
    NUM_HISTORY_STEPS,
    NUM_STEPS,
    STEP_S,
    Difficulty,
    MapFeatureKind,
    ObjectType,
)
from golfer.csr import RaggedArray
from golfer.geometry import wrap_angle
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals
from golfer.sim.engine import Recording
from golfer.sim.network import RoadMap
from golfer.sim.parking import StaticObjects
from golfer.sim.perception import add_noise, observed, observed_signals
from golfer.sim.traffic import ALL_KINDS, KIND_INDEX

SCENE_RADIUS_M = 90.0
"""Objects that never come this close to the SDC during the window are left out (the
perception range, :data:`golfer.sim.perception.SENSOR_RANGE_M`, is shorter)."""
MAP_RADIUS_M = 90.0
"""Map features with no point this close to the SDC's path are left out, as in WOMD."""
MAP_MARGIN_M = 100.0
"""Lanes, road lines and road edges end this far beyond the box around the SDC's path (along
either axis), as the real files' maps do: the points of ``../shared/womd``'s scenes lie within
106.6 m of the SDC's path box along x and 119.0 m along y (``scripts/map_extent.py``); kept
whole, the simulated ones reached 386 m out."""
_CLIPPED_KINDS = (MapFeatureKind.LANE, MapFeatureKind.ROAD_LINE, MapFeatureKind.ROAD_EDGE)
MAX_TRACKS = 256
STATIC_FIRST_ID = 100_000
"""Track id of the first static object (parked cars, standing people), above the index of any
object SUMO runs in a network: a static object keeps its id whichever window shows it and
however far the network's simulation ran."""
MAX_STEP_DISPLACEMENT_M = 6.0
"""A larger jump between two steps is a SUMO teleport; such tracks are dropped from the window."""
SDC_TRIES = 8
"""Self-driving cars tried per window before it counts as unusable (a window that must share
no track with others of its span may find the first candidates too close to them)."""
FAR_CHECK_STRIDE = 5
"""Steps between the positions :func:`_far_from` compares (a cheap prefilter of candidates)."""
TURN_MIN_RAD = np.deg2rad(35.0)
MIN_FUTURE_VALID_STEPS = 40
TARGET_DRAW_P = 0.4
"""Targets per window: 1 + Binomial(7, p) (mean 3.8; the real files ask for 3 and 4), at most
the candidates there are. The most interesting come first, so few targets make lane changes,
turns and stops a larger share of them."""

_KIND_TYPE = np.array([k.object_type for k in ALL_KINDS], dtype=np.int8)
_KIND_SIZE = np.array([[k.length_m, k.width_m, k.height_m] for k in ALL_KINDS], dtype=np.float32)
_CAR = KIND_INDEX["car"]


@dataclass(frozen=True)
class WindowStats:
    """What one scenario holds, for the closing summary."""

    tracks_by_type: dict[str, int]
    targets: int
    targets_turning: int
    targets_changing_lane: int
    targets_by_type: dict[str, int]
    targets_stopping: int = 0


@dataclass(frozen=True, eq=False)
class _Dense:
    """(A, T) arrays of one window, before selection."""

    objs: np.ndarray
    valid: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    lane: np.ndarray
    edge: np.ndarray


def _densify(rec: Recording, start: int) -> _Dense:
    lo, hi = rec.step_offsets[start], rec.step_offsets[start + NUM_STEPS]
    counts = np.diff(rec.step_offsets[start : start + NUM_STEPS + 1])
    step = np.repeat(np.arange(NUM_STEPS), counts)
    objs, row_track = np.unique(rec.obj[lo:hi], return_inverse=True)
    shape = (len(objs), NUM_STEPS)

    def dense(values: np.ndarray, fill: float | int) -> np.ndarray:
        out = np.full(shape, fill, dtype=values.dtype)
        out[row_track, step] = values[lo:hi]
        return out

    valid = np.zeros(shape, dtype=np.bool_)
    valid[row_track, step] = True
    return _Dense(
        objs=objs,
        valid=valid,
        x=dense(rec.x, 0.0),
        y=dense(rec.y, 0.0),
        heading=dense(rec.heading, 0.0),
        speed=dense(rec.speed, 0.0),
        lane=dense(rec.lane, -1),
        edge=dense(rec.edge, -1),
    )


def _with_parked(
    d: _Dense, kind: np.ndarray, parked: StaticObjects, first_id: int
) -> tuple[_Dense, np.ndarray]:
    """``d`` and (A,) ``kind`` with the static objects appended (ids from ``first_id``)."""
    p, t = parked.num_objects, d.valid.shape[1]
    if p == 0:
        return d, kind

    def rows(values: np.ndarray, fill: np.ndarray) -> np.ndarray:
        return np.concatenate([values, np.broadcast_to(fill[:, None], (p, t)).astype(values.dtype)])

    dense = _Dense(
        objs=np.concatenate([d.objs, first_id + np.arange(p, dtype=d.objs.dtype)]),
        valid=rows(d.valid, np.ones(p, np.bool_)),
        x=rows(d.x, parked.x),
        y=rows(d.y, parked.y),
        heading=rows(d.heading, parked.heading),
        speed=rows(d.speed, np.zeros(p)),
        lane=rows(d.lane, np.full(p, -1)),
        edge=rows(d.edge, np.full(p, -1)),
    )
    return dense, np.concatenate([kind, parked.kind])


def _behaviour(d: _Dense) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A,) bool turn, lane change, stop and speed change over the future of each track."""
    c = CURRENT_TIME_INDEX
    fut = d.valid[:, c:]
    last = NUM_STEPS - 1 - np.argmax(d.valid[:, ::-1], axis=1)
    rows = np.arange(len(d.objs))
    turn = np.abs(wrap_angle(d.heading[rows, last] - d.heading[:, c])) > TURN_MIN_RAD
    lane, edge = d.lane[:, c:], d.edge[:, c:]
    both = fut[:, 1:] & fut[:, :-1] & (lane[:, 1:] >= 0) & (lane[:, :-1] >= 0)
    lane_change = np.any(
        both & (edge[:, 1:] == edge[:, :-1]) & (lane[:, 1:] != lane[:, :-1]), axis=1
    )
    speed = d.speed[:, c:]
    stop = (d.speed[:, c] > 3.0) & (np.where(fut, speed, np.inf).min(axis=1) < 0.3)
    change = np.where(fut, np.abs(speed - speed[:, :1]), 0.0).max(axis=1) > 3.0
    return turn & d.valid[:, c], lane_change, stop, change


@dataclass(frozen=True, eq=False)
class _Window:
    """One window's tracks as perceived from its self-driving car, before selection.

    Attributes:
        d: (A, T) states, validity as perceived.
        kind: (A,) index into :data:`golfer.sim.traffic.ALL_KINDS`.
        sdc: row of the self-driving car.
        simulated: (A,) bool rows SUMO moved (the others are static objects).
        closest: (A,) float64 closest perceived distance to the SDC (inf: never perceived).
        keep: (N,) int64 rows that join the scenario, in row order.
    """

    d: _Dense
    kind: np.ndarray
    sdc: int
    simulated: np.ndarray
    closest: np.ndarray
    keep: np.ndarray

    @property
    def object_types(self) -> np.ndarray:
        return _KIND_TYPE[self.kind]


def _far_from(d: _Dense, candidates: np.ndarray, taken: np.ndarray) -> np.ndarray:
    """The ``candidates`` (rows) that come within :data:`SCENE_RADIUS_M` of no ``taken`` object
    at every :data:`FAR_CHECK_STRIDE`-th step (as a self-driving car they would see it; the
    caller checks the scene that results in full)."""
    rows = np.flatnonzero(np.isin(d.objs, taken))
    if rows.size == 0:
        return candidates
    c, s = candidates[:, None], slice(None, None, FAR_CHECK_STRIDE)
    gap = np.hypot(d.x[c, s] - d.x[None, rows, s], d.y[c, s] - d.y[None, rows, s])
    near = d.valid[c, s] & d.valid[None, rows, s] & (gap <= SCENE_RADIUS_M)
    return candidates[~near.any(axis=(1, 2))]


def _perceive(
    rec: Recording,
    start: int,
    rng: np.random.Generator,
    history_only: bool,
    parked: StaticObjects | None,
    taken: np.ndarray | None,
) -> _Window | None:
    """Pick the window's SDC and perceive the other tracks from it; None without an SDC whose
    scene shares no track with ``taken`` (the objects of this span's other scenarios; None:
    there are none)."""
    taken = np.zeros(0, np.int64) if taken is None else taken
    d = _densify(rec, start)
    kind = rec.kind[d.objs]
    if parked is not None:
        if len(rec.kind) > STATIC_FIRST_ID:
            raise ValueError(f"{len(rec.kind)} simulated objects overlap the static ids")
        d, kind = _with_parked(d, kind, parked, first_id=STATIC_FIRST_ID)
    # Teleports show as jumps; a window keeps only tracks that move continuously.
    step_dx = np.hypot(np.diff(d.x, axis=1), np.diff(d.y, axis=1))
    jumped = np.any((step_dx > MAX_STEP_DISPLACEMENT_M) & d.valid[:, 1:] & d.valid[:, :-1], axis=1)
    sdc_ok = (kind == _CAR) & d.valid.all(axis=1) & ~jumped & (d.speed.max(axis=1) > 2.0)
    sdc_candidates = np.flatnonzero(sdc_ok)
    sdc_candidates = _far_from(d, sdc_candidates, taken)
    for sdc in rng.permutation(sdc_candidates)[:SDC_TRIES]:
        gap = np.hypot(d.x - d.x[sdc], d.y - d.y[sdc])
        valid = observed(d.valid, gap, _KIND_TYPE[kind], int(sdc), rng)
        closest = np.where(valid, gap, np.inf).min(axis=1)
        keep = (closest <= SCENE_RADIUS_M) & ~jumped
        if history_only:
            keep &= valid[:, :NUM_HISTORY_STEPS].any(axis=1)
        keep_idx = np.flatnonzero(keep)
        keep_idx = keep_idx[np.argsort(closest[keep_idx], kind="stable")][:MAX_TRACKS]
        keep_idx.sort()
        if np.isin(d.objs[keep_idx], taken).any():
            continue
        return _Window(
            d=replace(d, valid=valid),
            kind=kind,
            sdc=int(sdc),
            simulated=d.objs < STATIC_FIRST_ID,
            closest=closest,
            keep=keep_idx,
        )
    return None


@dataclass(frozen=True, eq=False)
class _Targets:
    """The chosen targets (K,) rows and every row's (A,) bool future behaviour."""

    rows: np.ndarray
    turn: np.ndarray
    lane_change: np.ndarray
    stop: np.ndarray


def _choose_targets(w: _Window, rng: np.random.Generator) -> _Targets | None:
    """Up to 8 targets, the most interesting first; None without any candidate."""
    d, c = w.d, CURRENT_TIME_INDEX
    turn, lane_change, stop, speed_change = _behaviour(d)
    future_steps = d.valid[:, c + 1 :].sum(axis=1)
    moved = np.hypot(d.x[:, -1] - d.x[:, c], d.y[:, -1] - d.y[:, c]) * d.valid[:, -1]
    candidate = np.zeros(len(d.objs), dtype=np.bool_)
    candidate[w.keep] = True
    candidate &= d.valid[:, c] & (future_steps >= MIN_FUTURE_VALID_STEPS)
    candidate &= w.simulated  # static objects are never asked about
    candidate[w.sdc] = False
    if not candidate.any():
        return None
    score = (
        3.0 * turn
        + 5.0 * lane_change  # the rarest behaviour in SUMO traffic
        + 2.0 * stop
        + 1.0 * speed_change
        + 1.0 * (moved > 5.0)
        - 0.02 * w.closest
        + rng.random(len(d.objs))
    )
    score = np.where(candidate, score, -np.inf)
    # The most interesting track first, then the most interesting pedestrian and cyclist (a mix
    # of types), then the rest by score; as many as drawn for this window.
    chosen: list[int] = [int(np.argmax(score))]
    for t in (ObjectType.PEDESTRIAN, ObjectType.CYCLIST):
        of_type = np.where(w.object_types == t, score, -np.inf)
        best = int(np.argmax(of_type))
        if np.isfinite(of_type[best]) and best not in chosen:
            chosen.append(best)
    rest = np.argsort(-score, kind="stable")
    rest = rest[np.isfinite(score[rest]) & ~np.isin(rest, chosen)]
    count = 1 + int(rng.binomial(MAX_PREDICTION_AGENTS - 1, TARGET_DRAW_P))
    targets = np.concatenate([np.array(chosen, dtype=np.int64), rest])[:count]
    return _Targets(rows=targets, turn=turn, lane_change=lane_change, stop=stop)


def _measured_tracks(w: _Window, steps: int, rng: np.random.Generator) -> Tracks:
    """The kept tracks' first ``steps`` states as the perception reports them (with noise)."""
    d, sel = w.d, w.keep
    sizes = _KIND_SIZE[w.kind[sel]]
    valid = d.valid[sel, :steps]
    heading = d.heading[sel, :steps]
    speed = d.speed[sel, :steps]

    def per_step(values: np.ndarray) -> np.ndarray:
        return np.where(valid, np.broadcast_to(values[:, None], valid.shape), 0.0).astype(
            np.float32
        )

    measured = add_noise(
        {
            "x": d.x[sel, :steps],
            "y": d.y[sel, :steps],
            "heading": heading.astype(np.float64),
            "velocity_x": speed * np.cos(heading),
            "velocity_y": speed * np.sin(heading),
        },
        w.object_types[sel],
        sel == w.sdc,
        rng,
    )
    return Tracks(
        ids=d.objs[sel].astype(np.int64),
        object_types=w.object_types[sel],
        x=np.where(valid, measured["x"], 0.0),
        y=np.where(valid, measured["y"], 0.0),
        z=np.zeros(valid.shape, dtype=np.float64),
        length=per_step(sizes[:, 0]),
        width=per_step(sizes[:, 1]),
        height=per_step(sizes[:, 2]),
        heading=np.where(valid, measured["heading"], 0.0).astype(np.float32),
        velocity_x=np.where(valid, measured["velocity_x"], 0.0).astype(np.float32),
        velocity_y=np.where(valid, measured["velocity_y"], 0.0).astype(np.float32),
        valid=valid,
    )


def _listed(
    lane_ids: np.ndarray, stop_xyz: np.ndarray, states: np.ndarray, listed: np.ndarray
) -> TrafficSignals:
    """The (T, L) ``listed`` lane states of every step first, in link order, padded to the most
    a step lists (as a WOMD file reads back).

    Args:
        lane_ids: (L,) int64 lane of each link; stop_xyz: (L, 3) its stop point.
        states: (T, L) int8 SignalState; listed: (T, L) bool.
    """
    order = np.argsort(~listed, axis=1, kind="stable")[:, : int(listed.sum(axis=1).max(initial=0))]
    valid = np.take_along_axis(listed, order, axis=1)
    return TrafficSignals(
        lane_ids=np.where(valid, lane_ids[order], 0),
        states=np.where(valid, np.take_along_axis(states, order, axis=1), 0).astype(np.int8),
        stop_points_xyz=np.where(valid[:, :, None], stop_xyz[order], 0.0),
        valid=valid,
    )


def _map_and_signals(
    rec: Recording, road: RoadMap, w: _Window, start: int, steps: int, rng: np.random.Generator
) -> tuple[MapFeatures, TrafficSignals]:
    """The map near the SDC's path and the signals of its lanes as seen from the SDC."""
    d, sdc = w.d, w.sdc
    sdc_path = np.stack([d.x[sdc, ::10], d.y[sdc, ::10]], axis=1)
    features, kept = crop_map(road.map, sdc_path, MAP_RADIUS_M)
    features = clip_map(
        features, sdc_path.min(axis=0) - MAP_MARGIN_M, sdc_path.max(axis=0) + MAP_MARGIN_M
    )
    links = np.flatnonzero(kept[road.link_lane_id])
    states, listed = observed_signals(
        rec.signals[start : start + steps, links],
        road.link_stop_xyz[links, :2],
        np.stack([d.x[sdc, :steps], d.y[sdc, :steps]], axis=1),
        rng,
    )
    signals = _listed(road.link_lane_id[links], road.link_stop_xyz[links], states, listed)
    return features, signals


def cut_window(
    rec: Recording,
    road: RoadMap,
    start: int,
    rng: np.random.Generator,
    *,
    scenario_id: str,
    history_only: bool,
    parked: StaticObjects | None = None,
    taken: np.ndarray | None = None,
) -> tuple[Scenario, WindowStats] | None:
    """The scenario of steps ``start .. start + 90``, or ``None`` if the window is unusable.

    A window is unusable without a car valid at all 91 steps (the SDC) or without any object
    that is valid at the current step and has a future. ``parked`` (static) objects join every
    window; every track but the SDC's is then seen through :func:`golfer.sim.perception.observed`.
    ``taken``: object ids (``Tracks.ids``) of other scenarios of the same steps, of which this
    one may hold none (its SDC drives elsewhere in the network).
    """
    if start + NUM_STEPS > rec.num_steps:
        return None
    w = _perceive(rec, start, rng, history_only, parked, taken)
    if w is None:
        return None
    chosen = _choose_targets(w, rng)
    if chosen is None:
        return None
    targets = chosen.rows
    steps = NUM_HISTORY_STEPS if history_only else NUM_STEPS
    position = np.full(len(w.d.objs), -1, dtype=np.int64)
    position[w.keep] = np.arange(len(w.keep))
    tracks = _measured_tracks(w, steps, rng)
    hard = chosen.turn[targets] | chosen.lane_change[targets]
    features, signals = _map_and_signals(rec, road, w, start, steps, rng)
    scenario = Scenario(
        scenario_id=scenario_id,
        timestamps_seconds=np.arange(steps, dtype=np.float64) * STEP_S,
        current_time_index=CURRENT_TIME_INDEX,
        sdc_track_index=int(position[w.sdc]),
        tracks=tracks,
        tracks_to_predict=position[targets],
        tracks_to_predict_difficulty=np.where(hard, Difficulty.LEVEL_2, Difficulty.LEVEL_1).astype(
            np.int8
        ),
        objects_of_interest=w.d.objs[_objects_of_interest(w.d, targets)].astype(np.int64),
        map=features,
        signals=signals,
        metadata={"simulator": "eclipse-sumo", "start_step": str(start)},
    )
    stats = WindowStats(
        tracks_by_type=_count_by_type(w.object_types[w.keep]),
        targets=len(targets),
        targets_turning=int(chosen.turn[targets].sum()),
        targets_changing_lane=int(chosen.lane_change[targets].sum()),
        targets_stopping=int(chosen.stop[targets].sum()),
        targets_by_type=_count_by_type(w.object_types[targets]),
    )
    return scenario, stats


def _count_by_type(object_types: np.ndarray) -> dict[str, int]:
    """Count of each :class:`ObjectType` name among (N,) type codes."""
    values, counts = np.unique(object_types, return_counts=True)
    return {ObjectType(int(t)).name: int(n) for t, n in zip(values, counts)}


def _objects_of_interest(d: _Dense, targets: np.ndarray) -> np.ndarray:
    """Indices of the two targets that come closest to each other in the future (< 10 m)."""
    if len(targets) < 2:
        return np.zeros(0, dtype=np.int64)
    c = CURRENT_TIME_INDEX
    x, y, v = d.x[targets, c:], d.y[targets, c:], d.valid[targets, c:]
    dist = np.hypot(x[:, None] - x[None], y[:, None] - y[None])
    dist = np.where(v[:, None] & v[None], dist, np.inf).min(axis=2)
    dist[np.arange(len(targets)), np.arange(len(targets))] = np.inf
    i, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
    if not dist[i, j] < 10.0:
        return np.zeros(0, dtype=np.int64)
    return targets[[min(i, j), max(i, j)]]


def _keep_known(
    rows: RaggedArray, kept: np.ndarray, id_column: int = 0
) -> tuple[RaggedArray, np.ndarray]:
    """The rows ``kept`` (F,) bool keeps, with only the values whose feature id
    (``values[:, id_column]`` for 2-D values) it keeps too; and the (V,) bool mask of the kept
    values.
    """
    ids = rows.values if rows.values.ndim == 1 else rows.values[:, id_column]
    known = kept[ids]
    return rows.keep(kept, known), kept[rows.row_index()] & known


def crop_map(
    features: MapFeatures, centres_xy: np.ndarray, radius_m: float
) -> tuple[MapFeatures, np.ndarray]:
    """The features with a point within ``radius_m`` of any of ``centres_xy`` (C, 2).

    Connectivity and stop-sign lane lists keep only ids of kept features, so every id in the
    result refers to a feature of the result.

    Returns:
        (cropped features, (F,) bool mask over the original features' indices). The original
        ids are dense indices (``ids == arange(F)``), so the mask can be indexed by id.
    """
    f = features.num_features
    pts = features.points_xyz.values[:, :2]
    # A bounding-box test first leaves few points for the exact distance test.
    lo, hi = centres_xy.min(axis=0) - radius_m, centres_xy.max(axis=0) + radius_m
    candidates = np.flatnonzero(np.all((pts >= lo) & (pts <= hi), axis=1))
    d2 = ((pts[candidates, None, :] - centres_xy[None]) ** 2).sum(axis=2).min(axis=1)
    near = candidates[d2 <= radius_m * radius_m]
    owner = features.points_xyz.row_index()
    kept = np.bincount(owner[near], minlength=f) > 0
    left_n, left_kept = _keep_known(features.left_neighbors, kept)
    right_n, right_kept = _keep_known(features.right_neighbors, kept)
    # Neighbour boundaries have a row per neighbour (left rows, then right rows).
    nb = features.neighbor_boundaries
    nb_b = nb.keep(np.concatenate([left_kept, right_kept]), kept[nb.values[:, 2]])
    cropped = MapFeatures(
        ids=features.ids[kept],
        kinds=features.kinds[kept],
        types=features.types[kept],
        points_xyz=features.points_xyz.keep(kept),
        speed_limit_mph=features.speed_limit_mph[kept],
        interpolating=features.interpolating[kept],
        entry_lane_ids=_keep_known(features.entry_lane_ids, kept)[0],
        exit_lane_ids=_keep_known(features.exit_lane_ids, kept)[0],
        stop_sign_lane_ids=_keep_known(features.stop_sign_lane_ids, kept)[0],
        left_boundaries=_keep_known(features.left_boundaries, kept, 2)[0],
        right_boundaries=_keep_known(features.right_boundaries, kept, 2)[0],
        left_neighbors=left_n,
        right_neighbors=right_n,
        neighbor_boundaries=nb_b,
    )
    return cropped, kept


def _kept_spans(
    features: MapFeatures,
    owner: np.ndarray,
    local: np.ndarray,
    lo_xy: np.ndarray,
    hi_xy: np.ndarray,
) -> np.ndarray:
    """(F, 2) int64 first and last point index (within each feature) that :func:`clip_map`
    keeps: a polyline's points from one before its first inside the box to one after its last
    (so it reaches the box's edge); every point of other kinds, or of a polyline never inside.
    ``owner``, ``local``: (N,) feature and index within it of every point."""
    pts = features.points_xyz
    counts = pts.lengths()
    inside = np.all((pts.values[:, :2] >= lo_xy) & (pts.values[:, :2] <= hi_xy), axis=1)
    first = np.full(features.num_features, np.iinfo(np.int64).max)
    last = np.full(features.num_features, -1)
    np.minimum.at(first, owner[inside], local[inside])
    np.maximum.at(last, owner[inside], local[inside])
    clipped = np.isin(features.kinds, _CLIPPED_KINDS) & (last >= 0)
    spans = np.stack([np.zeros_like(counts), counts - 1], axis=1)
    spans[clipped, 0] = np.maximum(first[clipped] - 1, 0)
    spans[clipped, 1] = np.minimum(last[clipped] + 1, counts[clipped] - 1)
    return spans


def _shifted(
    rows: RaggedArray, spans: np.ndarray, columns: tuple[int, int], of: np.ndarray
) -> tuple[RaggedArray, np.ndarray]:
    """``rows``' point-index ``columns`` moved into the spans of the features ``of`` (V,)
    (clipped to them), and the (V,) bool mask of values whose range overlaps its span."""
    values = rows.values.copy()
    start, end = spans[of, 0], spans[of, 1]
    a, b = values[:, columns[0]], values[:, columns[1]]
    overlaps = (b >= start) & (a <= end)
    values[:, columns[0]] = np.clip(a, start, end) - start
    values[:, columns[1]] = np.clip(b, start, end) - start
    return rows.with_values(values), overlaps


def _clipped_boundaries(rows: RaggedArray, spans: np.ndarray) -> RaggedArray:
    """Boundary rows (values (M, 4)) moved into their lanes' ``spans``, those outside dropped."""
    moved, ok = _shifted(rows, spans, (0, 1), rows.row_index())
    return moved.keep(np.ones(rows.num_rows, dtype=np.bool_), ok)


def _clipped_neighbours(
    rows: RaggedArray, spans: np.ndarray, ids: np.ndarray
) -> tuple[RaggedArray, np.ndarray]:
    """Neighbour rows (values (M, 5)) moved into the spans of both lanes, and the (M,) bool
    mask of those kept (both ranges overlap their spans)."""
    moved, ok_self = _shifted(rows, spans, (1, 2), rows.row_index())
    moved, ok_other = _shifted(moved, spans, (3, 4), _rows_of(ids, rows.values[:, 0]))
    ok = ok_self & ok_other
    return moved.keep(np.ones(rows.num_rows, dtype=np.bool_), ok), ok


def _rows_of(ids: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Row of each of ``wanted`` (V,) in ``ids`` (F,), which holds every one of them."""
    order = np.argsort(ids, kind="stable")
    return order[np.searchsorted(ids[order], wanted)]


def clip_map(features: MapFeatures, lo_xy: np.ndarray, hi_xy: np.ndarray) -> MapFeatures:
    """``features`` with every lane, road line and road edge cut to its part in the box
    ``lo_xy`` .. ``hi_xy`` (2,) (:func:`_kept_spans`); boundary and neighbour rows have their
    point indices moved with the cut, and a row whose range lies wholly outside is dropped
    (with its neighbour boundaries). Ids and every feature stay."""
    pts = features.points_xyz
    local = np.arange(len(pts.values)) - np.repeat(pts.offsets[:-1], pts.lengths())
    owner = pts.row_index()
    spans = _kept_spans(features, owner, local, lo_xy, hi_xy)
    every = np.ones(features.num_features, dtype=np.bool_)
    keep_pts = (local >= spans[owner, 0]) & (local <= spans[owner, 1])
    left_n, left_ok = _clipped_neighbours(features.left_neighbors, spans, features.ids)
    right_n, right_ok = _clipped_neighbours(features.right_neighbors, spans, features.ids)
    # One row of boundary segments per neighbour value, indexing the lane's own points.
    nb = features.neighbor_boundaries
    lanes = np.concatenate(
        [features.left_neighbors.row_index(), features.right_neighbors.row_index()]
    )
    nb_moved, nb_ok = _shifted(nb, spans, (0, 1), lanes[nb.row_index()])
    return replace(
        features,
        points_xyz=pts.keep(every, keep_pts),
        left_boundaries=_clipped_boundaries(features.left_boundaries, spans),
        right_boundaries=_clipped_boundaries(features.right_boundaries, spans),
        left_neighbors=left_n,
        right_neighbors=right_n,
        neighbor_boundaries=nb_moved.keep(np.concatenate([left_ok, right_ok]), nb_ok),
    )
