"""MnM-pool against the attention baseline at equal width and depth: training speed, memory, latency.

For scenes of 64 agents and 256 / 512 / 1024 polylines, measures forward+backward samples/s and the
peak memory of one training step of GolferModel with the preset (Mix = max-pool) and with its
``*_attention`` twin (Mix = attention, same width and depth), and the inference latency of one
scenario of 8 targets. Every measurement runs in a fresh process, so that peak memory is that
measurement's own: ``torch.cuda.max_memory_allocated`` on GPU, the growth of the peak resident set
size (``resource.getrusage``) on CPU.

    python bench/model_speed.py --quick          # < 1 min on 2 CPU cores
    python bench/model_speed.py --device cuda    # base preset, bigger batches

The last line of the output is one JSON object with ``speedup_vs_attention_P{256,512,1024}``
(MnM-pool samples/s over attention samples/s), ``latency_ms_8_targets`` and the memory figures.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any

POLYLINES = (256, 512, 1024)
NUM_AGENTS = 64
LATENCY_TARGETS = 8


@dataclass(frozen=True)
class Job:
    preset: str
    mode: str  # "train" (forward + backward) or "infer"
    batch_size: int
    num_agents: int
    num_polylines: int
    num_points: int
    warmup: int
    repeats: int
    device: str
    threads: int


def _sync(device: str) -> None:
    import torch

    if device.startswith("cuda"):
        torch.cuda.synchronize()


def _rss_bytes() -> int:
    # ru_maxrss is in KiB on Linux and in bytes on macOS.
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


def measure(job: Job) -> dict[str, Any]:
    """Run one measurement (in a child process) and return its figures."""
    import torch

    from golfer.model import GolferModel, count_parameters, golfer_loss, model_preset
    from golfer.model.synthetic import random_batch

    if job.threads > 0:
        torch.set_num_threads(job.threads)
    torch.manual_seed(0)
    device = torch.device(job.device)
    config = model_preset(job.preset, goal_enabled=False)
    model = GolferModel(config).to(device)
    batch = random_batch(
        job.batch_size,
        job.num_agents,
        job.num_polylines,
        job.num_points,
        generator=torch.Generator().manual_seed(1),
        device=device,
        full=True,
    )
    optimiser = torch.optim.SGD(model.parameters(), lr=1e-6)

    def step() -> None:
        if job.mode == "train":
            optimiser.zero_grad(set_to_none=True)
            golfer_loss(model(batch), batch).total.backward()
            optimiser.step()
        else:
            with torch.inference_mode():
                model(batch)

    model.train(job.mode == "train")
    for _ in range(job.warmup):
        step()
    _sync(job.device)
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
        base_bytes = torch.cuda.memory_allocated(device)
    else:
        base_bytes = _rss_bytes()
    times = []
    for _ in range(job.repeats):
        start = time.perf_counter()
        step()
        _sync(job.device)
        times.append(time.perf_counter() - start)
    if device.type == "cuda":
        peak = torch.cuda.max_memory_allocated(device) - base_bytes
    else:
        # Without warm-up the first step's growth is what counts; with it, the allocator has
        # already grown and the figure is a lower bound, so the CPU path keeps the larger one.
        peak = _rss_bytes() - base_bytes
    seconds = statistics.median(times)
    return {
        "seconds": seconds,
        "samples_per_s": job.batch_size / seconds,
        "peak_mem_mb": peak / 2**20,
        "params": count_parameters(model),
    }


def _run(job: Job) -> dict[str, Any]:
    # A fresh process per measurement: peak memory and allocator caches are its own.
    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn")) as pool:
        return pool.submit(measure, job).result()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick", action="store_true", help="small preset and batches (< 1 min on CPU)"
    )
    parser.add_argument(
        "--device", default="auto", help="auto (cuda if available), cpu or cuda[:i]"
    )
    parser.add_argument(
        "--preset", default=None, help="MnM preset (default: small with --quick, else base)"
    )
    parser.add_argument("--batch-size", type=int, default=None, help="training samples per step")
    parser.add_argument("--points", type=int, default=None, help="points per polyline (V)")
    parser.add_argument("--repeats", type=int, default=None, help="timed steps per measurement")
    parser.add_argument(
        "--threads", type=int, default=0, help="torch CPU threads (0: torch default)"
    )
    args = parser.parse_args(argv)

    import torch

    device = args.device
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    on_gpu = device.startswith("cuda")
    preset = args.preset or ("small" if args.quick else "base")
    attention_preset = f"{preset}_attention"
    batch_size = args.batch_size or (2 if args.quick else (32 if on_gpu else 4))
    points = args.points or (10 if args.quick else 20)
    repeats = args.repeats or (2 if args.quick else (20 if on_gpu else 3))
    warmup = 1 if args.quick else (5 if on_gpu else 1)

    result: dict[str, Any] = {
        "bench": "model_speed",
        "device": torch.cuda.get_device_name(device)
        if on_gpu
        else f"cpu ({platform.processor() or platform.machine()})",
        "torch": torch.__version__,
        "preset": preset,
        "baseline": attention_preset,
        "batch_size": batch_size,
        "agents": NUM_AGENTS,
        "points_per_polyline": points,
        "repeats": repeats,
        "quick": args.quick,
    }
    for num_polylines in POLYLINES:
        figures = {}
        for name, which in (("mnm", preset), ("attention", attention_preset)):
            job = Job(
                which,
                "train",
                batch_size,
                NUM_AGENTS,
                num_polylines,
                points,
                warmup,
                repeats,
                device,
                args.threads,
            )
            figures[name] = _run(job)
            print(
                f"P={num_polylines:5d} {name:9s} {figures[name]['samples_per_s']:9.2f} samples/s "
                f"peak {figures[name]['peak_mem_mb']:9.1f} MiB",
                file=sys.stderr,
            )
        mnm, attention = figures["mnm"], figures["attention"]
        result[f"samples_per_s_mnm_P{num_polylines}"] = mnm["samples_per_s"]
        result[f"samples_per_s_attention_P{num_polylines}"] = attention["samples_per_s"]
        result[f"speedup_vs_attention_P{num_polylines}"] = (
            mnm["samples_per_s"] / attention["samples_per_s"]
        )
        result[f"peak_mem_mb_mnm_P{num_polylines}"] = mnm["peak_mem_mb"]
        result[f"peak_mem_mb_attention_P{num_polylines}"] = attention["peak_mem_mb"]
        if mnm["peak_mem_mb"] > 0:
            result[f"memory_ratio_attention_over_mnm_P{num_polylines}"] = (
                attention["peak_mem_mb"] / mnm["peak_mem_mb"]
            )
        result["params_mnm"] = mnm["params"]
        result["params_attention"] = attention["params"]
    latency_polylines = 512
    for name, which in (("", preset), ("_attention", attention_preset)):
        job = Job(
            which,
            "infer",
            LATENCY_TARGETS,
            NUM_AGENTS,
            latency_polylines,
            points,
            warmup + 1,
            max(repeats, 5),
            device,
            args.threads,
        )
        result[f"latency_ms_8_targets{name}"] = 1000.0 * _run(job)["seconds"]
    result["latency_polylines"] = latency_polylines
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
