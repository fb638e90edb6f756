"""Batch independence, merging, state round trips and the torch.distributed gather."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from golfer.metrics import (
    METRIC_NAMES,
    MetricsConfig,
    MotionMetricsAccumulator,
    all_gather_accumulator,
    motion_metrics,
)


def random_batch(seed: int, b: int = 12, m: int = 4, k: int = 6, a: int = 10) -> dict[str, Any]:
    """Random scenes with near-miss predictions, ties, invalid steps and padding."""
    rng = np.random.default_rng(seed)
    t = np.arange(91)
    speed = rng.uniform(0, 15, (b, a))
    h0 = rng.uniform(-np.pi, np.pi, (b, a))
    yaw = rng.uniform(-0.05, 0.05, (b, a))
    heading = h0[..., None] + yaw[..., None] * (t - 10)
    step = speed[..., None, None] * 0.1 * np.stack([np.cos(heading), np.sin(heading)], -1)
    xy = np.cumsum(step, axis=2) + rng.uniform(-30, 30, (b, a, 1, 2))
    gt = np.zeros((b, a, 91, 7), np.float32)
    gt[..., :2] = xy
    gt[..., 2] = rng.uniform(1, 5, (b, a, 1))
    gt[..., 3] = rng.uniform(0.5, 2.2, (b, a, 1))
    gt[..., 4] = heading
    gt[..., 5:7] = step / 0.1
    valid = rng.uniform(size=(b, a, 91)) > 0.1
    valid[:, -1] = False  # padding agent
    idx = np.stack([rng.permutation(a - 1)[:m] for _ in range(b)])[..., None]
    mask = rng.uniform(size=(b, m, 1)) > 0.15
    tsteps = np.arange(15, 91, 5)
    gt_p = gt[np.arange(b)[:, None], idx[..., 0]][:, :, tsteps, :2]  # (b, m, 16, 2)
    noise = rng.normal(0, rng.uniform(0.1, 3, (b, m, k, 1, 1)), (b, m, k, 16, 2))
    pred = (gt_p[:, :, None] + np.cumsum(noise * 0.3, axis=3))[:, :, :, None].astype(np.float32)
    score = (rng.integers(0, 5, (b, m, k)) / 5.0).astype(np.float32)
    otype = rng.integers(0, 5, (b, a))
    return {
        "prediction_trajectory": pred,
        "prediction_score": score,
        "ground_truth_trajectory": gt,
        "ground_truth_is_valid": valid,
        "prediction_ground_truth_indices": idx.astype(np.int64),
        "prediction_ground_truth_indices_mask": mask,
        "object_type": otype,
    }


def rows(batch: dict[str, Any], sel: np.ndarray) -> dict[str, Any]:
    return {k: v[sel] for k, v in batch.items()}


def assert_same(a: Any, b: Any, exact_means: bool = False) -> None:
    for name in METRIC_NAMES:
        x, y = getattr(a, name), getattr(b, name)
        if (
            name
            in (
                "mean_average_precision",
                "soft_mean_average_precision",
                "miss_rate",
                "overlap_rate",
            )
            or exact_means
        ):
            np.testing.assert_array_equal(x, y, err_msg=name)
        else:  # float64 sums in another order may differ in the last bit before the float32 cast
            np.testing.assert_allclose(x, y, rtol=1e-6, atol=0, err_msg=name)


@pytest.fixture(scope="module")
def batch() -> dict[str, Any]:
    return random_batch(7)


def test_random_batch_exercises_every_type_and_map(batch: dict[str, Any]) -> None:
    r = motion_metrics(**batch)
    assert (r.min_ade > 0).all()
    assert (r.mean_average_precision > 0).all() and (r.mean_average_precision < 1).any()
    assert (r.miss_rate > 0).any() and (r.miss_rate < 1).all()


def test_one_batch_many_batches_and_shuffled_order_agree(batch: dict[str, Any]) -> None:
    whole = motion_metrics(**batch)
    small = MotionMetricsAccumulator()
    for i in range(12):
        small.update(**rows(batch, np.array([i])))
    assert_same(whole, small.result())
    shuffled = MotionMetricsAccumulator()
    order = np.random.default_rng(3).permutation(12)
    for part in np.array_split(order, 5):
        shuffled.update(**rows(batch, part))
    assert_same(whole, shuffled.result())


def test_merge_of_split_accumulators(batch: dict[str, Any]) -> None:
    parts = [MotionMetricsAccumulator() for _ in range(3)]
    for i in range(12):
        parts[i % 3].update(**rows(batch, np.array([i])))
    merged = MotionMetricsAccumulator().merge(parts[2]).merge(parts[0]).merge(parts[1])
    assert_same(motion_metrics(**batch), merged.result())
    assert merged.num_groups == int(batch["prediction_ground_truth_indices_mask"].any(-1).sum())


def test_differs_from_averaging_per_batch_map(batch: dict[str, Any]) -> None:
    """What the official op's users do (mean of per-batch mAP) is not the pooled mAP."""
    pooled = motion_metrics(**batch).mean_average_precision
    per_batch = [
        motion_metrics(**rows(batch, np.array([i]))).mean_average_precision for i in range(12)
    ]
    assert not np.allclose(np.mean(per_batch, axis=0), pooled)


