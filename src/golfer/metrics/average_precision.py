"""Average precision of pooled (confidence, true-positive) samples, as the official mAP computes it.

Samples are sorted by confidence, highest first, with false positives before true positives on
equal confidence (the official pessimistic tie break). Because ties are broken by the flag, any two
samples that compare equal are identical, so the result does not depend on the order in which
samples were collected: the basis of the batch-independent accumulator.
"""

from __future__ import annotations

import numpy as np


def average_precision(scores: np.ndarray, is_tp: np.ndarray, num_positives: int) -> float:
    """All-point interpolated AP (area under the precision envelope) of one bucket.

    Args:
        scores: (S,) confidences.
        is_tp: (S,) bool.
        num_positives: ground-truth count of the bucket (``num_trajectories``).

    Returns:
        AP in [0, 1]; 0.0 when there are no samples or no true positives.
    """
    if scores.size == 0 or num_positives <= 0:
        return 0.0
    order = np.lexsort((is_tp, -np.asarray(scores, np.float64)))
    tp = np.asarray(is_tp, bool)[order]
    cum_tp = np.cumsum(tp, dtype=np.int64)
    rank = np.arange(1, tp.size + 1, dtype=np.int64)
    # precision and recall are float32 in the official code, the area sum is double.
    precision = (cum_tp / rank).astype(np.float32).astype(np.float64)
    recall = (cum_tp / num_positives).astype(np.float32).astype(np.float64)
    envelope = np.maximum.accumulate(precision[::-1])[::-1]
    recall_steps = np.diff(recall, prepend=0.0)
    return float(np.sum(recall_steps * envelope))


def bucketed_average_precision(
    keys: np.ndarray, scores: np.ndarray, is_tp: np.ndarray, num_positives: np.ndarray
) -> np.ndarray:
    """AP of every bucket at once.

    Args:
        keys: (S,) int64 bucket index of each sample, in ``[0, len(num_positives))``.
        scores: (S,) confidences.
        is_tp: (S,) bool.
        num_positives: (U,) int64 ground-truth count per bucket.

    Returns:
        (U,) float64 AP per bucket; NaN for buckets without samples (they are not averaged).
    """
    u = num_positives.shape[0]
    ap = np.full(u, np.nan)
    if keys.size == 0:
        return ap
    order = np.lexsort((is_tp, -np.asarray(scores, np.float64), keys))
    k = keys[order]
    tp = np.asarray(is_tp, bool)[order]
    starts = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    counts = np.diff(np.r_[starts, k.size])
    bucket = k[starts]
    # Per-bucket cumulative TP count and rank via a global cumsum minus each bucket's offset.
    cum = np.cumsum(tp, dtype=np.int64)
    offset = np.repeat(cum[starts] - tp[starts], counts)
    cum_tp = cum - offset
    rank = np.arange(k.size, dtype=np.int64) - np.repeat(starts, counts) + 1
    n_pos = np.maximum(num_positives[k], 1)
    precision = (cum_tp / rank).astype(np.float32).astype(np.float64)
    recall = (cum_tp / n_pos).astype(np.float32).astype(np.float64)
    # Precision envelope per bucket: running max from the end, restarted at bucket borders.
    # Lifting each bucket by 2 per later bucket keeps every later bucket below it, so one global
    # pass gives per-bucket maxima (exact: float32 precisions plus small integers fit a float64).
    lift = 2.0 * np.repeat(np.arange(starts.size - 1, -1, -1), counts).astype(np.float64)
    envelope = np.maximum.accumulate((precision + lift)[::-1])[::-1] - lift
    prev_recall = np.r_[0.0, recall[:-1]]
    prev_recall[starts] = 0.0
    area = (recall - prev_recall) * envelope
    sums = np.add.reduceat(area, starts)
    ap[bucket] = np.where(num_positives[bucket] > 0, sums, 0.0)
    return ap
