"""Preprocessing speed, cache size and loader throughput against the model's training step rate.

Measured on the real WOMD files in ../shared/womd (their records repeated, for a stable timing)
and on scenarios simulated with golfer.sim (SUMO), in the same run:

* preprocessing scenarios/s per core: ``preprocess(workers=1)`` runs inline, so scenarios over
  the process CPU time is the rate of one core (the wall rate is given too; this machine is
  shared). Baseline: the bare read + convert of the same records (golfer.io).
* cache bytes per scenario over raw TFRecord bytes per scenario (target <= 0.5).
* fp16: the largest rounding error of stored coordinates against a fresh float32 build.
* loader samples/s of the trainer's own loader (CacheDataset, EpochBatchSampler and
  golfer.train.data.make_train_loader with the training config's default workers) against samples/s of one training step (forward, loss, backward, AdamW) of the default model
  (``ModelConfig()``, features ``FeatureConfig()``) and of the demo preset, on batches already in
  memory. Target: loader >= 2x the step rate. Also the on-the-fly path of validation and
  prediction (golfer.data.iter_scenario_batches: parse + build + collate in the calling process),
  which decides cache vs on the fly.

Usage: python bench/preprocess_speed.py [--quick] [--out-json FILE]; one JSON object last.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from golfer.data import (
    CacheDataset,
    FeatureConfig,
    build_samples,
    iter_scenario_batches,
    preprocess,
)
from golfer.experiment import TrainConfig
from golfer.io import iter_records, parse_scenario, read_scenarios, write_records
from golfer.train import EpochBatchSampler
from golfer.train.data import make_train_loader

REPO = Path(__file__).resolve().parents[1]
WOMD = Path(os.environ.get("GOLFER_SHARED_DIR", REPO.parent / "shared")) / "womd"
REAL_FILES = ("motion_data_one_scenario.tfrecord", "womd_scenario_input.tfrecord")


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def cpu_and_wall(fn: Any) -> tuple[Any, float, float]:
    c, w = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c, time.perf_counter() - w


def bare_read(paths: list[Path]) -> tuple[int, float]:
    def run() -> int:
        return sum(1 for p in paths for data in iter_records(p) if parse_scenario(data))

    n, cpu, _ = cpu_and_wall(run)
    return n, cpu


def measure_preprocess(
    name: str, paths: list[Path], work: Path, config: FeatureConfig
) -> dict[str, Any]:
    raw_bytes = sum(p.stat().st_size for p in paths)
    n_read, read_cpu = bare_read(paths)
    cache = work / f"cache_{name}"
    summary, cpu, wall = cpu_and_wall(lambda: preprocess(paths, cache, config, progress=False))
    scen = summary.scenarios
    out: dict[str, Any] = {
        "scenarios": scen,
        "samples": summary.samples,
        "skipped": dict(summary.skipped),
        "read_convert_scenarios_per_s_per_core": round(n_read / read_cpu, 1),
        "preprocess_scenarios_per_s_per_core": round(scen / cpu, 1),
        "preprocess_scenarios_per_s_wall": round(scen / wall, 1),
        "feature_share_of_preprocess_cpu": round(1.0 - (read_cpu / cpu), 3),
        "raw_bytes_per_scenario": round(raw_bytes / scen),
        "cache_bytes_per_scenario": round(summary.total_bytes_on_disk / scen),
        "cache_to_raw_ratio": round(summary.total_bytes_on_disk / raw_bytes, 3),
    }
    # fp16 rounding of coordinates: the cache against fresh float32 builds of the same records.
    ds = CacheDataset(cache, config)
    fresh = {}
    for p in paths[:1]:
        for i, data in enumerate(iter_records(p)):
            if i >= 20:
                break
            for s in build_samples(parse_scenario(data), config).samples:
                fresh[(s.scenario_id, s.track_id)] = s
    err, coord = 0.0, 0.0
    for i in range(min(len(ds), 200)):
        got = ds[i]
        want = fresh.get((got.scenario_id, got.track_id))
        if want is None:
            continue
        err = max(err, float(np.abs(got.road_tokens - want.road_tokens).max(initial=0.0)))
        err = max(err, float(np.abs(got.agent_tokens - want.agent_tokens).max(initial=0.0)))
        coord = max(coord, float(np.abs(want.road_tokens[..., :2]).max(initial=0.0)))
        coord = max(coord, float(np.abs(want.agent_tokens[..., :2]).max(initial=0.0)))
    out["fp16_max_abs_error"] = round(err, 4)
    out["max_abs_coordinate_m"] = round(coord, 1)
    all_cache = work / f"cache_{name}_all"
    all_summary = preprocess(paths, all_cache, config, all_agents=True, progress=False)
    out["all_agents_samples_per_scenario"] = round(all_summary.samples / scen, 1)
    out["all_agents_cache_to_raw_ratio"] = round(all_summary.total_bytes_on_disk / raw_bytes, 3)
    out["cache_dir"] = str(cache)
    return out


def _train_loader(dataset: Any, batch_size: int, workers: int) -> tuple[Any, EpochBatchSampler]:
    """The loader ``golfer train`` builds (its sampler, collate, workers, prefetch)."""
    sampler = EpochBatchSampler(len(dataset), batch_size, seed=0)
    config = TrainConfig(batch_size=batch_size, num_workers=workers, seed=0)
    return make_train_loader(dataset, sampler, config, torch.device("cpu")), sampler


def loader_rate(
    dataset: Any, batch_size: int, workers: int, min_samples: int
) -> tuple[float, float]:
    """(samples/s wall, samples/s per CPU second of this process) of the trainer's loader over
    epochs until ``min_samples``; the first batch (worker start-up) is not counted."""
    loader, sampler = _train_loader(dataset, batch_size, workers)
    it = iter(loader)
    next(it)
    epoch = 0
    n, wall, cpu = 0, time.perf_counter(), time.process_time()
    while n < min_samples:
        for batch in it:
            n += batch.batch_size
            if n >= min_samples:
                break
        epoch += 1
        sampler.set_epoch(epoch)
        it = iter(loader)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    del it, loader
    return n / wall, (n / cpu if cpu > 0 else float("nan"))


def on_the_fly_rate(
    paths: list[Path], config: FeatureConfig, batch_size: int, min_samples: int
) -> tuple[float, float]:
    """(samples/s wall, per CPU second) of iter_scenario_batches, in this process."""
    n, wall, cpu = 0, time.perf_counter(), time.process_time()
    while n < min_samples:
        for batch in iter_scenario_batches(read_scenarios(paths), config, batch_size):
            n += batch.batch_size
            if n >= min_samples:
                break
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return n / wall, (n / cpu if cpu > 0 else float("nan"))


def train_rate(model_config: Any, batches: list[Any], steps: int, device: torch.device) -> float:
    from golfer.model import GolferModel, golfer_loss, sample_goal_conditioning

    torch.manual_seed(0)
    model = GolferModel(model_config).to(device)
    batches = [b.to(device) for b in batches]
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
    g = torch.Generator().manual_seed(0)

    def one(batch: Any) -> None:
        goal = sample_goal_conditioning(batch, model_config, g)
        loss = golfer_loss(model(batch, goal), batch, goal).total
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    one(batches[0])  # warm-up
    if device.type == "cuda":
        torch.cuda.synchronize()
    n, start = 0, time.perf_counter()
    for i in range(steps):
        b = batches[i % len(batches)]
        one(b)
        n += b.batch_size
    if device.type == "cuda":
        torch.cuda.synchronize()
    return n / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="small sizes, under a minute")
    parser.add_argument("--sim-scenarios", type=int, default=None)
    parser.add_argument("--out-json", type=Path, default=None)
    parser.add_argument(
        "--device", default=None, help="where to time training steps (default: cuda if available)"
    )
    args = parser.parse_args()
    quick = args.quick
    repeat = 5 if quick else 50
    n_sim = args.sim_scenarios or (12 if quick else 200)
    config = FeatureConfig()
    device = torch.device(args.device or ("cuda" if torch.cuda.is_available() else "cpu"))
    from golfer.experiment.config import experiment_preset

    default_workers = TrainConfig().num_workers
    result: dict[str, Any] = {
        "quick": quick,
        "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
    }
    with tempfile.TemporaryDirectory(prefix="golfer_bench_pre_") as tmp:
        work = Path(tmp)
        datasets: dict[str, list[Path]] = {}
        real = [WOMD / f for f in REAL_FILES if (WOMD / f).exists()]
        if real:
            records = [data for p in real for data in iter_records(p)]
            path = work / "real_repeated.tfrecord"
            write_records(path, records * repeat)
            datasets["real"] = [path]
        else:
            log(f"no real files in {WOMD}: real-file figures skipped")
        try:
            from golfer.sim import simulate

            log(f"simulating {n_sim} scenarios ...")
            sim = simulate(
                work / "sim", n_sim, seed=1, workers=min(2, os.cpu_count() or 1), progress=False
            )
            datasets["sim"] = list(sim.paths)
        except Exception as exc:  # a missing SUMO must not hide the real-file figures
            log(f"simulation unavailable ({exc}): simulated figures skipped")
        for name, paths in datasets.items():
            log(f"preprocessing {name} ...")
            result[name] = measure_preprocess(name, paths, work, config)
            log(json.dumps(result[name]))

        # Loader against the training step, on the larger (simulated if available) cache.
        source = "sim" if "sim" in result else "real"
        cache_dir = Path(result[source].pop("cache_dir"))
        for other in result.values():
            if isinstance(other, dict):
                other.pop("cache_dir", None)
        ds = CacheDataset(cache_dir, config)
        bs = 32
        n_samples = 640 if quick else 6400
        wall_w, _ = loader_rate(ds, bs, default_workers, n_samples)
        wall_0, core_0 = loader_rate(ds, bs, 0, n_samples)
        otf_wall, otf_core = on_the_fly_rate(datasets[source], config, bs, n_samples // 4)
        loader = {
            "source": source,
            "batch_size": bs,
            "default_workers": default_workers,
            "cache_samples_per_s_default_workers": round(wall_w, 1),
            "cache_samples_per_s_0_workers": round(wall_0, 1),
            "cache_samples_per_s_per_core": round(core_0, 1),
            "on_the_fly_samples_per_s_wall": round(otf_wall, 1),
            "on_the_fly_samples_per_s_per_core": round(otf_core, 1),
        }
        # The default (base) model takes seconds per sample on a CPU: --quick times a tiny batch.
        train_bs = 2 if quick and device.type == "cpu" else bs
        batches = [b for _, b in zip(range(4), _train_loader(ds, train_bs, 0)[0])]
        from golfer.model import ModelConfig

        log("timing training steps of the default model ...")
        loader["train_batch_size_default_model"] = train_bs
        loader["train_samples_per_s_default_model"] = round(
            train_rate(
                ModelConfig(), batches, 1 if quick else (2 if device.type == "cpu" else 20), device
            ),
            2,
        )
        demo = experiment_preset("demo")
        demo_ds_dir = work / "cache_demo"
        preprocess(datasets[source], demo_ds_dir, demo.features, progress=False)
        demo_ds = CacheDataset(demo_ds_dir, demo.features)
        demo_batches = [
            b for _, b in zip(range(4), _train_loader(demo_ds, demo.train.batch_size, 0)[0])
        ]
        log("timing training steps of the demo model ...")
        loader["train_samples_per_s_demo_model"] = round(
            train_rate(demo.model, demo_batches, 3 if quick else 30, device), 1
        )
        loader["demo_cache_samples_per_s_demo_workers"] = round(
            loader_rate(demo_ds, demo.train.batch_size, demo.train.num_workers, n_samples)[0],
            1,
        )
        loader["loader_over_train_default"] = round(
            loader["cache_samples_per_s_default_workers"]
            / loader["train_samples_per_s_default_model"],
            2,
        )
        loader["loader_over_train_demo"] = round(
            loader["demo_cache_samples_per_s_demo_workers"]
            / loader["train_samples_per_s_demo_model"],
            2,
        )
        result["loader"] = loader
    targets = {
        "preprocess_per_core_ge_50": all(
            result[k]["preprocess_scenarios_per_s_per_core"] >= 50 for k in datasets if k in result
        ),
        "cache_ratio_le_0_5": all(
            result[k]["cache_to_raw_ratio"] <= 0.5 for k in datasets if k in result
        ),
        "loader_ge_2x_train": result["loader"]["loader_over_train_default"] >= 2
        and result["loader"]["loader_over_train_demo"] >= 2,
    }
    result["targets_met"] = targets
    if args.out_json:
        args.out_json.write_text(json.dumps(result, indent=2))
    print(json.dumps(result))


if __name__ == "__main__":
    main()
