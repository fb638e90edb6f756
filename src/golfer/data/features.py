"""Agent-centric samples of a scenario: the hierarchical vector representation, per target.

Each target's frame is its pose at the current step. A sample holds the target and its nearest
agents (the SDC always in) with their history as point tokens, the nearest road polyline
polylines with points and directions, and the target's future in the agent frame.

Everything is vectorised over targets, agents, polylines and points: the only Python loop is
over the targets when the padded arrays are split into :class:`Sample` objects.

Legend: R targets of a scenario, A tracks (or agent slots), H history steps, F map features,
N map points, S polylines of the map, V points per polyline.

A map feature (lane, road line, crosswalk, ...) is cut into polylines of at most V consecutive
points; "road" names the set of a sample's polylines, as the model sees it.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from golfer.constants import (
    EVALUATED_OBJECT_TYPES,
    MPH_TO_MPS,
    NUM_FUTURE_STEPS,
    POLYGON_KINDS,
    MapFeatureKind,
)
from golfer.data.config import FeatureConfig
from golfer.data.sample import (
    SKIP_NO_TARGETS,
    SKIP_NONFINITE,
    SKIP_TARGET_INVALID,
    Sample,
    SampleSet,
)
from golfer.data.tokens import (
    AGENT_POINT_DIM,
    NO_SIGNAL,
    ROAD_POINT_DIM,
    encode_agent_tokens,
    encode_road_tokens,
    history_time_s,
)
from golfer.geometry import rotate_into_frame, world_to_agent
from golfer.scenario import MapFeatures, Scenario, Tracks


@dataclass(frozen=True, eq=False)
class RoadPolylines:
    """A scenario's map cut into polylines of at most V points, world frame.

    Attributes:
        xy: (S, V, 2) float64 points (zeros where invalid).
        direction: (S, V, 2) float64 unit direction to the next point of the feature
            (the last point: from the previous one; zeros for a single point).
        mask: (S, V) bool valid points (a prefix of each row).
        kinds, types, signal_states: (S,) int8 codes of the polyline's feature.
        speed_limit_mps: (S,) float32.
    """

    xy: np.ndarray
    direction: np.ndarray
    mask: np.ndarray
    kinds: np.ndarray
    types: np.ndarray
    signal_states: np.ndarray
    speed_limit_mps: np.ndarray

    @property
    def num_polylines(self) -> int:
        return int(self.xy.shape[0])


def _signal_states_at(scenario: Scenario, step: int) -> np.ndarray:
    """(F,) int8 signal state of each map feature at ``step`` (:data:`NO_SIGNAL` where none)."""
    out = np.full(scenario.map.num_features, NO_SIGNAL, np.int8)
    signals = scenario.signals
    if step >= signals.num_steps or out.size == 0:
        return out
    valid = signals.valid[step]
    lane_ids = signals.lane_ids[step][valid]
    states = signals.states[step][valid]
    if lane_ids.size == 0:
        return out
    order = np.argsort(lane_ids, kind="stable")
    lane_ids, states = lane_ids[order], states[order]
    pos = np.clip(np.searchsorted(lane_ids, scenario.map.ids), 0, lane_ids.size - 1)
    hit = (lane_ids[pos] == scenario.map.ids) & (scenario.map.kinds == MapFeatureKind.LANE)
    out[hit] = states[pos[hit]]
    return out


def _runs(feat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N,) bool first point of each run of equal ``feat`` values, and (N,) rank in its run."""
    n = feat.size
    starts = np.r_[True, feat[1:] != feat[:-1]] if n else np.zeros(0, bool)
    start_pos = np.maximum.accumulate(np.where(starts, np.arange(n), 0)) if n else np.zeros(0, int)
    return starts, np.arange(n) - start_pos


