"""Batch independence, merging, state round trips and the torch.distributed gather."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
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
def batch(build: SimpleNamespace) -> dict[str, Any]:
    return build.random_batch(7)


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


def random_batch_for_ranks(seed: int) -> dict[str, Any]:
    """The fixture's batch, rebuilt in a spawned process (fixtures do not travel)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "metrics_conftest", Path(__file__).with_name("conftest.py")
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.random_batch(seed)


def _rank_main(rank: int, world: int, init_file: str, out_dir: str) -> None:
    import torch.distributed as dist

    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    try:
        batch = random_batch_for_ranks(7)
        acc = MotionMetricsAccumulator()
        acc.update(**rows(batch, np.arange(rank, 12, world)))
        result = all_gather_accumulator(acc).result()
        np.savez(Path(out_dir) / f"rank{rank}.npz", **result.arrays())
    finally:
        dist.destroy_process_group()


@pytest.mark.slow
def test_all_reduce_across_two_gloo_ranks(
    tmp_path: Path, batch: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    torch_mp = pytest.importorskip("torch.multiprocessing")
    # Spawned ranks unpickle _rank_main by its module name (tests.metrics...) with the parent's
    # sys.path, which lacks the repository root under plain `pytest` (import mode importlib).
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[2]))
    torch_mp.spawn(_rank_main, args=(2, str(tmp_path / "init"), str(tmp_path)), nprocs=2, join=True)
    whole = motion_metrics(**batch)
    for rank in range(2):
        with np.load(tmp_path / f"rank{rank}.npz") as z:
            for name in METRIC_NAMES:
                np.testing.assert_allclose(z[name], getattr(whole, name), rtol=1e-6, err_msg=name)
