"""The weighted k-means ensemble on hand-made modes."""

from __future__ import annotations

import numpy as np
import pytest

from golfer.errors import DataError
from golfer.predict.ensemble import (
    align_predictions,
    ensemble_predictions,
    pooled_top_k,
    weighted_kmeans,
)
from golfer.predictions import Predictions


def straight(end_x: float, end_y: float, steps: int = 80) -> np.ndarray:
    """(T, 2) a straight line from the origin to (end_x, end_y)."""
    s = np.linspace(1.0 / steps, 1.0, steps)[:, None]
    return s * np.array([end_x, end_y])


def test_two_obvious_clusters_weighted_means() -> None:
    # Modes 0-2 end near (10, 0), modes 3-4 near (0, 10).
    modes = np.stack(
        [straight(10, 0), straight(10, 1), straight(10, -2), straight(0, 10), straight(1, 10)]
    )
    w = np.array([0.1, 0.3, 0.2, 0.3, 0.1])
    result = weighted_kmeans(modes[None], w[None], num_clusters=2)
    a = result.assignment[0]
    assert len(set(a[:3].tolist())) == 1 and len(set(a[3:].tolist())) == 1 and a[0] != a[3]
    c_first = (0.1 * modes[0] + 0.3 * modes[1] + 0.2 * modes[2]) / 0.6
    c_second = (0.3 * modes[3] + 0.1 * modes[4]) / 0.4
    i, j = a[0], a[3]
    np.testing.assert_allclose(result.trajectories_xy[0, i], c_first, atol=1e-9)
    np.testing.assert_allclose(result.trajectories_xy[0, j], c_second, atol=1e-9)
    np.testing.assert_allclose(result.scores[0, [i, j]], [0.6, 0.4])
    # The heaviest mode (index 1 or 3, tie -> first) seeds the first cluster.
    assert i == 0


def test_batched_equals_one_by_one_and_world_offsets() -> None:
    rng = np.random.default_rng(0)
    modes = rng.normal(size=(7, 12, 80, 2)).cumsum(axis=2)
    w = rng.random((7, 12))
    batched = weighted_kmeans(modes + 5000.0, w, 4)
    chunked = weighted_kmeans(modes + 5000.0, w, 4, chunk_size=3)
    np.testing.assert_array_equal(chunked.assignment, batched.assignment)
    np.testing.assert_allclose(chunked.trajectories_xy, batched.trajectories_xy)
    for n in range(7):
        one = weighted_kmeans(modes[n : n + 1], w[n : n + 1], 4)
        np.testing.assert_array_equal(one.assignment[0], batched.assignment[n])
        np.testing.assert_allclose(
            one.trajectories_xy[0] + 5000.0, batched.trajectories_xy[n], atol=1e-8
        )
        np.testing.assert_allclose(one.scores[0], batched.scores[n], atol=1e-12)
    np.testing.assert_allclose(batched.scores.sum(axis=1), 1.0)


def test_local_optimum_is_a_fixed_point() -> None:
    # After convergence every mode sits in the cluster of its nearest centroid.
    rng = np.random.default_rng(1)
    modes = rng.normal(size=(20, 30, 80, 2)).cumsum(axis=2)
    w = rng.random((20, 30))
    r = weighted_kmeans(modes, w, 6)
    x = modes.reshape(20, 30, -1)
    c = r.trajectories_xy.reshape(20, 6, -1)
    d = ((x[:, :, None] - c[:, None]) ** 2).sum(-1)
    np.testing.assert_array_equal(np.argmin(d, axis=2), r.assignment)
    assert r.iterations < 50


