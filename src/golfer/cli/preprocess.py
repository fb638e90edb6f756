"""``golfer preprocess``: scenario files to a sharded, memory-mapped sample cache."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from golfer.constants import SPLITS

HELP = "turn scenario files into a compact sample cache for training"
DESCRIPTION = """\
Build agent-centric samples (one per target agent) from WOMD-format scenario files and write
them to a sharded cache: one shard per input file, fp16 point tokens, memory-mapped at
training time. Rerunning the same command skips finished shards after checking them (sizes,
checksums, finite values); a damaged shard, or one of an input whose content changed, is rebuilt.
A corrupt record or an invalid scenario stops the run, naming file and record, unless
--skip-corrupt is given: then each is skipped and listed.

The feature sizes come from --config and --set overrides; training, prediction and this cache
must agree, so give the --config you train with: a preset name (demo, womd_8gpu) or the training
YAML (its `features:` section). Without --config the FeatureConfig defaults (those of womd_8gpu)
apply, which the demo's model does not accept.

Examples:
  golfer preprocess --data 'sim/training/*' --out cache/train --config demo --all-agents
  golfer preprocess --data 'womd/training/*.tfrecord*' --out cache/train --workers 8 --all-agents
  golfer preprocess --data 'womd/validation/*' --out cache/val --split validation
  # Slurm array: each task takes every 16th file, all write into the same cache
  golfer preprocess --data 'womd/training/*' --out cache/train \\
      --num-shards 16 --shard-index $SLURM_ARRAY_TASK_ID
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True, help="scenario TFRecord file, directory or glob")
    parser.add_argument("--out", required=True, help="cache directory (created or resumed)")
    parser.add_argument(
        "--workers",
        type=int,
        default=min(8, os.cpu_count() or 1),
        help="processes (default: CPUs, at most 8)",
    )
    parser.add_argument(
        "--num-shards", type=int, default=1, help="split the files between N machines"
    )
    parser.add_argument("--shard-index", type=int, default=0, help="this machine's share, 0..N-1")
    parser.add_argument(
        "--split",
        choices=SPLITS,
        default="training",
        help="dataset split (recorded in the cache; testing has no futures)",
    )
    parser.add_argument(
        "--all-agents",
        action="store_true",
        help="training: also every agent valid now with enough future, not only tracks_to_predict",
    )
    parser.add_argument(
        "--config",
        help="the features of a training config: a preset name (demo, womd_8gpu), a config YAML "
        "(its features: section) or a FeatureConfig YAML; default: FeatureConfig's defaults",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="feature config override, e.g. max_agents=32 (features.max_agents=32, as in train, works too)",
    )
    parser.add_argument(
        "--skip-corrupt",
        action="store_true",
        help="skip corrupt records and invalid scenarios (each named in the summary) instead of "
        "stopping at the first",
    )
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON line")
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (default: a bar on a terminal, else a line every 10 s)",
    )


def run(args: argparse.Namespace) -> int:
    from golfer.config import from_dict, load_yaml, merge_overrides, to_dict
    from golfer.data import FeatureConfig, preprocess
    from golfer.experiment.config import PRESET_NAMES, experiment_preset

    data: dict[str, object] = {}
    if args.config and not Path(args.config).is_file() and args.config in PRESET_NAMES:
        data = to_dict(experiment_preset(args.config).features)
    elif args.config:
        loaded = load_yaml(args.config)
        section = loaded.get("features", loaded)
        if not isinstance(section, dict):
            from golfer.errors import ConfigError

            raise ConfigError(f"{args.config}: features must be a mapping")
        data = section
    # The same dotted keys as for `golfer train` are accepted: features.max_agents=32.
    overrides = [text.removeprefix("features.") for text in args.set]
    config = from_dict(FeatureConfig, merge_overrides(data, overrides))
    summary = preprocess(
        args.data,
        args.out,
        config,
        split=args.split,
        all_agents=args.all_agents,
        workers=args.workers,
        num_shards=args.num_shards,
        shard_index=args.shard_index,
        progress=not args.no_progress,
        skip_corrupt=args.skip_corrupt,
    )
    if args.json:
        print(json.dumps(summary.to_dict()))
    else:
        print(summary.format())
    return 0
