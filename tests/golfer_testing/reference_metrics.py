"""A slow, straightforward re-implementation of the metrics: one Python iteration per group.

It follows ``docs/womd-motion-metrics.md`` step by step with independent code (box overlap by
projecting corners, AP by the official backward scan over sorted Python lists), and serves as the
cross-check of the vectorised implementation in the tests and as the baseline of
``bench/metrics_speed.py``. Not for production use.
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any

import numpy as np

from golfer.metrics.config import CHALLENGE_CONFIG, REPORTED_OBJECT_TYPES, MetricsConfig
from golfer.metrics.measurements import OpInputs, validate_op_inputs
from golfer.metrics.result import MotionMetricsResult

_TYPE_PRIORITY = {0: 0, 4: 1, 1: 2, 2: 3, 3: 4}
_CLASS_PRIORITY = {0: 0, 1: 1, 3: 2, 2: 3, 7: 4, 5: 5, 4: 6, 6: 7}


def _corners(cx: float, cy: float, h: float, length: float, width: float) -> np.ndarray:
    c, s = math.cos(h), math.sin(h)
    hl, hw = length / 2.0, width / 2.0
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    return np.array([cx, cy]) + local @ np.array([[c, s], [-s, c]])


def _corners_many(
    cx: np.ndarray, cy: np.ndarray, h: np.ndarray, length: np.ndarray, width: np.ndarray
) -> np.ndarray:
    """(C, 4, 2) corners of C boxes."""
    signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    along = (
        np.stack([np.cos(h), np.sin(h)], -1)[:, None]
        * (signs[:, 0] * length[:, None] / 2)[..., None]
    )
    across = (
        np.stack([-np.sin(h), np.cos(h)], -1)[:, None]
        * (signs[:, 1] * width[:, None] / 2)[..., None]
    )
    return np.stack([cx, cy], -1)[:, None] + along + across


def _overlaps(box: np.ndarray, others: np.ndarray) -> np.ndarray:
    """box (4, 2) corners vs others (C, 4, 2) corners: positive-area intersection (SAT)."""
    if others.shape[0] == 0:
        return np.zeros(0, bool)
    result = np.ones(others.shape[0], bool)
    axes = []
    for poly in (box[None], others):
        edge = poly[:, 1] - poly[:, 0]
        axes.append(np.broadcast_to(edge, (others.shape[0], 2)))
        edge2 = poly[:, 2] - poly[:, 1]
        axes.append(np.broadcast_to(edge2, (others.shape[0], 2)))
    for axis in axes:
        pa = np.einsum("cd,kd->ck", axis, box)  # (C, 4)
        pb = np.einsum("cd,ckd->ck", axis, others)
        result &= np.minimum(pa.max(1), pb.max(1)) - np.maximum(pa.min(1), pb.min(1)) > 0
    e1, e3 = box[1] - box[0], box[3] - box[0]
    area_a = abs(e1[0] * e3[1] - e1[1] * e3[0])
    ea = others[:, 1] - others[:, 0]
    eb = others[:, 3] - others[:, 0]
    area_b = np.abs(ea[:, 0] * eb[:, 1] - ea[:, 1] * eb[:, 0])
    return result & (area_a > 0) & (area_b > 0)


def _classify(gt: np.ndarray, valid: np.ndarray, cur: int, version: str) -> int:
    if not valid[cur]:
        return -1
    future = np.flatnonzero(valid[cur + 1 :])
    if future.size == 0:
        return -1
    end = cur + 1 + int(future[-1])
    x0, y0, h0 = float(gt[cur, 0]), float(gt[cur, 1]), float(gt[cur, 4])
    dx0, dy0 = float(gt[end, 0]) - x0, float(gt[end, 1]) - y0
    disp = math.hypot(dx0, dy0)
    diff = float(np.float32(gt[end, 4]) - np.float32(gt[cur, 4]))
    dx = dx0 * math.cos(h0) + dy0 * math.sin(h0)
    dy = -dx0 * math.sin(h0) + dy0 * math.cos(h0)
    speed = max(math.hypot(gt[cur, 5], gt[cur, 6]), math.hypot(gt[end, 5], gt[end, 6]))
    if version == "2024":
        diff = (diff + math.pi) % (2 * math.pi) - math.pi
        if speed < 2.0 and disp < 3.0:
            return 0
        if abs(diff) < math.pi / 6:
            return 1 if abs(dy) < 2.5 else (3 if dy < 0 else 2)
        if dy < 0:
            return 6 if dx < 0 else 7
        return 4 if dx < 0 else 5
    if speed < 2.0 and disp < 5.0:
        return 0
    if abs(diff) < math.pi / 6:
        return 1 if abs(dy) < 5.0 else (3 if dy < 0 else 2)
    if diff < -math.pi / 6 and dy < 0:
        return 6 if dx < -5.0 else 7
    return 4 if dx < -5.0 else 5


def _ap(samples: list[tuple[float, bool]], num_positives: int) -> float:
    ordered = sorted(samples, key=lambda x: (-x[0], x[1]))
    tp = 0
    precision, recall = [], []
    for i, (_, is_tp) in enumerate(ordered):
        tp += is_tp
        precision.append(float(np.float32(tp / (i + 1))))
        recall.append(float(np.float32(tp / num_positives)))
    if not ordered:
        return 0.0
    # The official backward scan: add area each time a strictly higher precision appears.
    area, best_p, best_r = 0.0, precision[-1], recall[-1]
    for p, r in zip(reversed(precision[:-1]), reversed(recall[:-1])):
        if p > best_p:
            area += (best_r - r) * best_p
            best_p, best_r = p, r
    return area + best_r * best_p


def _overlap_per_step(
    x: OpInputs,
    b: int,
    m: int,
    slots: np.ndarray,
    agents: np.ndarray,
    candidates: np.ndarray,
    config: MetricsConfig,
) -> list[bool]:
    """Per prediction step: does the top-confidence joint prediction overlap a GT box there."""
    scores_all = x.prediction_score[b, m]
    kmax = config.max_predictions
    total = float(scores_all.sum())
    conf = [1.0 / scores_all.size if total == 0 else float(v) / total for v in scores_all]
    first = conf[:kmax] + [0.0] * max(0, kmax - len(conf))
    kbest = int(np.argmax(first))
    gt_all = x.ground_truth_trajectory[b]
    valid_all = x.ground_truth_is_valid[b]
    tsteps = config.prediction_track_steps().tolist()
    hits = [False] * len(tsteps)
    for i, a in enumerate(agents):
        traj = x.prediction_trajectory[b, m, kbest, slots[i]]
        npts = traj.shape[0]
        for p, t in enumerate(tsteps):
            if p == 0:
                hd = math.atan2(traj[1, 1] - traj[0, 1], traj[1, 0] - traj[0, 0])
            elif p == npts - 1:
                hd = math.atan2(traj[p, 1] - traj[p - 1, 1], traj[p, 0] - traj[p - 1, 0])
            else:
                h1 = math.atan2(traj[p + 1, 1] - traj[p, 1], traj[p + 1, 0] - traj[p, 0])
                h0 = math.atan2(traj[p, 1] - traj[p - 1, 1], traj[p, 0] - traj[p - 1, 0])
                hd = math.atan2(math.sin(h1) + math.sin(h0), math.cos(h1) + math.cos(h0))
            own = gt_all[a, t]
            box = _corners(traj[p, 0], traj[p, 1], hd, abs(own[2]), abs(own[3]))
            cands = candidates[(candidates != a) & valid_all[candidates, t]]
            if cands.size == 0:
                continue
            g = gt_all[cands, t]
            others = _corners_many(g[:, 0], g[:, 1], g[:, 4], np.abs(g[:, 2]), np.abs(g[:, 3]))
            if _overlaps(box, others).any():
                hits[p] = True
    return hits


def _mean_or_none(values: list[float | None]) -> float | None:
    defined = [v for v in values if v is not None]
    return sum(defined) / len(defined) if len(defined) == len(values) else None


def reference_motion_metrics(
    prediction_trajectory: Any,
    prediction_score: Any,
    ground_truth_trajectory: Any,
    ground_truth_is_valid: Any,
    prediction_ground_truth_indices: Any,
    prediction_ground_truth_indices_mask: Any,
    object_type: Any,
    config: MetricsConfig = CHALLENGE_CONFIG,
) -> MotionMetricsResult:
    """Same contract as :func:`golfer.metrics.motion_metrics`, one group at a time."""
    x = validate_op_inputs(
        prediction_trajectory,
        prediction_score,
        ground_truth_trajectory,
        ground_truth_is_valid,
        prediction_ground_truth_indices,
        prediction_ground_truth_indices_mask,
        object_type,
        config,
    )
    cur = config.current_step
    tsteps = config.prediction_track_steps().tolist()
    steps = config.step_configurations
    f32 = config.as_float32
    lo, hi = f32("speed_lower_bound"), f32("speed_upper_bound")
    s_lo, s_hi = f32("speed_scale_lower"), f32("speed_scale_upper")
    kmax = config.max_predictions
    groups: dict[int, int] = defaultdict(int)
    sums: dict[tuple[str, int, int], list[float]] = defaultdict(list)
    samples: dict[tuple[str, int, int, int], list[tuple[float, bool]]] = defaultdict(list)
    positives: dict[tuple[str, int, int, int], int] = defaultdict(int)
    b_count, m_count = x.prediction_ground_truth_indices_mask.shape[:2]
    for b in range(b_count):
        gt_all = x.ground_truth_trajectory[b]
        valid_all = x.ground_truth_is_valid[b]
        candidates = np.flatnonzero(valid_all[:, cur])
        for m in range(m_count):
            slots = np.flatnonzero(x.prediction_ground_truth_indices_mask[b, m])
            if slots.size == 0:
                continue
            agents = x.prediction_ground_truth_indices[b, m, slots]
            otype = 0
            for a in agents:
                t = int(x.object_type[b, a])
                if _TYPE_PRIORITY[t] > _TYPE_PRIORITY[otype]:
                    otype = t
            groups[otype] += 1
            scores_all = x.prediction_score[b, m]
            k_n = min(scores_all.size, kmax)
            pred = x.prediction_trajectory[b, m, :k_n][:, slots]  # (Kc, n, P, 2)
            gt = gt_all[agents]
            valid = valid_all[agents]
            best_class, best_prio = -1, -1
            for i in range(agents.size):
                c = _classify(gt[i], valid[i], cur, config.trajectory_classifier)
                if c >= 0 and _CLASS_PRIORITY[c] > best_prio:
                    best_class, best_prio = c, _CLASS_PRIORITY[c]
            bucket = 7 if best_class == 6 else best_class
            hits = _overlap_per_step(x, b, m, slots, agents, candidates, config)
            for si, step in enumerate(steps):
                s = step.measurement_step
                lat_t = float(np.float32(step.lateral_miss_threshold))
                lon_t = float(np.float32(step.longitudinal_miss_threshold))
                ades: list[float | None] = []
                fdes: list[float | None] = []
                matches: list[bool | None] = []
                for k in range(k_n):
                    agent_ade: list[float | None] = []
                    agent_fde: list[float | None] = []
                    match: bool | None = True
                    for i in range(agents.size):
                        d = [
                            math.dist(pred[k, i, p], gt[i, tsteps[p], :2])
                            for p in range(s + 1)
                            if valid[i, tsteps[p]]
                        ]
                        agent_ade.append(sum(d) / len(d) if d else None)
                        ts = tsteps[s]
                        if not valid[i, ts]:
                            agent_fde.append(None)
                            match = None
                            continue
                        dx, dy = pred[k, i, s] - gt[i, ts, :2]
                        agent_fde.append(math.hypot(dx, dy))
                        h = gt[i, ts, 4]
                        lon = dx * math.cos(h) + dy * math.sin(h)
                        lat = -dx * math.sin(h) + dy * math.cos(h)
                        v = math.hypot(gt[i, cur, 5], gt[i, cur, 6])
                        scale = (
                            s_lo
                            if v < lo
                            else s_hi
                            if v > hi
                            else s_lo + (s_hi - s_lo) * (v - lo) / (hi - lo)
                        )
                        if match is not None and (
                            abs(lat) / scale > lat_t or abs(lon) / scale > lon_t
                        ):
                            match = False
                    ades.append(_mean_or_none(agent_ade))
                    fdes.append(_mean_or_none(agent_fde))
                    matches.append(match)
                if any(v is not None for v in ades):
                    sums[("ade", otype, si)].append(min(v for v in ades if v is not None))
                if any(v is not None for v in fdes):
                    sums[("fde", otype, si)].append(min(v for v in fdes if v is not None))
                if any(mt is not None for mt in matches):
                    sums[("miss", otype, si)].append(0.0 if any(matches) else 1.0)
                    if bucket >= 0:
                        order = sorted(range(k_n), key=lambda k: -scores_all[k])
                        found = False
                        for k in order:
                            hit = bool(matches[k])
                            if hit and not found:
                                found = True
                                samples[("map", otype, si, bucket)].append((scores_all[k], True))
                                samples[("soft", otype, si, bucket)].append((scores_all[k], True))
                            elif hit:
                                samples[("map", otype, si, bucket)].append((scores_all[k], False))
                            else:
                                samples[("map", otype, si, bucket)].append((scores_all[k], False))
                                samples[("soft", otype, si, bucket)].append((scores_all[k], False))
                        positives[("map", otype, si, bucket)] += 1
                        positives[("soft", otype, si, bucket)] += 1
                overlap = any(hits[: s + 1])
                sums[("overlap", otype, si)].append(1.0 if overlap else 0.0)

    out: dict[str, list[float]] = defaultdict(list)
    for t in (int(v) for v in REPORTED_OBJECT_TYPES):
        for si in range(len(steps)):
            if groups[t] == 0:
                for name in ("ade", "fde", "miss", "overlap", "map", "soft"):
                    out[name].append(-1.0)
                continue
            for name in ("ade", "fde", "miss", "overlap"):
                vals = sums[(name, t, si)]
                out[name].append(sum(vals) / len(vals) if vals else 0.0)
            for kind in ("map", "soft"):
                aps = [
                    _ap(samples[(kind, t, si, u)], positives[(kind, t, si, u)])
                    for u in range(8)
                    if samples[(kind, t, si, u)]
                ]
                out[kind].append(sum(aps) / len(aps) if aps else 0.0)

    def arr(name: str) -> np.ndarray:
        return np.array(out[name], np.float32)

    return MotionMetricsResult(
        min_ade=arr("ade"),
        min_fde=arr("fde"),
        miss_rate=arr("miss"),
        overlap_rate=arr("overlap"),
        mean_average_precision=arr("map"),
        soft_mean_average_precision=arr("soft"),
        breakdown_names=config.breakdown_names(),
        type_names=config.type_names(),
        time_names=config.time_names(),
    )
