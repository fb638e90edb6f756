"""Agent-centric samples of a scenario: the hierarchical vector representation, per target.

Each target's frame is its pose at the current step. A sample holds the target and its nearest
agents (the SDC always in) with their history as point tokens, the nearest road polyline
segments with points and directions, and the target's future in the agent frame.

Everything is vectorised over targets, agents, segments and points: the only Python loop is
over the targets when the padded arrays are split into :class:`Sample` objects.

Legend: R targets of a scenario, A tracks (or agent slots), H history steps, F map features,
N map points, S segments, V points per segment.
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
    STEP_S,
    MapFeatureKind,
)
from golfer.data.batch import (
    AGENT_COS_HEADING,
    AGENT_HEIGHT,
    AGENT_LENGTH,
    AGENT_POINT_DIM,
    AGENT_SIN_HEADING,
    AGENT_TIME,
    AGENT_VALID,
    AGENT_VX,
    AGENT_VY,
    AGENT_WIDTH,
    AGENT_X,
    AGENT_Y,
    ROAD_DIR_X,
    ROAD_DIR_Y,
    ROAD_POINT_DIM,
    ROAD_X,
    ROAD_Y,
)
from golfer.data.config import FeatureConfig
from golfer.data.sample import (
    NO_SIGNAL,
    SKIP_NO_TARGETS,
    SKIP_NONFINITE,
    SKIP_TARGET_INVALID,
    Sample,
    SampleSet,
)
from golfer.geometry import rotate_into_frame, world_to_agent
from golfer.scenario import MapFeatures, Scenario


@dataclass(frozen=True, eq=False)
class RoadSegments:
    """A scenario's map cut into segments of at most V points, world frame.

    Attributes:
        xy: (S, V, 2) float64 points (zeros where invalid).
        direction: (S, V, 2) float64 unit direction to the next point of the feature
            (the last point: from the previous one; zeros for a single point).
        mask: (S, V) bool valid points (a prefix of each row).
        kinds, types, signal_states: (S,) int8 codes of the segment's feature.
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
    def num_segments(self) -> int:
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