def test_state_dict_round_trip(batch: dict[str, Any]) -> None:
    acc = MotionMetricsAccumulator()
    acc.update(**batch)
    again = MotionMetricsAccumulator.from_state_dict(acc.state_dict())
    assert_same(acc.result(), again.result(), exact_means=True)
    with pytest.raises(ValueError, match="state: not a MotionMetricsAccumulator state"):
        MotionMetricsAccumulator.from_state_dict({"group_count": np.zeros(5, np.int64)})


def test_merge_needs_equal_configs() -> None:
    with pytest.raises(ValueError, match="different configs"):
        MotionMetricsAccumulator().merge(MotionMetricsAccumulator(MetricsConfig(max_predictions=3)))


def test_empty_accumulator_reports_minus_one() -> None:
    r = MotionMetricsAccumulator().result()
    for name in METRIC_NAMES:
        assert (getattr(r, name) == -1).all()


def test_batch_of_padding_only_adds_nothing(batch: dict[str, Any]) -> None:
    acc = MotionMetricsAccumulator()
    acc.update(
        **{
            **batch,
            "prediction_ground_truth_indices_mask": np.zeros_like(
                batch["prediction_ground_truth_indices_mask"]
            ),
        }
    )
    assert acc.num_groups == 0


def test_all_gather_without_process_group_copies(batch: dict[str, Any]) -> None:
    acc = MotionMetricsAccumulator()
    acc.update(**batch)
    gathered = all_gather_accumulator(acc)
    assert gathered is not acc
    assert_same(acc.result(), gathered.result(), exact_means=True)


def _rank_main(rank: int, world: int, init_file: str, out_dir: str) -> None:
    import torch.distributed as dist

    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    try:
        batch = random_batch(7)
        acc = MotionMetricsAccumulator()
        acc.update(**rows(batch, np.arange(rank, 12, world)))
        result = acc.all_reduce().result()
        np.savez(Path(out_dir) / f"rank{rank}.npz", **result.arrays())
    finally:
        dist.destroy_process_group()


def test_all_reduce_across_two_gloo_ranks(tmp_path: Path, batch: dict[str, Any]) -> None:
    torch_mp = pytest.importorskip("torch.multiprocessing")
    torch_mp.spawn(_rank_main, args=(2, str(tmp_path / "init"), str(tmp_path)), nprocs=2, join=True)
    whole = motion_metrics(**batch)
    for rank in range(2):
        with np.load(tmp_path / f"rank{rank}.npz") as z:
            for name in METRIC_NAMES:
                np.testing.assert_allclose(z[name], getattr(whole, name), rtol=1e-6, err_msg=name)
