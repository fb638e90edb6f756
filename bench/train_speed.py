"""Training throughput of ``golfer train`` and the share of time spent waiting for data.

Trains the demo experiment on a cache of the real WOMD test scenarios (every agent with a future,
~110 samples, epochs repeat) through :func:`golfer.train.train`, once as the demo config says
(``num_workers=0``: batches built in the training process, ``cpu_threads=2``) and once with one
DataLoader worker process (the baseline, the recipe's setting until 2026-12-18), and reports
steady-state samples/s (after warm-up steps) and the data-wait fraction of each.

A third run uses one compute thread (``cpu_threads=1``) instead of the demo's two.

It also times training steps of the ``womd_8gpu`` recipe's model (``base``) at its per-GPU batch
on this machine, counts its FLOPs per sample (torch's FlopCounterMode) and the bytes autograd
saves per sample, which ``configs/womd_8gpu.md`` projects to 8 GPUs.

    python bench/train_speed.py [--quick] [--device cpu|cuda] [--steps N]

The last line of stdout is one JSON object (``train_samples_per_s``, ``data_wait_fraction``, ...).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

REPO = Path(__file__).resolve().parents[1]
WOMD = Path(os.environ.get("GOLFER_SHARED_DIR", REPO.parent / "shared")) / "womd"
FILES = [WOMD / "motion_data_one_scenario.tfrecord", WOMD / "womd_scenario_input.tfrecord"]


def _steady(run: Path, warmup: int) -> dict[str, float]:
    records = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
    train = [r for r in records if r["split"] == "train"]
    first = next(r for r in train if r["step"] >= warmup)
    last = train[-1]
    steps = last["step"] - first["step"]
    dt = last["elapsed_s"] - first["elapsed_s"]
    wait = last["data_wait_s"] - first["data_wait_s"]
    return {"steps_timed": steps, "seconds": dt, "wait_s": wait, "final_loss": last["loss"]}


def bench_loop(
    cache: Path,
    device: str,
    steps: int,
    warmup: int,
    workers: int | None,
    threads: int | None = None,
) -> dict[str, Any]:
    from golfer.train import load_experiment_config, train

    overrides = [
        f"train.train_cache={cache}",
        f"train.max_steps={steps + warmup}",
        "train.warmup_steps=0",  # the learning rate does not change the speed
        "train.log_every=1",
        f"train.checkpoint_every={10**9}",
    ]
    if workers is not None:
        overrides.append(f"train.num_workers={workers}")
    if threads is not None:
        overrides.append(f"train.cpu_threads={threads}")
    config = load_experiment_config("demo", overrides)
    run = Path(tempfile.mkdtemp(prefix="golfer-bench-run-"))
    try:
        train(config, run / "r", device=device, progress=False)
        s = _steady(run / "r", warmup)
    finally:
        shutil.rmtree(run, ignore_errors=True)
    batch = config.train.batch_size
    return {
        "num_workers": config.train.num_workers,
        "cpu_threads": config.train.cpu_threads,
        "batch_size": batch,
        "train_samples_per_s": s["steps_timed"] * batch / s["seconds"],
        "data_wait_fraction": s["wait_s"] / s["seconds"],
        "step_ms": 1000 * s["seconds"] / s["steps_timed"],
        "final_loss": s["final_loss"],
    }


def bench_recipe_model(
    cache: Path, device: str, steps: int, batch_size: int | None
) -> dict[str, Any]:
    """Step time, FLOPs and saved activation bytes per sample of the womd_8gpu model.

    Scenes are padded to the recipe's full sizes (64 agents, 256 polylines), the worst case.
    On a CPU the batch is smaller than the recipe's per-GPU batch (both scale linearly per sample).
    """
    from torch.utils.flop_counter import FlopCounterMode

    from golfer.data import CacheDataset, collate
    from golfer.model import GolferModel, count_parameters
    from golfer.model.step import step
    from golfer.train import experiment_preset
    from golfer.train.trainer import make_optimizer

    config = experiment_preset("womd_8gpu")
    per_gpu = config.train.batch_size // 8
    timed_batch = batch_size or per_gpu
    dataset = CacheDataset(cache)  # demo-size features; the recipe's own sizes are padded below
    samples = [dataset[i % len(dataset)] for i in range(timed_batch)]
    f = config.features
    batch = collate(samples, num_agents=f.max_agents, num_polylines=f.max_polylines).to(device)
    torch.manual_seed(0)
    model = GolferModel(config.model).to(device).train()
    optimizer = make_optimizer(model, config.train)
    g = torch.Generator().manual_seed(0)

    def one_step() -> None:
        result = step(model, batch, training=True, generator=g)
        assert result.loss is not None
        optimizer.zero_grad(set_to_none=True)
        result.loss.total.backward()
        optimizer.step()

    saved = [0]

    def pack(t: torch.Tensor) -> torch.Tensor:
        saved[0] += t.numel() * t.element_size()
        return t

    with torch.autograd.graph.saved_tensors_hooks(pack, lambda t: t):
        result = step(model, batch, training=True, generator=g)
    del result
    with FlopCounterMode(display=False) as counter:
        one_step()
    flops = counter.get_total_flops()
    one_step()
    if device == "cuda":
        torch.cuda.synchronize()
    t0 = time.perf_counter()
    for _ in range(steps):
        one_step()
    if device == "cuda":
        torch.cuda.synchronize()
    dt = (time.perf_counter() - t0) / steps
    params = count_parameters(model)
    return {
        "model": "base",
        "recipe_per_gpu_batch": per_gpu,
        "timed_batch": timed_batch,
        "padded_agents": f.max_agents,
        "padded_polylines": f.max_polylines,
        "points_per_polyline": batch.road_tokens.shape[2],
        "step_s_this_machine": dt,
        "samples_per_s_this_machine": timed_batch / dt,
        "train_flops_per_sample": flops / timed_batch,
        "saved_activation_bytes_per_sample_fp32": saved[0] / timed_batch,
        "parameters": params,
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="fewer steps (under a minute)")
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    parser.add_argument("--steps", type=int, default=None, help="timed steps per loop run")
    args = parser.parse_args()
    steps = args.steps or (10 if args.quick else 60)
    warmup = 3 if args.quick else 5

    from golfer.data import preprocess
    from golfer.train import experiment_preset

    work = Path(tempfile.mkdtemp(prefix="golfer-bench-cache-"))
    try:
        cache = work / "cache"
        preprocess(
            FILES, cache, experiment_preset("demo").features, all_agents=True, progress=False
        )
        default = bench_loop(cache, args.device, steps, warmup, None)
        baseline = bench_loop(cache, args.device, steps, warmup, 1)
        one_thread = bench_loop(cache, args.device, steps, warmup, None, 1)
        torch.set_num_threads(os.cpu_count() or 1)
        small_batch = None if args.device == "cuda" else (2 if args.quick else 16)
        recipe = bench_recipe_model(cache, args.device, 1 if args.quick else 4, small_batch)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    result = {
        "device": args.device,
        "machine": f"{platform.machine()} {os.cpu_count()} cpus"
        + (f", {torch.cuda.get_device_name()}" if args.device == "cuda" else ""),
        "torch_threads": torch.get_num_threads(),
        "config": "demo",
        "train_samples_per_s": default["train_samples_per_s"],
        "data_wait_fraction": default["data_wait_fraction"],
        "default_workers": default,
        "baseline_num_workers_1": baseline,
        "speedup_vs_num_workers_1": default["train_samples_per_s"]
        / baseline["train_samples_per_s"],
        "cpu_threads_1": one_thread,
        "womd_8gpu_model": recipe,
    }
    print(json.dumps(result))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
