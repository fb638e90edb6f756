"""The paper's ensemble: weighted k-means over the modes of several models.

For each target, the modes of all models (M = sum of the models' K) are clustered into C groups
by k-means where each mode weighs its probability (divided by the number of models, so that
the weights of one target sum to 1). The output modes are the weighted mean trajectories of
the clusters (the centroids) and their scores the summed weights of their members.

Legend: N targets, M input modes (all models), C clusters (output modes), T steps, D = 2 * T.

Everything is batched over targets: one Lloyd iteration is a few batched matrix products over
(N, M, D) arrays, so an ensemble of a whole validation split takes a fraction of a second.
Initialisation is deterministic (greedy weighted k-means++: the heaviest mode first, then
repeatedly the mode that maximises weight x squared distance to the nearest chosen centre), so
the same inputs always give the same output without a random seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from golfer.constants import MAX_TRAJECTORIES
from golfer.errors import DataError
from golfer.predictions import Predictions


@dataclass(frozen=True)
class EnsembleResult:
    """Cluster centroids and weights of each target.

    Attributes:
        trajectories_xy: (N, C, T, 2) float64 weighted mean trajectory of each cluster.
        scores: (N, C) float64 summed member weights, normalised to sum 1 per target.
        assignment: (N, M) int64 cluster of each input mode.
        iterations: Lloyd iterations run before every target's assignment stopped changing.
    """

    trajectories_xy: np.ndarray
    scores: np.ndarray
    assignment: np.ndarray
    iterations: int


def _normalised_rows(w: np.ndarray) -> np.ndarray:
    """(N, M) weights scaled to sum 1 per row; a row of zeros becomes uniform."""
    total = w.sum(axis=1, keepdims=True)
    return np.where(total > 0, w / np.where(total > 0, total, 1.0), 1.0 / w.shape[1])


def _squared_distances(x: np.ndarray, x2: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """(N, M, C) squared Euclidean distances of modes x (N, M, D) to centres (N, C, D).

    ``x2`` is (N, M) ``|x|^2``, computed once per clustering.
    """
    c2 = np.einsum("ncd,ncd->nc", centres, centres)[:, None, :]
    d = x2[:, :, None] + c2 - 2.0 * np.matmul(x, centres.transpose(0, 2, 1))
    return np.maximum(d, 0.0)


def _greedy_init(x: np.ndarray, w: np.ndarray, num_clusters: int) -> np.ndarray:
    """(N, C) indices of the initial centres among the modes (deterministic k-means++)."""
    n, m, _ = x.shape
    rows = np.arange(n)
    chosen = np.empty((n, num_clusters), np.int64)
    chosen[:, 0] = np.argmax(w, axis=1)
    nearest = np.full((n, m), np.inf)
    for c in range(1, num_clusters):
        d = ((x - x[rows, chosen[:, c - 1]][:, None, :]) ** 2).sum(axis=2)
        nearest = np.minimum(nearest, d)
        # Modes already chosen have distance 0; the small weight term keeps the choice defined
        # (heaviest remaining mode) when every remaining mode duplicates a chosen one.
        gain = w * nearest + 1e-12 * w
        gain[rows[:, None], chosen[:, :c]] = -1.0
        chosen[:, c] = np.argmax(gain, axis=1)
    return chosen


def weighted_kmeans(
    trajectories_xy: np.ndarray,
    weights: np.ndarray,
    num_clusters: int = MAX_TRAJECTORIES,
    *,
    max_iterations: int = 50,
    chunk_size: int = 512,
) -> EnsembleResult:
    """Weighted k-means of the modes of each target, batched over targets.

    Args:
        trajectories_xy: (N, M, T, 2) modes of each target (any frame; world frame is fine:
            positions are centred per target before the arithmetic, so large coordinates do not
            lose precision).
        weights: (N, M) non-negative mode weights (e.g. probabilities).
        num_clusters: C; at most M.
        max_iterations: Lloyd iterations at most; stops earlier once no assignment changes.
        chunk_size: targets clustered together in one set of batched array operations.

    Returns:
        The :class:`EnsembleResult`. A cluster that loses all members keeps its previous centre
        and gets weight 0 (it can only happen with duplicated modes).
    """
    traj = np.asarray(trajectories_xy, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if traj.ndim != 4 or traj.shape[-1] != 2:
        raise DataError(f"ensemble: trajectories must be (N, M, T, 2), got {traj.shape}")
    n, m, t, _ = traj.shape
    if w.shape != (n, m):
        raise DataError(f"ensemble: weights must be {(n, m)}, got {w.shape}")
    if not 1 <= num_clusters <= m:
        raise DataError(f"ensemble: num_clusters must be in [1, {m}], got {num_clusters}")
    if chunk_size < 1:
        raise DataError(f"ensemble: chunk_size must be >= 1, got {chunk_size}")
    if max_iterations < 1:
        raise DataError(f"ensemble: max_iterations must be >= 1, got {max_iterations}")
    if not (np.isfinite(traj).all() and np.isfinite(w).all()) or (w < 0).any():
        raise DataError("ensemble: trajectories and weights must be finite, weights >= 0")
    if n == 0:
        return EnsembleResult(
            np.zeros((0, num_clusters, t, 2)),
            np.zeros((0, num_clusters)),
            np.zeros((0, m), np.int64),
            0,
        )
    # Targets whose weights are all zero are clustered with equal weights instead.
    w = _normalised_rows(w)
    # Chunks of targets keep the (chunk, M, D) working set in cache; the loop is over chunks,
    # each fully vectorised.
    parts = [
        _kmeans_chunk(traj[a : a + chunk_size], w[a : a + chunk_size], num_clusters, max_iterations)
        for a in range(0, n, chunk_size)
    ]
    return EnsembleResult(
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] for p in parts]),
        np.concatenate([p[2] for p in parts]),
        max(p[3] for p in parts),
    )


def _kmeans_chunk(
    traj: np.ndarray, w: np.ndarray, num_clusters: int, max_iterations: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Lloyd's algorithm on (N, M, T, 2) modes with normalised (N, M) weights."""
    n, m, t, _ = traj.shape
    offset = traj.mean(axis=1, keepdims=True)
    x = (traj - offset).reshape(n, m, t * 2)
    rows = np.arange(n)
    x2 = np.einsum("nmd,nmd->nm", x, x)
    centres = x[rows[:, None], _greedy_init(x, w, num_clusters)]
    assignment = np.full((n, m), -1, np.int64)
    cluster_w = np.zeros((n, num_clusters))
    iterations = 0
    for step in range(1, max_iterations + 1):
        iterations = step
        new_assignment = np.argmin(_squared_distances(x, x2, centres), axis=2)
        if np.array_equal(new_assignment, assignment):
            break
        assignment = new_assignment
        one_hot = (assignment[:, :, None] == np.arange(num_clusters)).astype(np.float64)
        member_w = one_hot * w[:, :, None]  # (N, M, C)
        cluster_w = member_w.sum(axis=1)  # (N, C)
        sums = np.matmul(member_w.transpose(0, 2, 1), x)  # (N, C, D)
        has = cluster_w > 0
        centres = np.where(
            has[:, :, None], sums / np.where(has, cluster_w, 1.0)[:, :, None], centres
        )
    # cluster_w always belongs to the final assignment (a converged step changes nothing).
    scores = cluster_w / cluster_w.sum(axis=1, keepdims=True)
    out = centres.reshape(n, num_clusters, t, 2) + offset
    return out, scores, assignment, iterations