def road_polylines(scenario: Scenario, config: FeatureConfig) -> RoadPolylines:
    """Cut the scenario's map into polylines (shared by all targets of the scenario)."""
    m: MapFeatures = scenario.map
    feature = m.points_xyz.row_index()
    idx = _point_order(m, feature, close_polygons=config.close_polygons)
    feat = feature[idx]
    # Thin polylines to every stride-th point of their feature, keeping each feature's last point.
    _, rank = _runs(feat)
    last = np.r_[feat[1:] != feat[:-1], True] if feat.size else np.zeros(0, bool)
    # Polygon corners are not dense samples: only polylines are thinned.
    polygon = np.isin(m.kinds[feat], np.asarray(POLYGON_KINDS, np.int8))
    kept = (rank % config.road_point_stride == 0) | last | polygon
    idx, feat = idx[kept], feat[kept]
    pts = m.points_xyz.values[:, :2][idx]
    xy, direction, mask, polyline_feature = _cut_polylines(
        pts, _directions(pts, feat), feat, config.points_per_polyline
    )
    signal = _signal_states_at(scenario, scenario.current_time_index)
    return RoadPolylines(
        xy=xy,
        direction=direction,
        mask=mask,
        kinds=m.kinds[polyline_feature],
        types=m.types[polyline_feature],
        signal_states=signal[polyline_feature],
        speed_limit_mps=(m.speed_limit_mph[polyline_feature] * MPH_TO_MPS).astype(np.float32),
    )


def _point_order(m: MapFeatures, feature: np.ndarray, *, close_polygons: bool) -> np.ndarray:
    """Indices of the finite map points in feature order, each polygon closed if asked.

    ``feature`` is the (N,) feature index of each point. A closing point is a copy of the
    polygon's first valid point, sorted after its last.
    """
    keep = np.isfinite(m.points_xyz.values[:, :2]).all(axis=1)
    order = np.flatnonzero(keep)
    if not (close_polygons and m.num_features):
        return order
    is_polygon = np.isin(m.kinds, np.asarray(POLYGON_KINDS, np.int8))
    counts = np.bincount(feature[order], minlength=m.num_features)
    first = np.full(m.num_features, -1, np.int64)
    first_pos = np.r_[0, np.cumsum(counts)[:-1]]
    has = counts > 0
    first[has] = order[first_pos[has]]
    closing = first[is_polygon & (counts >= 3)]
    idx = np.concatenate([order, closing])
    tie = np.concatenate([np.zeros(order.size, np.int8), np.ones(closing.size, np.int8)])
    rank = np.concatenate([order, np.full(closing.size, np.iinfo(np.int64).max)])
    return idx[np.lexsort((rank, tie, feature[idx]))]


def _directions(pts: np.ndarray, feat: np.ndarray) -> np.ndarray:
    """(N, 2) unit direction of each point to the next of its feature (the last: from the
    previous; zeros for a feature of one point), for (N, 2) ``pts`` of features ``feat``."""
    direction = np.zeros_like(pts)
    if not pts.shape[0]:
        return direction
    same_next = np.r_[feat[1:] == feat[:-1], False]
    same_prev = np.r_[False, feat[1:] == feat[:-1]]
    step = np.zeros_like(pts)
    step[:-1] = pts[1:] - pts[:-1]
    direction[same_next] = step[same_next]
    back = same_prev & ~same_next
    direction[back] = step[np.flatnonzero(back) - 1]
    norm = np.linalg.norm(direction, axis=1, keepdims=True)
    return np.divide(direction, norm, out=np.zeros_like(direction), where=norm > 1e-9)


