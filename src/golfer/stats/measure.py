"""The samples one scenario contributes to every statistic of :mod:`golfer.stats.spec`.

Legend: A tracks, T steps, K targets, F map features, N map points, S signal slots. Only valid
states are read; a quantity over several steps (acceleration, jerk, yaw rate) needs every one of
those steps valid.
"""

from __future__ import annotations

import numpy as np

from golfer.constants import STEP_S, MapFeatureKind, ObjectType
from golfer.geometry import wrap_angle
from golfer.metrics.trajectory_type import UNCLASSIFIABLE, classify_trajectories
from golfer.scenario import MAP_MAY_BE_CUT, Scenario, Tracks
from golfer.stats.spec import (
    MAP_KINDS,
    OBJECT_TYPES,
    TRAJECTORY_TYPES,
    TTC_HORIZON_S,
    VALIDITY_PATTERNS,
    YAW_RATE_MIN_SPEED_MPS,
)

Samples = dict[str, np.ndarray]


def scenario_samples(scenario: Scenario) -> Samples:
    """Samples of ``scenario`` per statistic name (continuous: values; categorical: indices).

    A scenario whose map may be cut (:data:`~golfer.scenario.MAP_MAY_BE_CUT`) gives no map
    samples: its feature counts, lane lengths and point density would describe the cut."""
    out: Samples = {}
    out.update(_track_samples(scenario.tracks))
    out.update(_motion_samples(scenario.tracks))
    out.update(_target_samples(scenario))
    if scenario.metadata.get(MAP_MAY_BE_CUT) != "true":
        out.update(_map_samples(scenario))
    out.update(_signal_samples(scenario))
    return out


def _type_masks(tracks: Tracks) -> dict[str, np.ndarray]:
    """(A,) bool per measured object type name."""
    return {
        name: tracks.object_types == ObjectType.VEHICLE + i for i, name in enumerate(OBJECT_TYPES)
    }