def test_duplicates_and_zero_weights() -> None:
    modes = np.repeat(straight(5, 5)[None, None], 6, axis=1)  # (1, 6, 80, 2) identical
    r = weighted_kmeans(modes, np.zeros((1, 6)), 3)
    np.testing.assert_allclose(r.scores.sum(), 1.0)
    np.testing.assert_allclose(r.trajectories_xy[0, np.argmax(r.scores[0])], straight(5, 5))
    with pytest.raises(DataError, match="num_clusters"):
        weighted_kmeans(modes, np.ones((1, 6)), 7)
    with pytest.raises(DataError, match="finite"):
        weighted_kmeans(modes * np.nan, np.ones((1, 6)), 2)
    with pytest.raises(DataError, match="max_iterations"):
        weighted_kmeans(modes, np.ones((1, 6)), 2, max_iterations=0)


def make_predictions(order: list[int], shift: float, k: int = 6) -> Predictions:
    ids = np.array(order, np.int64)
    modes = np.stack([straight(10 + shift, j) for j in range(k)])  # (K, 80, 2)
    traj = np.broadcast_to(modes, (len(ids), k, 80, 2)) + ids[:, None, None, None]
    return Predictions(
        scenario_ids=np.array(["s"] * len(ids)),
        track_ids=ids,
        object_types=np.ones(len(ids), np.int8),
        trajectories_xy=traj.astype(np.float32),
        scores=np.full((len(ids), k), 1.0 / k, np.float32),
    )


def test_ensemble_of_two_models_aligns_targets() -> None:
    a = make_predictions([1, 2, 3], shift=0.0)
    b = make_predictions([3, 1, 2], shift=0.5)
    out = ensemble_predictions([a, b], num_clusters=6)
    assert out.track_ids.tolist() == [1, 2, 3]
    assert out.num_modes == 6
    np.testing.assert_allclose(out.scores.sum(axis=1), 1.0, rtol=1e-6)
    # Mode j of model a and mode j of model b are 0.5 m apart at the end; lateral spacing 1 m:
    # the clusters pair them, each centroid halfway, weight 2 * (1/6) / 2.
    np.testing.assert_allclose(out.scores, 1.0 / 6, rtol=1e-5)
    ends = np.sort(out.trajectories_xy[0, :, -1, 1])
    np.testing.assert_allclose(ends, np.arange(6) + 1.0, atol=1e-4)
    np.testing.assert_allclose(out.trajectories_xy[0, :, -1, 0], 10.25 + 1.0, atol=1e-4)


def test_single_model_ensemble_keeps_modes() -> None:
    a = make_predictions([4, 5], shift=0.0)
    out = ensemble_predictions([a])
    for n in range(2):
        got = sorted(map(tuple, out.trajectories_xy[n, :, -1].round(4).tolist()))
        want = sorted(map(tuple, a.trajectories_xy[n, :, -1].round(4).tolist()))
        assert got == want


def test_align_refuses_different_targets() -> None:
    with pytest.raises(DataError, match="different targets"):
        align_predictions([make_predictions([1, 2], 0.0), make_predictions([1, 3], 0.0)])


def test_pooled_top_k_keeps_the_best_scores_of_all_models() -> None:
    a = make_predictions([1, 2], shift=0.0)
    b = make_predictions([2, 1], shift=0.5)
    a.scores[:] = np.array([6, 5, 4, 3, 2, 1], dtype=np.float32)
    b.scores[:] = np.array([1, 1, 1, 1, 1, 7], dtype=np.float32) * 3  # scale must not matter
    out = pooled_top_k([a, b], k=3)
    assert out.track_ids.tolist() == [1, 2] and out.num_modes == 3
    # Normalised halves: a's modes 6/21/2, 5/21/2, ...; b's last mode 7/12/2 leads.
    np.testing.assert_allclose(out.scores[0], [7 / 24, 6 / 42, 5 / 42], rtol=1e-6)
    b_row = int(np.flatnonzero(b.track_ids == 1)[0])
    np.testing.assert_array_equal(out.trajectories_xy[0, 0], b.trajectories_xy[b_row, 5])
    np.testing.assert_array_equal(out.trajectories_xy[0, 1], a.trajectories_xy[0, 0])