def align_predictions(parts: Sequence[Predictions]) -> list[Predictions]:
    """The ``parts`` reordered so that target i is the same (scenario, track) in each.

    Raises:
        DataError: the parts do not predict the same set of targets (names a few differences).
    """
    if not parts:
        raise DataError("ensemble: no predictions given")
    aligned = []
    keys0: tuple[np.ndarray, np.ndarray] | None = None
    for i, p in enumerate(parts):
        order = np.lexsort((p.track_ids, p.scenario_ids))
        sid, tid = p.scenario_ids[order], p.track_ids[order]
        if keys0 is None:
            keys0 = (sid, tid)
        elif not (np.array_equal(sid, keys0[0]) and np.array_equal(tid, keys0[1])):
            a = set(zip(keys0[0].tolist(), keys0[1].tolist()))
            b = set(zip(sid.tolist(), tid.tolist()))
            diff = sorted(a ^ b)[:5]
            raise DataError(
                f"ensemble: predictions 0 and {i} cover different targets "
                f"({len(a ^ b)} differ, e.g. {diff})"
            )
        aligned.append(p.select(order))
    return aligned


def ensemble_predictions(
    parts: Sequence[Predictions],
    num_clusters: int = MAX_TRAJECTORIES,
    *,
    max_iterations: int = 50,
) -> Predictions:
    """The paper's ensemble of several models' predictions of the same targets.

    Each model's scores are normalised per target and divided by the number of models; all
    modes of all models are clustered per target with :func:`weighted_kmeans`. Targets come out
    sorted by (scenario id, track id), modes by score (highest first).
    With a single part and ``num_clusters`` equal to its K the result holds the same modes
    (reordered) and scores.
    """
    aligned = align_predictions(parts)
    if not all(np.array_equal(p.object_types, aligned[0].object_types) for p in aligned):
        raise DataError("ensemble: predictions disagree on object types of the same targets")
    traj = np.concatenate([p.trajectories_xy for p in aligned], axis=1)
    w = np.concatenate(
        [_normalised_rows(p.scores.astype(np.float64)) for p in aligned], axis=1
    ) / len(aligned)
    num_clusters = min(num_clusters, traj.shape[1])
    result = weighted_kmeans(traj, w, num_clusters, max_iterations=max_iterations)
    ref = aligned[0]
    return Predictions(
        scenario_ids=ref.scenario_ids,
        track_ids=ref.track_ids,
        object_types=ref.object_types,
        trajectories_xy=result.trajectories_xy.astype(np.float32),
        scores=result.scores.astype(np.float32),
    ).sorted_by_score()


def pooled_top_k(parts: Sequence[Predictions], k: int = MAX_TRAJECTORIES) -> Predictions:
    """The naive ensemble: all models' modes pooled per target, the ``k`` highest scores kept.

    Scores are normalised per target and model and divided by the number of models, as in
    :func:`ensemble_predictions`, so that no model dominates by the scale of its scores; the
    kept scores are not renormalised. Targets come out sorted by (scenario id, track id).
    The baseline against which the weighted k-means is measured (docs/ablations.md).
    """
    aligned = align_predictions(parts)
    ref = aligned[0]
    scores = np.concatenate(
        [_normalised_rows(p.scores.astype(np.float64)) for p in aligned], axis=1
    ) / len(aligned)
    return Predictions(
        scenario_ids=ref.scenario_ids,
        track_ids=ref.track_ids,
        object_types=ref.object_types,
        trajectories_xy=np.concatenate([p.trajectories_xy for p in aligned], axis=1),
        scores=scores.astype(np.float32),
    ).sorted_by_score(k)
