"""MnM-pool against the attention baseline at equal width and depth: speed, memory, latency.

For scenes of 64 agents and 256 / 512 / 1024 polylines, measures forward+backward samples/s and the
peak memory of one training step of GolferModel with the preset (Mix = max-pool) and with its
``*_attention`` twin (Mix = attention, same width and depth), and the inference latency of one
scenario of 8 targets. The floating-point operations of a training step
(``torch.utils.flop_counter``) come with the timings as a load-independent figure.

The two models are timed in alternation (step of one, step of the other, ...) and each keeps its
best step, so that load from other processes on a shared machine hits both alike. Peak memory of a
training step is ``torch.cuda.max_memory_allocated`` above the step's starting point on GPU; on CPU
(whose allocator keeps no peak statistic) it is the bytes of the tensors autograd saves for the
backward pass (each storage once), the part that grows with the scene.

    python bench/model_speed.py --quick          # small preset, about a minute on 2 CPU cores
    python bench/model_speed.py                  # base preset; device auto (CUDA if available)

The last line of the output is one JSON object with ``speedup_vs_attention_P{256,512,1024}``
(MnM-pool samples/s over attention samples/s), ``latency_ms_8_targets`` and the memory figures.

What bounds the speedup: at the largest scene one training step of each model also runs under
``torch.profiler``, and its CPU self time is split into the categories of :data:`CATEGORIES`
(linear maps and matmuls, attention's softmax, reductions such as the pools and the sums of
broadcast gradients, norms, element-wise, the rest). At equal width both models run the same
per-token MLP and linear maps of nearly the same size, so the speedup cannot exceed attention's
whole step over MnM's time in linear maps alone
(``speedup_bound_P1024``: what MnM would reach if everything but its matmuls were free).

    python bench/model_speed.py --out bench/results/model_speed.json   # also writes the results
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from torch.profiler import ProfilerActivity, profile
from torch.utils.flop_counter import FlopCounterMode

from golfer.data.batch import Batch
from golfer.model import GolferModel, ModelConfig, count_parameters, golfer_loss, model_preset

# The test helpers (random batches, the metrics oracle) live beside the tests, not in src/.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from bench_stamp import stamp
from golfer_testing.synthetic import random_batch

POLYLINES = (256, 512, 1024)
NUM_AGENTS = 64
LATENCY_TARGETS = 8
LATENCY_POLYLINES = 512


CATEGORIES: dict[str, tuple[str, ...]] = {
    "linear": ("addmm", "mm", "bmm", "baddbmm", "addbmm", "matmul", "linear", "einsum", "dot"),
    "attention_softmax": ("softmax", "scaled_dot_product", "_safe_softmax", "flash_attention"),
    "reductions": ("max", "amax", "mean", "sum", "scatter", "gather", "index"),
    "norm": ("layer_norm", "native_layer_norm", "batch_norm", "rms_norm"),
    "elementwise": (
        "add",
        "mul",
        "sub",
        "div",
        "where",
        "relu",
        "gelu",
        "threshold",
        "masked_fill",
        "fill",
        "copy",
        "clone",
        "cat",
        "stack",
        "zero",
        "exp",
        "log",
        "sqrt",
        "clamp",
        "neg",
        "abs",
        "pow",
        "fused_adam",
        "sgd",
        "foreach",
        "lerp",
        "sign",
        "eq",
        "ne",
        "gt",
        "lt",
        "ge",
        "le",
        "logical",
        "bitwise",
        "any",
        "all",
        "expand",
        "empty",
        "ones",
        "zeros",
        "full",
        "resize",
    ),
}
"""Profiler op names (``aten::NAME``, backward ops included by their stem) by category; the first
category whose stem starts the name wins, and ops named nowhere count as ``other``."""


def op_category(name: str) -> str:
    """The category of a profiler op name (``aten::addmm`` -> ``linear``)."""
    stem = name.split("::")[-1].lstrip("_").lower()
    for category, stems in CATEGORIES.items():
        if any(stem.startswith(s) for s in stems):
            return category
    return "other"


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


class Runner:
    """One model and one batch; ``step()`` runs a training step (or an inference pass)."""

    def __init__(
        self, preset: str | ModelConfig, batch: Batch, device: torch.device, *, train: bool
    ) -> None:
        torch.manual_seed(0)
        if isinstance(preset, str):
            preset = model_preset(preset, goal_enabled=False)
        self.model = GolferModel(preset).to(device)
        self.model.train(train)
        self.batch = batch
        self.device = device
        self.train = train
        self.optimiser = torch.optim.SGD(self.model.parameters(), lr=1e-6)
        self.saved: dict[int, int] = {}
        self.best_s = float("inf")
        self.peak_bytes = 0

    def _pack(self, t: torch.Tensor) -> torch.Tensor:
        storage = t.untyped_storage()
        self.saved[storage.data_ptr()] = storage.nbytes()
        return t

    def _run(self) -> None:
        if not self.train:
            with torch.inference_mode():
                self.model(self.batch)
            return
        self.optimiser.zero_grad(set_to_none=True)
        with torch.autograd.graph.saved_tensors_hooks(self._pack, lambda t: t):
            loss = golfer_loss(self.model(self.batch), self.batch).total
        loss.backward()
        self.optimiser.step()

    def flops(self) -> int:
        """Floating-point operations of one step (matmuls and attention; load-independent)."""
        with FlopCounterMode(display=False) as counter:
            self._run()
        return int(counter.get_total_flops())

    def step(self, *, timed: bool = True) -> None:
        self.saved.clear()
        _sync(self.device)
        if self.device.type == "cuda":
            torch.cuda.reset_peak_memory_stats(self.device)
            base = torch.cuda.memory_allocated(self.device)
        start = time.perf_counter()
        self._run()
        _sync(self.device)
        elapsed = time.perf_counter() - start
        if not timed:
            return
        self.best_s = min(self.best_s, elapsed)
        if self.device.type == "cuda":
            peak = torch.cuda.max_memory_allocated(self.device) - base
        else:
            peak = sum(self.saved.values())
        self.peak_bytes = max(self.peak_bytes, peak)


def profile_step(runner: Runner) -> dict[str, float]:
    """Seconds of CPU self time per op category (:func:`op_category`) in one step of ``runner``."""
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        runner.step(timed=False)
    totals: dict[str, float] = {}
    for event in prof.key_averages():
        category = op_category(event.key)
        totals[category] = totals.get(category, 0.0) + event.self_cpu_time_total / 1e6
    return totals


def _alternate(runners: list[Runner], warmup: int, repeats: int) -> None:
    for _ in range(warmup):
        for runner in runners:
            runner.step(timed=False)
    for _ in range(repeats):
        for runner in runners:
            runner.step()


def _profile_figures(
    mnm: Runner, attention: Runner, p: int, log: Callable[[str], None]
) -> dict[str, Any]:
    """Each model's step time by op category at ``p`` polylines, and the speedup bound."""
    shares = {"mnm": profile_step(mnm), "attention": profile_step(attention)}
    out: dict[str, Any] = {}
    for name, seconds in shares.items():
        total = sum(seconds.values())
        out[f"profile_share_{name}_P{p}"] = {k: v / total for k, v in sorted(seconds.items())}
        log(
            f"P={p:5d} {name:9s} self time by category: "
            + ", ".join(f"{k} {100 * v / total:.0f}%" for k, v in sorted(seconds.items()))
        )
    # Profiled steps run slower than timed ones; the ratio uses the profiled times of both.
    out[f"speedup_bound_P{p}"] = sum(shares["attention"].values()) / shares["mnm"]["linear"]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="small preset, small batches")
    parser.add_argument("--device", default="auto", help="auto (CUDA if available), cpu, cuda[:i]")
    parser.add_argument(
        "--preset", default=None, help="MnM preset (default: small if --quick, else base)"
    )
    parser.add_argument("--batch-size", type=int, default=None, help="training samples per step")
    parser.add_argument("--points", type=int, default=None, help="points per polyline (V)")
    parser.add_argument("--repeats", type=int, default=None, help="timed steps per model")
    parser.add_argument(
        "--threads",
        type=int,
        default=None,
        help="torch CPU threads (default: 1 on CPU, where other processes' load makes more threads "
        "wait on each other; torch's default on GPU)",
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="also write the results there (stamped JSON)"
    )
    args = parser.parse_args(argv)

    device = torch.device(
        ("cuda" if torch.cuda.is_available() else "cpu") if args.device == "auto" else args.device
    )
    on_gpu = device.type == "cuda"
    threads = args.threads if args.threads is not None else (0 if on_gpu else 1)
    if threads > 0:
        torch.set_num_threads(threads)
    preset = args.preset or ("small" if args.quick else "base")
    baseline = f"{preset}_attention"
    batch_size = args.batch_size or (2 if args.quick else (32 if on_gpu else 4))
    points = args.points or (10 if args.quick else 20)
    repeats = args.repeats or (2 if args.quick else (20 if on_gpu else 3))
    warmup = 1 if args.quick or not on_gpu else 3

    result: dict[str, Any] = {
        "bench": "model_speed",
        "device": torch.cuda.get_device_name(device)
        if on_gpu
        else f"cpu x{torch.get_num_threads()} threads ({platform.machine()})",
        "torch": torch.__version__,
        "preset": preset,
        "baseline": baseline,
        "batch_size": batch_size,
        "agents": NUM_AGENTS,
        "points_per_polyline": points,
        "repeats": repeats,
        "quick": args.quick,
        "memory_kind": "cuda_max_allocated" if on_gpu else "cpu_saved_activations",
    }

    def make_batch(b: int, p: int) -> Batch:
        gen = torch.Generator().manual_seed(p)
        return random_batch(b, NUM_AGENTS, p, points, generator=gen, device=device, full=True)

    log: Callable[[str], None] = lambda text: print(text, file=sys.stderr)  # noqa: E731
    for p in POLYLINES:
        batch = make_batch(batch_size, p)
        mnm, attention = (Runner(name, batch, device, train=True) for name in (preset, baseline))
        _alternate([mnm, attention], warmup, repeats)
        for name, runner in (("mnm", mnm), ("attention", attention)):
            result[f"samples_per_s_{name}_P{p}"] = batch_size / runner.best_s
            result[f"peak_mem_mb_{name}_P{p}"] = runner.peak_bytes / 2**20
            log(
                f"P={p:5d} {name:9s} {batch_size / runner.best_s:9.2f} samples/s "
                f"peak {runner.peak_bytes / 2**20:9.1f} MiB"
            )
        result[f"speedup_vs_attention_P{p}"] = attention.best_s / mnm.best_s
        flops = {name: r.flops() for name, r in (("mnm", mnm), ("attention", attention))}
        result[f"gflop_per_step_mnm_P{p}"] = flops["mnm"] / 1e9
        result[f"gflop_per_step_attention_P{p}"] = flops["attention"] / 1e9
        result[f"flop_ratio_attention_over_mnm_P{p}"] = flops["attention"] / max(flops["mnm"], 1)
        result[f"memory_ratio_attention_over_mnm_P{p}"] = attention.peak_bytes / max(
            mnm.peak_bytes, 1
        )
        result["params_mnm"] = count_parameters(mnm.model)
        result["params_attention"] = count_parameters(attention.model)
        if p == POLYLINES[-1]:
            result.update(_profile_figures(mnm, attention, p, log))
        del mnm, attention, batch
        if on_gpu:
            torch.cuda.empty_cache()

    batch = make_batch(LATENCY_TARGETS, LATENCY_POLYLINES)
    mnm, attention = (Runner(name, batch, device, train=False) for name in (preset, baseline))
    _alternate([mnm, attention], warmup + 1, max(repeats, 5))
    result["latency_ms_8_targets"] = 1000.0 * mnm.best_s
    result["latency_ms_8_targets_attention"] = 1000.0 * attention.best_s
    result["latency_polylines"] = LATENCY_POLYLINES
    log(
        f"latency 8 targets, P={LATENCY_POLYLINES}: mnm {1000 * mnm.best_s:.1f} ms, attention {1000 * attention.best_s:.1f} ms"
    )
    if args.out is not None:
        args.out.write_text(json.dumps({**stamp(), **result}, indent=1) + "\n")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
