"""Properties: perfect predictions, and the vectorised code equals the per-group reference."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from golfer_testing.reference_metrics import reference_motion_metrics
from hypothesis import given, settings
from hypothesis import strategies as st

from golfer.metrics import METRIC_NAMES, motion_metrics


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    num_agents=st.integers(1, 6),
    k=st.integers(1, 8),
    invalid_fraction=st.floats(0.0, 0.6),
)
def test_perfect_predictions_have_zero_displacement_and_no_miss(
    build: SimpleNamespace, seed: int, num_agents: int, k: int, invalid_fraction: float
) -> None:
    rng = np.random.default_rng(seed)
    gt, valid = build.straight_agents(
        num_agents,
        speed=rng.uniform(0, 25, num_agents),
        heading=rng.uniform(-4, 4, num_agents),
        spacing_m=rng.uniform(0, 50),
    )
    valid &= rng.uniform(size=valid.shape) >= invalid_fraction
    valid[:, 0] = True  # every agent exists
    pred = build.gt_predictions(gt, k=k)
    # Modes other than the perfect one are anywhere; invalid GT steps may hold any prediction.
    perfect = rng.integers(0, min(k, 6), num_agents)
    noise = rng.normal(0, 5, pred.shape)
    noise[np.arange(num_agents), perfect] = 0.0
    pred += noise
    score = rng.uniform(size=(num_agents, k))
    types = rng.integers(1, 4, num_agents)
    r = motion_metrics(**build.op_inputs(gt, valid, pred, score, object_type=types))
    present = r.min_ade != -1
    assert present.any()
    np.testing.assert_allclose(r.min_ade[present], 0.0, atol=1e-6)
    np.testing.assert_allclose(r.min_fde[present], 0.0, atol=1e-6)
    assert (r.miss_rate[present] == 0.0).all()


def test_vectorised_equals_reference_on_random_batches(build: SimpleNamespace) -> None:
    for seed in range(4):
        batch = build.random_batch(seed, b=6)
        fast, slow = motion_metrics(**batch), reference_motion_metrics(**batch)
        for name in METRIC_NAMES:
            np.testing.assert_allclose(
                getattr(fast, name), getattr(slow, name), atol=1e-5, err_msg=f"{name} seed {seed}"
            )
        assert (fast.overlap_rate > 0).any()


def test_vectorised_equals_reference_on_joint_groups(build: SimpleNamespace) -> None:
    batch = build.random_batch(11, b=6, m=4)
    # Pair up slots: N = 2 joint predictions from the marginal batch (agents of groups 0/1, 2/3).
    pred = batch["prediction_trajectory"]  # (B, M, K, 1, P, 2)
    joint_pred = np.concatenate([pred[:, 0::2], pred[:, 1::2]], axis=3)
    idx = batch["prediction_ground_truth_indices"]
    mask = batch["prediction_ground_truth_indices_mask"]
    batch.update(
        prediction_trajectory=joint_pred,
        prediction_score=batch["prediction_score"][:, 0::2],
        prediction_ground_truth_indices=np.concatenate([idx[:, 0::2], idx[:, 1::2]], axis=2),
        prediction_ground_truth_indices_mask=np.concatenate([mask[:, 0::2], mask[:, 1::2]], axis=2),
    )
    fast, slow = motion_metrics(**batch), reference_motion_metrics(**batch)
    for name in METRIC_NAMES:
        np.testing.assert_allclose(
            getattr(fast, name), getattr(slow, name), atol=1e-5, err_msg=name
        )