def _cut_polylines(
    pts: np.ndarray, direction: np.ndarray, feat: np.ndarray, v: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Consecutive runs of at most ``v`` points of one feature: (S, V, 2) points, (S, V, 2)
    directions, (S, V) mask and (S,) feature of each polyline."""
    starts, rank = _runs(feat)
    new_polyline = starts | (rank % v == 0)
    polyline = np.cumsum(new_polyline) - 1
    slot = rank % v
    s = int(polyline[-1]) + 1 if pts.shape[0] else 0
    out_xy = np.zeros((s, v, 2))
    out_dir = np.zeros((s, v, 2))
    out_mask = np.zeros((s, v), bool)
    out_xy[polyline, slot] = pts
    out_dir[polyline, slot] = direction
    out_mask[polyline, slot] = True
    return out_xy, out_dir, out_mask, feat[new_polyline]


def _finite_states(scenario: Scenario) -> np.ndarray:
    """(A, T) bool: every field of the state is finite."""
    t = scenario.tracks
    ok = np.isfinite(t.x) & np.isfinite(t.y)
    for name in ("heading", "velocity_x", "velocity_y", "length", "width", "height"):
        ok &= np.isfinite(getattr(t, name))
    return ok


def select_targets(
    scenario: Scenario, config: FeatureConfig, *, all_agents: bool = False
) -> tuple[np.ndarray, Counter[str]]:
    """(R,) track indices to build samples for, and the targets skipped, by reason.

    The scenario's tracks_to_predict in proto order; with ``all_agents``, followed by every other
    vehicle, pedestrian or cyclist valid at the current step with at least
    ``config.min_future_steps`` valid future states.
    """
    skipped: Counter[str] = Counter()
    cur = scenario.current_time_index
    tracks = scenario.tracks
    candidates = scenario.tracks_to_predict
    if all_agents and tracks.num_tracks:
        future = tracks.valid[:, cur + 1 : cur + 1 + NUM_FUTURE_STEPS].sum(axis=1)
        typed = np.isin(tracks.object_types, np.asarray(EVALUATED_OBJECT_TYPES, np.int8))
        extra = np.flatnonzero(tracks.valid[:, cur] & typed & (future >= config.min_future_steps))
        candidates = np.concatenate([candidates, extra[~np.isin(extra, candidates)]])
    if candidates.size == 0:
        skipped[SKIP_NO_TARGETS] += 1
        return candidates, skipped
    valid = tracks.valid[candidates, cur]
    finite = _finite_states(scenario)[candidates, cur]
    for reason, count in (
        (SKIP_TARGET_INVALID, (~valid).sum()),
        (SKIP_NONFINITE, (valid & ~finite).sum()),
    ):
        if count:
            skipped[reason] += int(count)
    return candidates[valid & finite], skipped


MAX_CHUNK_ELEMENTS = 1 << 22
"""Elements of the largest per-target selection array of one pass of :func:`build_samples`
(about 32 MB of float64); targets are processed in chunks below it."""


def build_samples(
    scenario: Scenario,
    config: FeatureConfig,
    *,
    all_agents: bool = False,
    max_chunk_elements: int = MAX_CHUNK_ELEMENTS,
) -> SampleSet:
    """The samples of one scenario's targets (see :func:`select_targets`), and skips by reason.

    Never raises on bad states: invalid or non-finite targets are skipped and counted;
    non-finite states of other agents and non-finite map points are treated as invalid; an
    empty roadgraph gives samples with zero polylines. Memory is bounded whatever the number of
    targets (chunks of ``max_chunk_elements``); the chunking does not change the samples.
    """
    targets, skipped = select_targets(scenario, config, all_agents=all_agents)
    result = SampleSet(skipped=skipped, num_scenarios=1)
    if targets.size == 0:
        return result
    polylines = road_polylines(scenario, config)
    state_ok = scenario.tracks.valid & _finite_states(scenario)
    # The selection arrays are (R, A) and (R, S, V) per pass: with every agent a target on a
    # large map that is gigabytes, so targets go in chunks of a bounded number of elements.
    per_target = max(
        scenario.tracks.num_tracks, polylines.num_polylines * config.points_per_polyline, 1
    )
    chunk = max(1, max_chunk_elements // per_target)
    for start in range(0, targets.size, chunk):
        result.samples.extend(
            _target_samples(scenario, config, targets[start : start + chunk], polylines, state_ok)
        )
    return result


@dataclass(frozen=True, eq=False)
class _Frames:
    """The agent frames of R targets: each target's pose at the current step.

    Attributes:
        origin: (R, 2) float64 world position.
        heading: (R,) float64 world heading, radians.
    """

    origin: np.ndarray
    heading: np.ndarray

    @property
    def cos(self) -> np.ndarray:
        """(R, 1, 1) float64 cosine of the heading (broadcasts over two trailing axes)."""
        return np.cos(self.heading)[:, None, None]

    @property
    def sin(self) -> np.ndarray:
        """(R, 1, 1) float64 sine of the heading."""
        return np.sin(self.heading)[:, None, None]


@dataclass(frozen=True, eq=False)
class _Selection:
    """The slots chosen for R targets, nearest first, padded to the largest count.

    Attributes:
        index: (R, K) int64 chosen track or polyline of each slot.
        used: (R, K) bool slot holds a choice (a prefix of each row).
        count: (R,) int64 slots used.
    """

    index: np.ndarray
    used: np.ndarray
    count: np.ndarray


@dataclass(frozen=True, eq=False)
class _History:
    """The history window of every track at the current step.

    Attributes:
        steps: (H,) int64 scenario steps of the window (negative before the scenario starts).
        steps_clipped: (H,) the same, clipped into the scenario.
        valid: (A, H) bool valid, finite, in-range state.
    """

    steps: np.ndarray
    steps_clipped: np.ndarray
    valid: np.ndarray


def _target_samples(
    scenario: Scenario,
    config: FeatureConfig,
    targets: np.ndarray,
    polylines: RoadPolylines,
    state_ok: np.ndarray,
) -> list[Sample]:
    """The samples of (R,) ``targets``; ``polylines`` and (A, T) ``state_ok`` are the scenario's."""
    tracks = scenario.tracks
    cur = scenario.current_time_index
    frames = _Frames(
        origin=np.stack([tracks.x[targets, cur], tracks.y[targets, cur]], axis=-1),
        heading=tracks.heading[targets, cur].astype(np.float64),
    )
    history = _history(scenario, config, state_ok)
    agents = _select_agents(scenario, config, targets, frames, history)
    agent_tokens, agent_token_mask = _agent_tokens(scenario, config, frames, history, agents)
    ahead_xy = _ahead(config, tracks, targets, cur)
    road_set = _select_polylines(config, polylines, frames, ahead_xy)
    road_tokens, road_token_mask = _road_tokens(polylines, frames, road_set)
    future_xy, future_mask = _future(scenario, targets, frames, state_ok)
    agent_object_types = tracks.object_types[agents.index]
    agent_is_sdc = (agents.index == scenario.sdc_track_index) & agents.used
    samples: list[Sample] = []
    for r in range(targets.size):  # split padded arrays into samples: slicing only
        a, p = int(agents.count[r]), int(road_set.count[r])
        chosen = road_set.index[r, :p]
        samples.append(
            Sample(
                agent_tokens=agent_tokens[r, :a],
                agent_token_mask=agent_token_mask[r, :a],
                agent_object_types=agent_object_types[r, :a],
                agent_is_sdc=agent_is_sdc[r, :a],
                road_tokens=road_tokens[r, :p],
                road_token_mask=road_token_mask[r, :p],
                road_kinds=polylines.kinds[chosen],
                road_types=polylines.types[chosen],
                road_signal_states=polylines.signal_states[chosen],
                road_speed_limit_mps=polylines.speed_limit_mps[chosen],
                future_xy=future_xy[r],
                future_mask=future_mask[r],
                origin_xy=frames.origin[r],
                heading=float(frames.heading[r]),
                scenario_id=scenario.scenario_id,
                track_id=int(tracks.ids[targets[r]]),
                object_type=int(tracks.object_types[targets[r]]),
            )
        )
    return samples


def _history(scenario: Scenario, config: FeatureConfig, state_ok: np.ndarray) -> _History:
    """The ``config.num_history_steps`` steps up to the current one, and which states count."""
    h = config.num_history_steps
    cur = scenario.current_time_index
    steps = np.arange(cur - h + 1, cur + 1)
    steps_c = np.clip(steps, 0, scenario.tracks.num_steps - 1)
    return _History(steps=steps, steps_clipped=steps_c, valid=state_ok[:, steps_c] & (steps >= 0))


def _select_agents(
    scenario: Scenario,
    config: FeatureConfig,
    targets: np.ndarray,
    frames: _Frames,
    history: _History,
) -> _Selection:
    """Each target first, then the SDC, then the nearest agents within the radius."""
    tracks = scenario.tracks
    num_tracks = tracks.num_tracks
    h = config.num_history_steps
    has_history = np.asarray(history.valid.any(axis=1))
    last = h - 1 - np.argmax(history.valid[:, ::-1], axis=1)  # last valid history slot
    rows_a = np.arange(num_tracks)
    at_last = history.steps_clipped[last]
    ref_xy = np.stack([tracks.x[rows_a, at_last], tracks.y[rows_a, at_last]], -1)
    # Distances in whole centimetres: ties then break by index, not by rounding noise, so the
    # selection is the same under a rigid motion of the scene.
    dist = np.linalg.norm(ref_xy[None] - frames.origin[:, None], axis=-1)
    dist = np.round(dist * 100.0) / 100.0
    key = np.where(has_history[None] & (dist <= config.agent_radius_m), dist, np.inf)
    sdc = scenario.sdc_track_index
    if 0 <= sdc < num_tracks and has_history[sdc]:
        key[:, sdc] = -1.0
    key[np.arange(targets.size), targets] = -2.0
    num_slots = min(config.max_agents, num_tracks)
    sel = np.argsort(key, axis=1, kind="stable")[:, :num_slots]  # (R, A')
    count = np.minimum(np.isfinite(key).sum(axis=1), num_slots)
    used = np.arange(num_slots)[None] < count[:, None]  # (R, A')
    a_max = int(count.max())
    return _Selection(index=sel[:, :a_max], used=used[:, :a_max], count=count)


_STATE_FIELDS = ("x", "y", "velocity_x", "velocity_y", "heading", "length", "width", "height")


def _agent_tokens(
    scenario: Scenario,
    config: FeatureConfig,
    frames: _Frames,
    history: _History,
    agents: _Selection,
) -> tuple[np.ndarray, np.ndarray]:
    """(R, A', H, AGENT_POINT_DIM) float32 history tokens of the chosen agents, and their mask."""
    tracks = scenario.tracks
    mask = history.valid[agents.index] & agents.used[..., None]  # (R, A', H)
    # Gather the history window of every field once, then the selected agents of each target.
    window = np.stack(
        [getattr(tracks, name)[:, history.steps_clipped] for name in _STATE_FIELDS], axis=-1
    )[agents.index]  # (R, A', H, 8) float64
    # Invalid states carry stale or non-finite values: zero them before any arithmetic.
    window = np.where(mask[..., None], window, 0.0)
    dx = window[..., 0] - frames.origin[:, 0, None, None]
    dy = window[..., 1] - frames.origin[:, 1, None, None]
    tokens = encode_agent_tokens(
        np.empty((*mask.shape, AGENT_POINT_DIM), np.float32),
        mask,
        xy=rotate_into_frame(dx, dy, frames.cos, frames.sin),
        velocity_xy=rotate_into_frame(window[..., 2], window[..., 3], frames.cos, frames.sin),
        heading=window[..., 4] - frames.heading[:, None, None],
        size=window[..., 5:8],
        time_s=history_time_s(config.num_history_steps)[None, None],
    )
    return tokens, mask


def _ahead(config: FeatureConfig, tracks: Tracks, targets: np.ndarray, cur: int) -> np.ndarray:
    """(R, 2) float64 world displacement of each target over ``config.road_ahead_s`` at its
    current velocity, at most ``config.road_radius_m`` long (zeros when the option is off)."""
    v = np.stack([tracks.velocity_x[targets, cur], tracks.velocity_y[targets, cur]], -1)
    ahead = v.astype(np.float64) * config.road_ahead_s
    length = np.linalg.norm(ahead, axis=-1, keepdims=True)
    return ahead * np.minimum(1.0, config.road_radius_m / np.maximum(length, 1e-9))


def _point_distances(far: np.ndarray, frames: _Frames, ahead_xy: np.ndarray) -> np.ndarray:
    """(R, S, V) distance of every polyline point (S, V, 2) to each target's path: the segment
    from its position along (R, 2) ``ahead_xy`` (its position where that is zero)."""
    ddx = far[None, ..., 0] - frames.origin[:, 0, None, None]
    ddy = far[None, ..., 1] - frames.origin[:, 1, None, None]
    if not ahead_xy.any():
        return np.sqrt(ddx * ddx + ddy * ddy)
    ux, uy = ahead_xy[:, 0, None, None], ahead_xy[:, 1, None, None]
    length2 = np.maximum(ux * ux + uy * uy, 1e-12)
    t = np.clip((ddx * ux + ddy * uy) / length2, 0.0, 1.0)
    ex, ey = ddx - t * ux, ddy - t * uy
    return np.sqrt(ex * ex + ey * ey)


def _select_polylines(
    config: FeatureConfig, polylines: RoadPolylines, frames: _Frames, ahead_xy: np.ndarray
) -> _Selection:
    """The nearest ``config.max_polylines`` polylines within the radius (by their nearest point
    to the target's position, or to its path ahead: :func:`_ahead`)."""
    r, s = frames.heading.size, polylines.num_polylines
    num_kept = min(config.max_polylines, s)
    if not s:
        empty = np.zeros((r, 0), np.int64)
        return _Selection(index=empty, used=empty.astype(bool), count=np.zeros(r, np.int64))
    # Squared distances to every point; padding points sit far away instead of being masked.
    far = np.where(polylines.mask[..., None], polylines.xy, 1e9)
    d = _point_distances(far, frames, ahead_xy).min(axis=2)  # (R, S)
    d = np.round(d * 100.0) / 100.0
    d[d > config.road_radius_m] = np.inf
    if num_kept < s:
        part = np.argpartition(d, num_kept - 1, axis=1)[:, :num_kept]
        inner = np.argsort(np.take_along_axis(d, part, 1), axis=1, kind="stable")
        sel = np.take_along_axis(part, inner, 1)
    else:
        sel = np.argsort(d, axis=1, kind="stable")
    count = np.minimum(np.isfinite(d).sum(axis=1), num_kept)
    sel = sel[:, : int(count.max())]
    return _Selection(index=sel, used=np.arange(sel.shape[1])[None] < count[:, None], count=count)


def _road_tokens(
    polylines: RoadPolylines, frames: _Frames, road_set: _Selection
) -> tuple[np.ndarray, np.ndarray]:
    """(R, P, V, ROAD_POINT_DIM) float32 point tokens of the chosen polylines, and their mask."""
    mask = polylines.mask[road_set.index] & road_set.used[..., None]  # (R, P, V)
    pts = polylines.xy[road_set.index]  # (R, P, V, 2)
    dirs = polylines.direction[road_set.index]
    # Offsets in float32 before the rotation (as the cache was always built).
    rdx = (pts[..., 0] - frames.origin[:, 0, None, None]).astype(np.float32)
    rdy = (pts[..., 1] - frames.origin[:, 1, None, None]).astype(np.float32)
    c32, s32 = frames.cos.astype(np.float32), frames.sin.astype(np.float32)
    tokens = encode_road_tokens(
        np.empty((*mask.shape, ROAD_POINT_DIM), np.float32),
        mask,
        xy=rotate_into_frame(rdx, rdy, c32, s32),
        direction_xy=rotate_into_frame(dirs[..., 0], dirs[..., 1], c32, s32),
    )
    return tokens, mask


def _future(
    scenario: Scenario, targets: np.ndarray, frames: _Frames, state_ok: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(R, 80, 2) float32 future of each target in its frame (zeros where invalid), and mask."""
    tracks = scenario.tracks
    cur, num_steps = scenario.current_time_index, tracks.num_steps
    fsteps = np.arange(cur + 1, cur + 1 + NUM_FUTURE_STEPS)
    fsteps_c = np.clip(fsteps, 0, max(num_steps - 1, 0))
    mask = state_ok[targets][:, fsteps_c] & (fsteps < num_steps)  # (R, 80)
    xy = np.stack([tracks.x[targets][:, fsteps_c], tracks.y[targets][:, fsteps_c]], -1)
    origin = frames.origin
    agent = world_to_agent(np.where(mask[..., None], xy, origin[:, None]), origin, frames.heading)
    return np.where(mask[..., None], agent, 0.0).astype(np.float32), mask
