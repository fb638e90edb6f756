"""``golfer demo``: the whole pipeline end to end on embedded default data."""

from __future__ import annotations

import argparse
from pathlib import Path

from golfer.cli.options import add_device_argument

HELP = "run the whole pipeline end to end on simulated data (simulate ... submit)"
DESCRIPTION = """\
End to end on golfer's embedded default data: simulate WOMD-format scenarios with SUMO
(training, validation, testing) -> preprocess -> train the demo model (configs/demo.yaml) ->
predict the validation split -> evaluate against the constant-velocity baseline -> pictures ->
a challenge submission for the testing split. Prints where everything is.

OUT (default ./golfer-demo) receives metrics.json ({"golfer": ..., "constant_velocity": ...}),
report.md (tables, timings, machine), viz/*.png, submission.tar.gz, and the data, cache, run
and predictions of every stage. --quick runs the same stages on tiny data with a few training
steps (its numbers are not meaningful), for smoke tests. How long each takes, measured, and on
which machine: docs/benchmarks.md.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="tiny data, a few steps: a smoke test")
    parser.add_argument("--out", type=Path, default=Path("golfer-demo"), help="output directory")
    parser.add_argument("--workers", type=int, default=2, help="processes for simulate/preprocess")
    add_device_argument(parser, "training and prediction run")
    parser.add_argument("--seed", type=int, default=0, help="simulation and training seed")
    parser.add_argument("--train-steps", type=int, default=None, help="override the training steps")
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (default: a bar on a terminal, else a line every 10 s)",
    )


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from golfer.pipeline.demo import FULL, QUICK, run_demo

    config = QUICK if args.quick else FULL
    config = replace(config, seed=args.seed)
    if args.train_steps is not None:
        config = replace(config, train_steps=args.train_steps)
    result = run_demo(
        args.out,
        config,
        workers=args.workers,
        device=args.device,
        progress=not args.no_progress,
    )
    g, c = result.metrics["golfer"], result.metrics["constant_velocity"]
    print()
    print(f"{'':20s}{'soft mAP':>10s}{'mAP':>10s}{'minADE':>10s}{'minFDE':>10s}{'miss rate':>11s}")
    for name, m in (("golfer", g), ("constant velocity", c)):
        print(
            f"{name:20s}{m['soft_map']:10.4f}{m['map']:10.4f}{m['min_ade']:10.4f}"
            f"{m['min_fde']:10.4f}{m['miss_rate']:11.4f}"
        )
    print()
    print(f"demo finished in {result.timings_s['total']:.0f} s; everything is in {result.out_dir}/")
    for name in (
        "report",
        "metrics",
        "viz",
        "submission",
        "predictions",
        "checkpoint",
        "tensorboard",
    ):
        print(f"  {name:12s} {result.paths[name]}")
    return 0
