"""Per-group measurements of one batch of official-op inputs (validation and the vectorised core).

Legend: B batch rows (scenarios), M prediction groups per row, K joint predictions (modes), N
agents per joint prediction, P prediction steps (16), A ground-truth agents, T track steps (91),
S measurement steps (3), G groups in use (flattened over B and M), Q (group, candidate) pairs.

Every rule follows ``docs/womd-motion-metrics.md`` (sections in brackets). All arithmetic is in
float64 from the given inputs, as in the official code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from golfer.constants import NUM_OBJECT_TYPES
from golfer.geometry import rotate_into_frame
from golfer.metrics.boxes import bounding_radius, boxes_overlap, trajectory_box_headings
from golfer.metrics.config import MetricsConfig
from golfer.metrics.trajectory_type import (
    UNCLASSIFIABLE,
    classify_trajectories,
    joint_trajectory_bucket,
)

# Joint-prediction object type [§4]: priority of each ObjectType value (UNSET 0 < OTHER 1 <
# VEHICLE 2 < PEDESTRIAN 3 < CYCLIST 4), and its inverse.
_TYPE_PRIORITY = np.array([0, 2, 3, 4, 1], dtype=np.int64)
_TYPE_BY_PRIORITY = np.argsort(_TYPE_PRIORITY)

# GT feature columns of the op's ground_truth_trajectory.
_X, _Y, _LENGTH, _WIDTH, _HEADING, _VX, _VY = range(7)


@dataclass(frozen=True)
class OpInputs:
    """Validated official-op inputs (shapes in the module legend).

    Attributes:
        prediction_trajectory: (B, M, K, N, P, 2) float64.
        prediction_score: (B, M, K) float64.
        ground_truth_trajectory: (B, A, T, 7) float64 (x, y, length, width, heading, vx, vy).
        ground_truth_is_valid: (B, A, T) bool.
        prediction_ground_truth_indices: (B, M, N) int64.
        prediction_ground_truth_indices_mask: (B, M, N) bool.
        object_type: (B, A) int64.
    """

    prediction_trajectory: np.ndarray
    prediction_score: np.ndarray
    ground_truth_trajectory: np.ndarray
    ground_truth_is_valid: np.ndarray
    prediction_ground_truth_indices: np.ndarray
    prediction_ground_truth_indices_mask: np.ndarray
    object_type: np.ndarray


def _as_array(name: str, value: Any, kind: str, shape: tuple[int | str, ...]) -> np.ndarray:
    """``value`` as an array of dtype kind ``kind`` and ``shape`` (a str entry matches any size)."""
    expected = "shape [" + ", ".join(str(d) for d in shape) + "]"
    try:
        array = np.asarray(value)
    except Exception as exc:
        raise ValueError(
            f"{name}: expected {expected}, got {type(value).__name__} ({exc})"
        ) from None
    kinds = {"f": "f", "i": "iu", "b": "b"}[kind]
    if array.dtype.kind not in kinds:
        what = {"f": "a floating dtype", "i": "an integer dtype", "b": "dtype bool"}[kind]
        raise ValueError(f"{name}: expected {what}, got dtype {array.dtype}")
    if array.ndim != len(shape) or any(
        isinstance(want, int) and got != want for got, want in zip(array.shape, shape)
    ):
        raise ValueError(f"{name}: expected {expected}, got shape {array.shape}")
    return array


def validate_op_inputs(
    prediction_trajectory: Any,
    prediction_score: Any,
    ground_truth_trajectory: Any,
    ground_truth_is_valid: Any,
    prediction_ground_truth_indices: Any,
    prediction_ground_truth_indices_mask: Any,
    object_type: Any,
    config: MetricsConfig,
) -> OpInputs:
    """Check shapes, dtypes and values of the op inputs; ValueError naming the argument."""
    p_steps, t_steps = config.num_prediction_steps, config.num_track_steps
    pred = _as_array(
        "prediction_trajectory", prediction_trajectory, "f", ("B", "M", "K", "N", p_steps, 2)
    )
    b, m, k, n = pred.shape[:4]
    dims = {"B": b, "M": m, "K": k, "N": n}
    empty = [name for name, size in dims.items() if size == 0]
    if empty:
        raise ValueError(
            f"prediction_trajectory: empty batch (dimension {', '.join(empty)} is 0 in {pred.shape})"
        )
    score = _as_array("prediction_score", prediction_score, "f", (b, m, k))
    gt = _as_array("ground_truth_trajectory", ground_truth_trajectory, "f", (b, "A", t_steps, 7))
    a = gt.shape[1]
    if a == 0:
        raise ValueError("ground_truth_trajectory: empty batch (no ground-truth agents, A = 0)")
    valid = _as_array("ground_truth_is_valid", ground_truth_is_valid, "b", (b, a, t_steps))
    idx = _as_array(
        "prediction_ground_truth_indices", prediction_ground_truth_indices, "i", (b, m, n)
    )
    mask = _as_array(
        "prediction_ground_truth_indices_mask", prediction_ground_truth_indices_mask, "b", (b, m, n)
    )
    otype = _as_array("object_type", object_type, "i", (b, a))

    _check_values(pred, score, gt, valid, idx, mask, otype)
    return OpInputs(
        prediction_trajectory=pred.astype(np.float64, copy=False),
        prediction_score=score.astype(np.float64, copy=False),
        ground_truth_trajectory=gt.astype(np.float64, copy=False),
        ground_truth_is_valid=valid,
        prediction_ground_truth_indices=idx.astype(np.int64, copy=False),
        prediction_ground_truth_indices_mask=mask,
        object_type=otype.astype(np.int64, copy=False),
    )


def _check_values(
    pred: np.ndarray,
    score: np.ndarray,
    gt: np.ndarray,
    valid: np.ndarray,
    idx: np.ndarray,
    mask: np.ndarray,
    otype: np.ndarray,
) -> None:
    """ValueError naming the argument for non-finite values, unknown types or bad indices."""
    b, a = gt.shape[:2]
    n = idx.shape[-1]
    if not np.isfinite(pred).all():
        raise ValueError("prediction_trajectory: expected finite values, found NaN or inf")
    if not np.isfinite(score).all():
        raise ValueError("prediction_score: expected finite values, found NaN or inf")
    if not np.isfinite(gt).all():
        # Invalid states are read too (speed scale, box size), so they must be finite as well.
        raise ValueError("ground_truth_trajectory: expected finite values, found NaN or inf")
    if otype.size and (otype.min() < 0 or otype.max() >= NUM_OBJECT_TYPES):
        raise ValueError(
            f"object_type: expected Track.ObjectType values in [0, {NUM_OBJECT_TYPES}), "
            f"got values in [{otype.min()}, {otype.max()}]"
        )
    used = idx[mask]
    if used.size and (used.min() < 0 or used.max() >= a):
        raise ValueError(
            f"prediction_ground_truth_indices: masked-in indices must lie in [0, {a}), "
            f"got values in [{used.min()}, {used.max()}]"
        )
    rows = np.broadcast_to(np.arange(b)[:, None, None], mask.shape)[mask]
    has_valid = np.asarray(valid.any(axis=-1))
    if used.size and not has_valid[rows, used].all():
        bad = np.flatnonzero(~has_valid[rows, used])[0]
        raise ValueError(
            "prediction_ground_truth_indices: points at a ground-truth agent that is invalid at "
            f"every step (batch row {rows[bad]}, agent {used[bad]})"
        )
    if n > 1:
        keyed = np.where(mask, idx, -1 - np.arange(n))  # unique fillers for unused slots
        srt = np.sort(keyed, axis=-1)
        if (srt[..., 1:] == srt[..., :-1]).any():
            raise ValueError(
                "prediction_ground_truth_indices: an agent occurs twice in one prediction group"
            )


@dataclass(frozen=True)
class GroupMeasurements:
    """What each group of a batch contributes (G groups, S steps, Kc = min(K, max_predictions)).

    Attributes:
        object_type: (G,) int64 group type after the joint priority.
        min_ade, min_fde: (G, S) float64; meaningful where ``*_measured``.
        ade_measured, fde_measured: (G, S) bool.
        miss: (G, S) bool; meaningful where ``measured`` (GT valid at the step for all agents).
        measured: (G, S) bool.
        overlap: (G, S) bool, always measured.
        bucket: (G,) int64 mAP bucket, -1 when unclassifiable.
        scores: (G, Kc) float64 confidences of the counted joint predictions.
        is_match: (G, Kc, S) bool.
        is_first_match: (G, Kc, S) bool, the top-scored match (at most one per group and step).
        best_mode: (G, S) int64 index (among the counted modes) of the joint prediction with the
            smallest displacement at the step, the one behind ``min_fde``.
    """

    object_type: np.ndarray
    min_ade: np.ndarray
    ade_measured: np.ndarray
    min_fde: np.ndarray
    fde_measured: np.ndarray
    miss: np.ndarray
    measured: np.ndarray
    overlap: np.ndarray
    bucket: np.ndarray
    scores: np.ndarray
    is_match: np.ndarray
    is_first_match: np.ndarray
    best_mode: np.ndarray


def measure_groups(inputs: OpInputs, config: MetricsConfig) -> GroupMeasurements:
    """Vectorised per-group minADE/minFDE/miss/overlap/mAP inputs of one validated batch."""
    mask_bm = inputs.prediction_ground_truth_indices_mask
    gb, gm = np.nonzero(mask_bm.any(axis=-1))  # groups in use, scenario order
    slot = mask_bm[gb, gm]  # (G, N)
    agent = np.where(slot, inputs.prediction_ground_truth_indices[gb, gm], 0)  # (G, N)
    track_steps = config.prediction_track_steps()  # (P,)
    meas = config.measurement_steps()  # (S,)
    kc = min(inputs.prediction_score.shape[-1], config.max_predictions)

    gt = inputs.ground_truth_trajectory[gb[:, None], agent]  # (G, N, T, 7)
    gt_valid = inputs.ground_truth_is_valid[gb[:, None], agent]  # (G, N, T)
    gt_p = gt[:, :, track_steps]  # (G, N, P, 7)
    valid_p = gt_valid[:, :, track_steps] & slot[:, :, None]  # (G, N, P)
    pred = inputs.prediction_trajectory[gb, gm, :kc]  # (G, Kc, N, P, 2)
    score_all = inputs.prediction_score[gb, gm]  # (G, K)

    # Group object type [§4].
    types = inputs.object_type[gb[:, None], agent]
    prio = np.where(slot, _TYPE_PRIORITY[types], 0).max(axis=-1)
    group_type = _TYPE_BY_PRIORITY[prio]

    min_ade, ade_measured, min_fde, measured, best_mode = _displacements(
        pred, gt_p, valid_p, slot, meas
    )
    is_match = _matches(pred, gt, gt_p, slot, measured, config)
    miss = ~np.asarray(is_match.any(axis=1))

    scores = score_all[:, :kc]
    masked = np.where(is_match, scores[:, :, None], -np.inf)
    first = np.argmax(masked, axis=1)  # (G, S)
    is_first_match = (np.arange(kc)[None, :, None] == first[:, None]) & is_match

    bucket = _bucket(gt, gt_valid, slot, config)
    overlap = _overlap(inputs, config, gb, gm, slot, agent, gt_p, score_all)
    return GroupMeasurements(
        object_type=group_type,
        min_ade=min_ade,
        ade_measured=ade_measured,
        min_fde=min_fde,
        fde_measured=measured,
        miss=miss,
        measured=measured,
        overlap=overlap,
        bucket=bucket,
        scores=scores,
        is_match=is_match,
        is_first_match=is_first_match,
        best_mode=best_mode,
    )


def _bucket(
    gt: np.ndarray, gt_valid: np.ndarray, slot: np.ndarray, config: MetricsConfig
) -> np.ndarray:
    """(G,) mAP bucket of each group from the ground truth of its agents [§8]."""
    classes = classify_trajectories(
        gt[..., _X : _Y + 1],
        gt[..., _HEADING],
        gt[..., _VX : _VY + 1],
        gt_valid,
        config.current_step,
        config.trajectory_classifier,
    )
    return joint_trajectory_bucket(np.where(slot, classes, UNCLASSIFIABLE), slot)


def _displacements(
    pred: np.ndarray, gt_p: np.ndarray, valid_p: np.ndarray, slot: np.ndarray, meas: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """minADE, where it is measured, minFDE, where that is measured, and the mode behind minFDE,
    (G, S) each [§5].

    Args: pred (G, Kc, N, P, 2); gt_p (G, N, P, 7) ground truth at the prediction steps;
    valid_p (G, N, P); slot (G, N) agents of the group; meas (S,) measurement indices into P.
    """
    n_agents = slot.sum(axis=-1)  # (G,) >= 1
    diff = pred - gt_p[:, None, :, :, _X : _Y + 1]  # (G, Kc, N, P, 2)
    dist = np.hypot(diff[..., 0], diff[..., 1])
    valid_k = valid_p[:, None]  # (G, 1, N, P)
    cum_dist = np.cumsum(np.where(valid_k, dist, 0.0), axis=-1)[..., meas]  # (G, Kc, N, S)
    cum_cnt = np.cumsum(valid_p, axis=-1)[..., meas]  # (G, N, S)
    slot_s = slot[:, :, None]
    ade_agent = cum_dist / np.maximum(cum_cnt, 1)[:, None]
    ade_joint = np.where(slot_s[:, None], ade_agent, 0.0).sum(axis=2) / n_agents[:, None, None]
    ade_measured = ((cum_cnt > 0) | ~slot_s).all(axis=1)  # (G, S)
    valid_s = valid_p[..., meas]  # (G, N, S)
    measured = (valid_s | ~slot_s).all(axis=1)  # (G, S)
    fde_agent = dist[..., meas]  # (G, Kc, N, S)
    fde_joint = np.where(slot_s[:, None], fde_agent, 0.0).sum(axis=2) / n_agents[:, None, None]
    best_mode = fde_joint.argmin(axis=1)  # (G, S)
    min_fde = np.take_along_axis(fde_joint, best_mode[:, None], axis=1)[:, 0]
    return ade_joint.min(axis=1), ade_measured, min_fde, measured, best_mode


def _matches(
    pred: np.ndarray,
    gt: np.ndarray,
    gt_p: np.ndarray,
    slot: np.ndarray,
    measured: np.ndarray,
    config: MetricsConfig,
) -> np.ndarray:
    """(G, Kc, S) bool: the joint prediction is within the speed-scaled thresholds [§6].

    Errors are taken in the ground truth's frame at the measurement step; the thresholds scale
    with the current speed. gt is (G, N, T, 7), the other arguments as in :func:`_displacements`.
    """
    cur, meas = config.current_step, config.measurement_steps()
    speed = np.hypot(gt[:, :, cur, _VX], gt[:, :, cur, _VY])  # (G, N), validity not checked
    lo, hi = config.as_float32("speed_lower_bound"), config.as_float32("speed_upper_bound")
    s_lo, s_hi = config.as_float32("speed_scale_lower"), config.as_float32("speed_scale_upper")
    ramp = s_lo + (s_hi - s_lo) * (speed - lo) / max(hi - lo, np.finfo(np.float64).tiny)
    scale = np.where(speed < lo, s_lo, np.where(speed > hi, s_hi, ramp))
    heading_s = gt_p[:, :, meas, _HEADING]  # (G, N, S)
    c, s = np.cos(heading_s)[:, None], np.sin(heading_s)[:, None]
    d = (pred - gt_p[:, None, :, :, _X : _Y + 1])[:, :, :, meas]  # (G, Kc, N, S, 2)
    lon, lat = rotate_into_frame(d[..., 0], d[..., 1], c, s)
    lat_thr, lon_thr = config.thresholds_float32()
    scale_k = scale[:, None, :, None]
    agent_miss = (np.abs(lat) / scale_k > lat_thr) | (np.abs(lon) / scale_k > lon_thr)
    is_match = ~(agent_miss & slot[:, :, None][:, None]).any(axis=2)  # (G, Kc, S)
    return is_match & measured[:, None]


def _path_extent(
    xy: np.ndarray, radius: np.ndarray, ok: np.ndarray, axes: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """(X, 2) lower and upper corners of the rectangle holding every box of a path (where ok)."""
    ok = np.broadcast_to(ok, radius.shape)
    r = np.where(ok, radius, 0.0)[..., None]
    lo = np.where(ok[..., None], xy - r, np.inf).min(axis=axes)
    hi = np.where(ok[..., None], xy + r, -np.inf).max(axis=axes)
    return lo, hi


def _overlap(
    inputs: OpInputs,
    config: MetricsConfig,
    gb: np.ndarray,
    gm: np.ndarray,
    slot: np.ndarray,
    agent: np.ndarray,
    gt_p: np.ndarray,
    score_all: np.ndarray,
) -> np.ndarray:
    """(G, S) bool: the top-confidence joint prediction overlaps a GT box up to the step [§7]."""
    g_count, n = slot.shape
    track_steps = config.prediction_track_steps()
    box_xy = _top_prediction(inputs, config, gb, gm, score_all)  # (G, N, P, 2)
    box_heading = trajectory_box_headings(box_xy)  # (G, N, P)
    box_length, box_width = gt_p[..., _LENGTH], gt_p[..., _WIDTH]  # own GT size, valid or not
    box_r = bounding_radius(box_length, box_width)  # (G, N, P)

    # Candidates: agents valid at the current step, of the group's batch row, at the P steps.
    cand_b, cand_a = np.nonzero(inputs.ground_truth_is_valid[:, :, config.current_step])
    cand = inputs.ground_truth_trajectory[cand_b[:, None], cand_a[:, None], track_steps]
    cand_ok = inputs.ground_truth_is_valid[cand_b[:, None], cand_a[:, None], track_steps]
    cand_r = bounding_radius(cand[..., _LENGTH], cand[..., _WIDTH])  # (C, P)
    pair_g, pair_c = _near_pairs(
        gb,
        slot,
        box_xy,
        box_r,
        cand_b,
        cand,
        cand_ok,
        cand_r,
        inputs.ground_truth_is_valid.shape[0],
    )
    hit = np.zeros((g_count, n, track_steps.size), dtype=bool)
    # Skip unused slots, the agent itself, and candidates invalid at the step.
    live = slot[pair_g] & (agent[pair_g] != cand_a[pair_c][:, None])
    live = live[:, :, None] & cand_ok[pair_c][:, None, :]
    dx = cand[pair_c, None, :, _X] - box_xy[pair_g, :, :, 0]
    dy = cand[pair_c, None, :, _Y] - box_xy[pair_g, :, :, 1]
    reach = box_r[pair_g] + cand_r[pair_c, None]
    live &= dx * dx + dy * dy < reach * reach
    qi, ni, pi = np.nonzero(live)
    if qi.size:
        gi, ci = pair_g[qi], pair_c[qi]
        over = boxes_overlap(
            box_xy[gi, ni, pi],
            box_heading[gi, ni, pi],
            box_length[gi, ni, pi],
            box_width[gi, ni, pi],
            cand[ci, pi, _X : _Y + 1],
            cand[ci, pi, _HEADING],
            cand[ci, pi, _LENGTH],
            cand[ci, pi, _WIDTH],
        )
        hit[gi[over], ni[over], pi[over]] = True
    cumulative = np.logical_or.accumulate(hit.any(axis=1), axis=-1)  # (G, P)
    return cumulative[:, config.measurement_steps()]


def _top_prediction(
    inputs: OpInputs, config: MetricsConfig, gb: np.ndarray, gm: np.ndarray, score_all: np.ndarray
) -> np.ndarray:
    """(G, N, P, 2) the joint prediction of highest normalised confidence among the counted."""
    k_all = score_all.shape[-1]
    total = score_all.sum(axis=-1, keepdims=True)
    safe_total = np.where(total == 0, 1.0, total)
    normalized = np.where(total == 0, 1.0 / k_all, score_all / safe_total)
    chosen = np.argmax(normalized[:, : min(k_all, config.max_predictions)], axis=-1)  # (G,)
    return inputs.prediction_trajectory[gb, gm, chosen]


def _near_pairs(
    gb: np.ndarray,
    slot: np.ndarray,
    box_xy: np.ndarray,
    box_r: np.ndarray,
    cand_b: np.ndarray,
    cand: np.ndarray,
    cand_ok: np.ndarray,
    cand_r: np.ndarray,
    b_count: int,
) -> tuple[np.ndarray, np.ndarray]:
    """(group, candidate) index pairs Q of one batch row whose whole paths' bounding
    rectangles meet: the cheap pair-level prefilter before the per-step tests."""
    g_count = slot.shape[0]
    per_row = np.bincount(cand_b, minlength=b_count)
    row_start = np.cumsum(per_row) - per_row
    pairs_per_group = per_row[gb]
    q = int(pairs_per_group.sum())
    if not q:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    pair_g = np.repeat(np.arange(g_count), pairs_per_group)
    within = np.arange(q) - np.repeat(np.cumsum(pairs_per_group) - pairs_per_group, pairs_per_group)
    pair_c = row_start[gb[pair_g]] + within  # (Q,) index into the candidates
    box_lo, box_hi = _path_extent(box_xy, box_r, slot[:, :, None], axes=(1, 2))
    cand_lo, cand_hi = _path_extent(cand[..., _X : _Y + 1], cand_r, cand_ok, axes=(1,))
    near = (box_lo[pair_g] < cand_hi[pair_c]).all(-1) & (cand_lo[pair_c] < box_hi[pair_g]).all(-1)
    return pair_g[near], pair_c[near]
