"""``golfer train``: train the Golfer model from a config, on one CPU/GPU or many under torchrun."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from golfer.cli.options import add_device_argument

HELP = "train the Golfer model (one process, or many GPUs/machines under torchrun)"
DESCRIPTION = """\
Train the Golfer model on a cache written by `golfer preprocess`.

  golfer train --config configs/demo.yaml train.train_cache=CACHE --out RUN
  golfer train --resume RUN                    # continue a stopped run where it stopped
  torchrun --nproc-per-node 8 -m golfer train --config configs/womd_8gpu.yaml --out RUN

CONFIG is a YAML file (sections features, model, train; see docs/training.md) or a preset name
(demo, womd_8gpu). key=value arguments override it (e.g. train.lr=1e-3 model.hidden_dim=64).
RUN receives config.yaml, checkpoints/last.pt and best.pt, metrics.jsonl, summary.json and tb/
(TensorBoard). Ctrl-C writes a checkpoint and exits; --resume continues exactly from it.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", help="YAML config file or preset name (demo, womd_8gpu)")
    parser.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides")
    parser.add_argument("--out", type=Path, help="run directory (new, or the one to resume)")
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="RUN_DIR",
        help="continue the run in RUN_DIR from checkpoints/last.pt (config from RUN_DIR/config.yaml "
        "unless --config is given; overrides still apply)",
    )
    add_device_argument(parser, "training runs")
    parser.add_argument(
        "--stop-after-step",
        type=int,
        metavar="N",
        help="end this invocation after global step N with a checkpoint (for time-limited jobs); "
        "the schedule still spans the whole run",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (default: a bar on a terminal, else a line every 10 s)",
    )


def run(args: argparse.Namespace) -> int:
    from golfer.errors import ConfigError
    from golfer.train import load_experiment_config, train

    if args.resume is not None:
        run_dir = args.resume
        if args.out is not None and args.out.resolve() != args.resume.resolve():
            raise ConfigError("--out and --resume name different directories; give only --resume")
        source = args.config if args.config else run_dir / "config.yaml"
        if not args.config and not Path(source).is_file():
            raise ConfigError(f"{run_dir}: no config.yaml to resume from (is it a golfer run?)")
    else:
        if args.config is None or args.out is None:
            raise ConfigError("give --config CONFIG and --out RUN_DIR (or --resume RUN_DIR)")
        run_dir = args.out
        source = args.config
    config = load_experiment_config(source, args.overrides)
    summary = train(
        config,
        run_dir,
        resume=args.resume is not None,
        device=args.device,
        stop_after_step=args.stop_after_step,
        progress=not args.no_progress,
    )
    if int(os.environ.get("RANK", "0")) == 0:
        print(json.dumps(summary.to_dict()))
    if summary.stop_reason == "signal":
        print("golfer train: interrupted; continue with --resume", run_dir, file=sys.stderr)
        return 130
    return 0
