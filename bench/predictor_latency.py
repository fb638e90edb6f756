"""Latency of ``golfer.Predictor`` on one scenario of 8 targets, against the calls it replaces.

One real WOMD scenario (``../shared/womd/womd_scenario_input.tfrecord``, 257 tracks) with its
``tracks_to_predict`` set to 8 agents valid at the current step is predicted again and again:

- ``predictor``: ``Predictor.from_run(RUN).predict(scenario)`` (features, model, world frame,
  modes sorted by score), for the ``demo`` model and (not with ``--quick``) the ``womd_8gpu``
  (``base``) model;
- ``three_calls`` (the baseline, same run, same model): ``iter_scenario_batches`` +
  ``predict_batches`` + ``sorted_by_score``, what a user wrote before the Predictor existed;
- ``ensemble_2``: ``Predictor.from_runs([a, b])`` of two demo models (k-means into 6 modes);
- ``constant_velocity``: ``Predictor.constant_velocity()``.

Models are freshly initialised (latency does not depend on the weights' values) and saved as run
directories, so loading goes through the same path as a trained run. Each figure is the median
(and 90th percentile) over repeats after warm-up, in milliseconds.

Usage: ``python bench/predictor_latency.py [--quick] [--device cpu|cuda] [--out FILE]``; the
last line is one JSON object; ``--out`` also writes it, stamped with commit, machine and command.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from golfer import Predictor
from golfer.atomic import atomic_write_text
from golfer.config import to_dict
from golfer.data import iter_scenario_batches
from golfer.experiment import experiment_preset, save_checkpoint
from golfer.experiment.checkpoint import checkpoint_dir
from golfer.io import read_scenarios
from golfer.model import GolferModel
from golfer.predict.inference import predict_batches
from golfer.scenario import Scenario

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DATA = REPO.parent / "shared" / "womd" / "womd_scenario_input.tfrecord"
NUM_TARGETS = 8


def eight_targets(scenario: Scenario) -> Scenario:
    """``scenario`` with the first 8 tracks valid at the current step and at the last step as
    its targets (the benchmark's most targets per scenario)."""
    tracks, cur = scenario.tracks, scenario.current_time_index
    ok = np.flatnonzero(tracks.valid[:, cur] & tracks.valid[:, -1])
    if len(ok) < NUM_TARGETS:
        raise SystemExit(f"{scenario.scenario_id}: fewer than {NUM_TARGETS} usable tracks")
    return dataclasses.replace(
        scenario,
        tracks_to_predict=ok[:NUM_TARGETS].astype(scenario.tracks_to_predict.dtype),
        tracks_to_predict_difficulty=np.zeros(
            NUM_TARGETS, scenario.tracks_to_predict_difficulty.dtype
        ),
    )


def fresh_run(root: Path, preset: str, seed: int) -> Path:
    config = experiment_preset(preset)
    torch.manual_seed(seed)
    model = GolferModel(config.model)
    run = root / f"{preset}-{seed}"
    save_checkpoint(
        checkpoint_dir(run) / "last.pt",
        {"config": to_dict(config), "step": 0, "model": model.state_dict()},
    )
    return run


def timed(fn: Callable[[], Any], warmup: int, repeats: int) -> dict[str, float]:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        if torch.cuda.is_available():
            torch.cuda.synchronize()
        times.append((time.perf_counter() - t0) * 1e3)
    times.sort()
    return {
        "p50_ms": round(statistics.median(times), 2),
        "p90_ms": round(times[min(len(times) - 1, int(0.9 * len(times)))], 2),
        "repeats": repeats,
    }


def _commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True
        )
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=REPO, capture_output=True)
        return out.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except OSError:
        return "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (< 1 minute)")
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="a scenario file")
    parser.add_argument("--device", choices=("cpu", "cuda"), default="cpu")
    parser.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch CPU threads (default 1: on a shared 2-core machine it is faster and steadier "
        "than 2; 0 keeps torch's default)",
    )
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    warmup, repeats = (1, 5) if args.quick else (3, 30)
    presets = ("demo",) if args.quick else ("demo", "womd_8gpu")
    scenario = eight_targets(next(iter(read_scenarios(args.data))))

    figures: dict[str, Any] = {"bench": "predictor_latency", "targets": NUM_TARGETS}
    with tempfile.TemporaryDirectory(prefix="golfer-bench-") as tmp:
        root = Path(tmp)
        for preset in presets:
            predictor = Predictor.from_run(fresh_run(root, preset, 0), device=args.device)
            model = predictor.checkpoints[0].model
            features = predictor.checkpoints[0].config.features
            p = predictor.predict(scenario)
            assert p.num_targets == NUM_TARGETS and p.num_modes == 6

            def three_calls(model: Any = model, features: Any = features) -> Any:
                batches = iter_scenario_batches([scenario], features, 64)
                return predict_batches(model, batches, args.device).sorted_by_score()

            figures[preset] = {
                "parameters": sum(q.numel() for q in model.parameters()),
                "predictor": timed(lambda pr=predictor: pr.predict(scenario), warmup, repeats),
                "three_calls": timed(three_calls, warmup, repeats),
            }
            f = figures[preset]
            f["overhead_ratio"] = round(f["predictor"]["p50_ms"] / f["three_calls"]["p50_ms"], 3)
            print(
                f"{preset}: Predictor {f['predictor']['p50_ms']} ms, three calls "
                f"{f['three_calls']['p50_ms']} ms (p50, {NUM_TARGETS} targets)",
                file=sys.stderr,
            )
        runs = [fresh_run(root, "demo", s) for s in (1, 2)]
        ensemble = Predictor.from_runs(runs, device=args.device)
        figures["ensemble_2_demo"] = timed(lambda: ensemble.predict(scenario), warmup, repeats)
    cv = Predictor.constant_velocity()
    figures["constant_velocity"] = timed(lambda: cv.predict(scenario), warmup, repeats)
    figures.update(
        device=args.device,
        torch_threads=torch.get_num_threads(),
        load_average_1min=round(os.getloadavg()[0], 2),
        machine=f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs"
        + (f", {torch.cuda.get_device_name(0)}" if args.device == "cuda" else ""),
        torch=torch.__version__,
    )
    if args.out is not None:
        stamped = {
            **figures,
            "commit": _commit(),
            "command": "python " + " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]),
            "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        atomic_write_text(args.out, json.dumps(stamped, indent=2) + "\n")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
