"""AP of pooled samples: the spec's worked examples and the per-bucket batch version."""

from __future__ import annotations

import numpy as np

from golfer.metrics.average_precision import average_precision, bucketed_average_precision


def test_worked_example() -> None:
    scores = np.array([0.9, 0.8, 0.5, 0.7, 0.4])
    tp = np.array([True, False, False, False, True])
    np.testing.assert_allclose(average_precision(scores, tp, 2), 0.70, atol=1e-7)
    keep = np.array([True, False, True, True, True])  # soft mAP drops the duplicate match
    np.testing.assert_allclose(average_precision(scores[keep], tp[keep], 2), 0.75, atol=1e-7)


def test_ties_put_false_positives_first() -> None:
    scores = np.full(6, 0.3)
    tp = np.array([True, False, False, True, False, False])
    np.testing.assert_allclose(average_precision(scores, tp, 2), 1 / 3, atol=1e-7)


def test_empty_and_no_true_positive() -> None:
    assert average_precision(np.zeros(0), np.zeros(0, bool), 0) == 0.0
    assert average_precision(np.array([0.5, 0.2]), np.array([False, False]), 2) == 0.0


def test_only_the_order_of_scores_matters() -> None:
    rng = np.random.default_rng(1)
    scores = rng.uniform(size=50)
    tp = rng.uniform(size=50) < 0.3
    a = average_precision(scores, tp, 20)
    b = average_precision(np.exp(3 * scores) - 7, tp, 20)
    assert a == b


def test_bucketed_equals_per_bucket_and_marks_empty_buckets() -> None:
    rng = np.random.default_rng(2)
    n, u = 300, 6
    keys = rng.integers(0, u - 1, n)  # the last bucket stays empty
    scores = rng.integers(0, 10, n) / 10.0  # many ties
    tp = rng.uniform(size=n) < 0.4
    positives = np.array([max(1, int(tp[keys == k].sum()) + 3) for k in range(u)])
    got = bucketed_average_precision(keys, scores, tp, positives)
    for k in range(u - 1):
        sel = keys == k
        np.testing.assert_allclose(
            got[k], average_precision(scores[sel], tp[sel], positives[k]), atol=1e-12
        )
    assert np.isnan(got[u - 1])
    perm = rng.permutation(n)
    np.testing.assert_array_equal(
        bucketed_average_precision(keys[perm], scores[perm], tp[perm], positives), got
    )