def road_segments(scenario: Scenario, config: FeatureConfig) -> RoadSegments:
    """Cut the scenario's map into segments (shared by all targets of the scenario)."""
    m: MapFeatures = scenario.map
    v = config.points_per_polyline
    xy = m.points_xyz.values[:, :2]
    feature = m.points_xyz.row_index()
    keep = np.isfinite(xy).all(axis=1)
    order = np.flatnonzero(keep)
    if config.close_polygons and m.num_features:
        # A closing point is a copy of the first valid point, sorted after the feature's last.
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
        sort = np.lexsort((rank, tie, feature[idx]))
        idx = idx[sort]
    else:
        idx = order
    feat = feature[idx]
    # Thin polylines to every stride-th point of their feature, keeping each feature's last point.
    _, rank = _runs(feat)
    last = np.r_[feat[1:] != feat[:-1], True] if feat.size else np.zeros(0, bool)
    # Polygon corners are not dense samples: only polylines are thinned.
    polygon = np.isin(m.kinds[feat], np.asarray(POLYGON_KINDS, np.int8))
    kept = (rank % config.road_point_stride == 0) | last | polygon
    idx, feat = idx[kept], feat[kept]
    pts = xy[idx]
    n = idx.size

    direction = np.zeros_like(pts)
    if n:
        same_next = np.r_[feat[1:] == feat[:-1], False]
        same_prev = np.r_[False, feat[1:] == feat[:-1]]
        step = np.zeros_like(pts)
        step[:-1] = pts[1:] - pts[:-1]
        direction[same_next] = step[same_next]
        back = same_prev & ~same_next
        direction[back] = step[np.flatnonzero(back) - 1]
        norm = np.linalg.norm(direction, axis=1, keepdims=True)
        direction = np.divide(direction, norm, out=np.zeros_like(direction), where=norm > 1e-9)

    # Segments: consecutive runs of at most V points of one feature.
    starts, rank = _runs(feat)
    new_segment = starts | (rank % v == 0)
    segment = np.cumsum(new_segment) - 1
    slot = rank % v
    s = int(segment[-1]) + 1 if n else 0
    seg_xy = np.zeros((s, v, 2))
    seg_dir = np.zeros((s, v, 2))
    seg_mask = np.zeros((s, v), bool)
    seg_xy[segment, slot] = pts
    seg_dir[segment, slot] = direction
    seg_mask[segment, slot] = True
    seg_feature = feat[new_segment]
    signal = _signal_states_at(scenario, scenario.current_time_index)
    return RoadSegments(
        xy=seg_xy,
        direction=seg_dir,
        mask=seg_mask,
        kinds=m.kinds[seg_feature],
        types=m.types[seg_feature],
        signal_states=signal[seg_feature],
        speed_limit_mps=(m.speed_limit_mph[seg_feature] * MPH_TO_MPS).astype(np.float32),
    )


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
    seg = road_segments(scenario, config)
    state_ok = scenario.tracks.valid & _finite_states(scenario)
    # The selection arrays are (R, A) and (R, S, V) per pass: with every agent a target on a
    # large map that is gigabytes, so targets go in chunks of a bounded number of elements.
    per_target = max(scenario.tracks.num_tracks, seg.num_segments * config.points_per_polyline, 1)
    chunk = max(1, max_chunk_elements // per_target)
    for start in range(0, targets.size, chunk):
        result.samples.extend(
            _target_samples(scenario, config, targets[start : start + chunk], seg, state_ok)
        )
    return result


def _target_samples(
    scenario: Scenario,
    config: FeatureConfig,
    targets: np.ndarray,
    seg: RoadSegments,
    state_ok: np.ndarray,
) -> list[Sample]:
    """The samples of (R,) ``targets``; ``seg`` and (A, T) ``state_ok`` are the scenario's."""
    samples: list[Sample] = []
    tracks = scenario.tracks
    cur = scenario.current_time_index
    num_tracks, num_steps = tracks.num_tracks, tracks.num_steps

    origin = np.stack([tracks.x[targets, cur], tracks.y[targets, cur]], axis=-1)  # (R, 2)
    heading = tracks.heading[targets, cur].astype(np.float64)  # (R,)

    # --- agents -------------------------------------------------------------------------------
    h = config.num_history_steps
    steps = np.arange(cur - h + 1, cur + 1)
    in_range = steps >= 0
    steps_c = np.clip(steps, 0, num_steps - 1)
    hist_valid = state_ok[:, steps_c] & in_range  # (A, H)
    has_history = np.asarray(hist_valid.any(axis=1))
    last = h - 1 - np.argmax(hist_valid[:, ::-1], axis=1)  # last valid history slot
    rows_a = np.arange(num_tracks)
    ref_xy = np.stack([tracks.x[rows_a, steps_c[last]], tracks.y[rows_a, steps_c[last]]], -1)
    # Distances in whole centimetres: ties then break by index, not by rounding noise, so the
    # selection is the same under a rigid motion of the scene.
    dist = np.round(np.linalg.norm(ref_xy[None] - origin[:, None], axis=-1) * 100.0) / 100.0
    key = np.where(has_history[None] & (dist <= config.agent_radius_m), dist, np.inf)
    sdc = scenario.sdc_track_index
    if 0 <= sdc < num_tracks and has_history[sdc]:
        key[:, sdc] = -1.0
    key[np.arange(targets.size), targets] = -2.0
    num_slots = min(config.max_agents, num_tracks)
    sel = np.argsort(key, axis=1, kind="stable")[:, :num_slots]  # (R, A')
    agent_count = np.minimum(np.isfinite(key).sum(axis=1), num_slots)
    slot_used = np.arange(num_slots)[None] < agent_count[:, None]  # (R, A')

    a_max = int(agent_count.max())
    sel, slot_used = sel[:, :a_max], slot_used[:, :a_max]
    tok_mask = hist_valid[sel] & slot_used[..., None]  # (R, A', H)
    # Gather the history window of every field once, then the selected agents of each target.
    window = np.stack(
        [
            getattr(tracks, name)[:, steps_c]
            for name in (
                "x",
                "y",
                "velocity_x",
                "velocity_y",
                "heading",
                "length",
                "width",
                "height",
            )
        ],
        axis=-1,
    )[sel]  # (R, A', H, 8) float64
    # Invalid states carry stale or non-finite values: zero them before any arithmetic.
    window = np.where(tok_mask[..., None], window, 0.0)
    cos_h = np.cos(heading)[:, None, None]
    sin_h = np.sin(heading)[:, None, None]
    dx = window[..., 0] - origin[:, 0, None, None]
    dy = window[..., 1] - origin[:, 1, None, None]
    vx, vy = window[..., 2], window[..., 3]
    rel_heading = window[..., 4] - heading[:, None, None]
    tokens = np.empty((*tok_mask.shape, AGENT_POINT_DIM), np.float32)
    tokens[..., AGENT_X], tokens[..., AGENT_Y] = rotate_into_frame(dx, dy, cos_h, sin_h)
    tokens[..., AGENT_VX], tokens[..., AGENT_VY] = rotate_into_frame(vx, vy, cos_h, sin_h)
    tokens[..., AGENT_SIN_HEADING] = np.sin(rel_heading)
    tokens[..., AGENT_COS_HEADING] = np.cos(rel_heading)
    tokens[..., AGENT_LENGTH] = window[..., 5]
    tokens[..., AGENT_WIDTH] = window[..., 6]
    tokens[..., AGENT_HEIGHT] = window[..., 7]
    tokens[..., AGENT_TIME] = ((steps - cur) * STEP_S)[None, None]
    tokens[..., AGENT_VALID] = 1.0
    tokens *= tok_mask[..., None]
    agent_types = tracks.object_types[sel]
    agent_is_sdc = (sel == sdc) & slot_used

    # --- road ---------------------------------------------------------------------------------
    s = seg.num_segments
    num_roads = min(config.max_polylines, s)
    if s:
        # Squared distances to every point; padding points sit far away instead of being masked.
        far = np.where(seg.mask[..., None], seg.xy, 1e9)
        ddx = far[None, ..., 0] - origin[:, 0, None, None]
        ddy = far[None, ..., 1] - origin[:, 1, None, None]
        d = np.sqrt((ddx * ddx + ddy * ddy).min(axis=2))  # (R, S)
        d = np.round(d * 100.0) / 100.0
        d[d > config.road_radius_m] = np.inf
        if num_roads < s:
            part = np.argpartition(d, num_roads - 1, axis=1)[:, :num_roads]
            inner = np.argsort(np.take_along_axis(d, part, 1), axis=1, kind="stable")
            road_sel = np.take_along_axis(part, inner, 1)
        else:
            road_sel = np.argsort(d, axis=1, kind="stable")
        road_count = np.minimum(np.isfinite(d).sum(axis=1), num_roads)
        road_sel = road_sel[:, : int(road_count.max())]
    else:
        road_sel = np.zeros((targets.size, 0), np.int64)
        road_count = np.zeros(targets.size, np.int64)
    road_used = np.arange(road_sel.shape[1])[None] < road_count[:, None]
    road_mask = seg.mask[road_sel] & road_used[..., None]  # (R, P, V)
    pts = seg.xy[road_sel]  # (R, P, V, 2)
    dirs = seg.direction[road_sel]
    rdx = (pts[..., 0] - origin[:, 0, None, None]).astype(np.float32)
    rdy = (pts[..., 1] - origin[:, 1, None, None]).astype(np.float32)
    c32, s32 = cos_h.astype(np.float32), sin_h.astype(np.float32)
    road_tokens = np.empty((*road_mask.shape, ROAD_POINT_DIM), np.float32)
    road_tokens[..., ROAD_X], road_tokens[..., ROAD_Y] = rotate_into_frame(rdx, rdy, c32, s32)
    road_tokens[..., ROAD_DIR_X], road_tokens[..., ROAD_DIR_Y] = rotate_into_frame(
        dirs[..., 0], dirs[..., 1], c32, s32
    )
    road_tokens *= road_mask[..., None]

    # --- future -------------------------------------------------------------------------------
    fsteps = np.arange(cur + 1, cur + 1 + NUM_FUTURE_STEPS)
    f_in = fsteps < num_steps
    fsteps_c = np.clip(fsteps, 0, max(num_steps - 1, 0))
    f_mask = state_ok[targets][:, fsteps_c] & f_in  # (R, 80)
    f_xy = np.stack([tracks.x[targets][:, fsteps_c], tracks.y[targets][:, fsteps_c]], -1)
    f_agent = world_to_agent(np.where(f_mask[..., None], f_xy, origin[:, None]), origin, heading)
    f_agent = np.where(f_mask[..., None], f_agent, 0.0).astype(np.float32)

    for r in range(targets.size):  # split padded arrays into samples: slicing only
        a, p = int(agent_count[r]), int(road_count[r])
        samples.append(
            Sample(
                agent_tokens=tokens[r, :a],
                agent_token_mask=tok_mask[r, :a],
                agent_types=agent_types[r, :a],
                agent_is_sdc=agent_is_sdc[r, :a],
                road_tokens=road_tokens[r, :p],
                road_token_mask=road_mask[r, :p],
                road_kinds=seg.kinds[road_sel[r, :p]],
                road_types=seg.types[road_sel[r, :p]],
                road_signal_states=seg.signal_states[road_sel[r, :p]],
                road_speed_limit_mps=seg.speed_limit_mps[road_sel[r, :p]],
                future_xy=f_agent[r],
                future_mask=f_mask[r],
                origin_xy=origin[r],
                heading=float(heading[r]),
                scenario_id=scenario.scenario_id,
                track_id=int(tracks.ids[targets[r]]),
                object_type=int(tracks.object_types[targets[r]]),
            )
        )
    return samples