def validity_patterns(valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per track: (A,) int64 index into ``VALIDITY_PATTERNS`` and (A,) int64 number of gaps.

    A gap is a run of invalid steps between two valid ones.
    """
    t = valid.shape[1]
    any_valid = valid.any(axis=1)
    first = np.argmax(valid, axis=1)
    last = t - 1 - np.argmax(valid[:, ::-1], axis=1)
    # Starts of invalid runs that follow a valid step and lie before the last valid step.
    run_start = ~valid[:, 1:] & valid[:, :-1]
    before_last = np.arange(1, t)[None, :] < last[:, None]
    gaps = (run_start & before_last).sum(axis=1)
    enters, leaves = first > 0, last < t - 1
    pattern = np.select(
        [~any_valid, gaps > 0, enters & leaves, enters, leaves],
        [
            VALIDITY_PATTERNS.index("never_valid"),
            VALIDITY_PATTERNS.index("gaps"),
            VALIDITY_PATTERNS.index("enters_and_leaves"),
            VALIDITY_PATTERNS.index("enters"),
            VALIDITY_PATTERNS.index("leaves"),
        ],
        VALIDITY_PATTERNS.index("full"),
    )
    return pattern.astype(np.int64), np.where(any_valid, gaps, 0).astype(np.int64)


def _track_samples(tracks: Tracks) -> Samples:
    pattern, gaps = validity_patterns(tracks.valid)
    out: Samples = {
        "tracks_per_scenario": np.array([tracks.num_tracks]),
        "valid_fraction": tracks.valid.mean(axis=1) if tracks.num_steps else np.zeros(0),
        "gaps_per_track": gaps,
        "validity_pattern": pattern,
    }
    for name, mask in _type_masks(tracks).items():
        out[f"tracks_per_scenario.{name}"] = np.array([int(mask.sum())])
    return out


def _motion_samples(tracks: Tracks) -> Samples:
    valid = tracks.valid
    speed = np.hypot(tracks.velocity_x, tracks.velocity_y).astype(np.float64)
    pair = valid[:, 1:] & valid[:, :-1]
    triple = pair[:, 1:] & pair[:, :-1]
    accel = np.diff(speed, axis=1) / STEP_S
    jerk = np.diff(accel, axis=1) / STEP_S
    yaw_rate = wrap_angle(np.diff(tracks.heading.astype(np.float64), axis=1)) / STEP_S
    moving = (
        pair & (speed[:, 1:] >= YAW_RATE_MIN_SPEED_MPS) & (speed[:, :-1] >= YAW_RATE_MIN_SPEED_MPS)
    )
    out: Samples = {}
    for name, mask in _type_masks(tracks).items():
        rows = mask[:, None]
        out[f"speed_mps.{name}"] = speed[valid & rows]
        out[f"accel_mps2.{name}"] = accel[pair & rows]
        out[f"jerk_mps3.{name}"] = jerk[triple & rows]
        out[f"yaw_rate_radps.{name}"] = yaw_rate[moving & rows]
    return out


def time_to_collision(
    xy: np.ndarray, velocity_xy: np.ndarray, radius: np.ndarray, targets: np.ndarray
) -> np.ndarray:
    """Constant-velocity time until each target's disc first touches another track's disc.

    Args:
        xy, velocity_xy: (A, 2) current positions (m) and velocities (m/s) of the valid tracks.
        radius: (A,) disc radius of each track (m).
        targets: (K,) int64 indices of the targets among the A tracks.

    Returns:
        (K,) float64 seconds; 0 where the discs already touch, ``inf`` where they never do.
    """
    p = xy[None, :, :] - xy[targets, None, :]  # (K, A, 2) others relative to each target
    v = velocity_xy[None, :, :] - velocity_xy[targets, None, :]
    r = radius[None, :] + radius[targets, None]
    # |p + v t| = r: a t^2 + 2 b t + c = 0 with a = v.v, b = p.v, c = p.p - r^2.
    a = (v * v).sum(axis=2)
    b = (p * v).sum(axis=2)
    c = (p * p).sum(axis=2) - r * r
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-b - np.sqrt(np.where(disc >= 0, disc, 0.0))) / a
    hits = (a > 0) & (disc >= 0) & (t >= 0)
    t = np.where(c <= 0, 0.0, np.where(hits, t, np.inf))
    t[np.arange(len(targets)), targets] = np.inf
    return t.min(axis=1, initial=np.inf)


def _target_samples(scenario: Scenario) -> Samples:
    tracks, c = scenario.tracks, scenario.current_time_index
    targets = scenario.tracks_to_predict.astype(np.int64)
    xy = tracks.xy()
    velocity = np.stack([tracks.velocity_x, tracks.velocity_y], axis=-1).astype(np.float64)
    classes = classify_trajectories(
        xy[targets], tracks.heading[targets], velocity[targets], tracks.valid[targets], c
    )
    classes = np.where(classes == UNCLASSIFIABLE, len(TRAJECTORY_TYPES) - 1, classes)
    out: Samples = {
        "targets_per_scenario": np.array([len(targets)]),
        "target_trajectory_type": classes.astype(np.int64),
        "objects_of_interest": np.array([len(scenario.objects_of_interest)]),
    }
    now = np.flatnonzero(tracks.valid[:, c]) if c < tracks.num_steps else np.zeros(0, np.int64)
    position = np.full(tracks.num_tracks, -1, dtype=np.int64)
    position[now] = np.arange(len(now))
    target_now = position[targets]
    target_now = target_now[target_now >= 0]
    if len(now) < 2 or len(target_now) == 0:
        out["target_nn_distance_m"] = np.zeros(0)
        out["target_ttc_s"] = np.zeros(0)
        return out
    p = xy[now, c]
    gap = np.hypot(*(p[None, :, :] - p[target_now, None, :]).transpose(2, 0, 1))
    gap[np.arange(len(target_now)), target_now] = np.inf
    out["target_nn_distance_m"] = gap.min(axis=1)
    radius = (tracks.length[now, c] + tracks.width[now, c]).astype(np.float64) / 4.0
    ttc = time_to_collision(p, velocity[now, c], radius, target_now)
    out["target_ttc_s"] = np.minimum(ttc, TTC_HORIZON_S)
    return out


def _map_samples(scenario: Scenario) -> Samples:
    m = scenario.map
    kinds = m.kinds.astype(np.int64)
    per_kind = np.bincount(kinds, minlength=len(MAP_KINDS))
    out: Samples = {"map_feature_kind": kinds}
    for i, name in enumerate(MAP_KINDS):
        out[f"map_features_per_scenario.{name}"] = np.array([int(per_kind[i])])
    pts = m.points_xyz.values[:, :2]
    owner = m.points_xyz.row_index()
    seg = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(0)
    same = owner[1:] == owner[:-1]
    length = np.bincount(owner[1:][same], weights=seg[same], minlength=m.num_features)
    out["lane_length_m"] = length[kinds == MapFeatureKind.LANE]
    if len(pts):
        extent = pts.max(axis=0) - pts.min(axis=0)
        area_km2 = max(float(extent[0] * extent[1]) / 1e6, 1e-6)
        out["map_points_per_km2"] = np.array([len(pts) / area_km2])
    else:
        out["map_points_per_km2"] = np.zeros(0)
    return out


def _signal_samples(scenario: Scenario) -> Samples:
    s = scenario.signals
    return {
        "signal_state": s.states[s.valid].astype(np.int64),
        "signal_lanes_per_step": s.valid.sum(axis=1),
    }
