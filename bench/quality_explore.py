"""Short recipe-exploration cells on a fixed subset of the quality benchmark's data.

One cell = the ``demo`` experiment with ``key=value`` overrides, trained for ``--steps`` on the
first ``--train-shards`` training shards of ``bench/data/quality/full`` (run ``bench/quality.py``
once to simulate them) and evaluated on its first ``--val-shards`` validation shards, seed 0.
Single short runs: for choosing what to measure properly with ``bench/quality.py``, not for
quoting as results.

    python bench/quality_explore.py NAME [--steps 300] [key=value ...]
    python bench/quality_explore.py cv --baseline

Prints one JSON object and appends it to ``bench/data/quality/explore.jsonl``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import quality


def _subset(root: Path, out: Path, train_shards: int, val_shards: int) -> Path:
    for folder, n in (("train", train_shards), ("val", val_shards)):
        (out / folder).mkdir(parents=True, exist_ok=True)
        for shard in sorted((root / folder).glob("*.tfrecord-*"))[:n]:
            link = out / folder / shard.name
            if not link.exists():
                link.symlink_to(shard)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("name")
    parser.add_argument("overrides", nargs="*", help="experiment key=value overrides")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--train-shards", type=int, default=10)
    parser.add_argument("--val-shards", type=int, default=5)
    parser.add_argument("--baseline", action="store_true", help="constant velocity instead")
    args = parser.parse_args()

    from golfer.config import to_dict
    from golfer.experiment import experiment_from_dict, experiment_preset

    full = quality.DATA_DIR / "full"
    root = _subset(
        full,
        quality.DATA_DIR / f"explore-{args.train_shards}-{args.val_shards}",
        args.train_shards,
        args.val_shards,
    )

    def build() -> object:
        return experiment_from_dict(to_dict(experiment_preset("demo")), args.overrides)

    variant = quality.Variant(args.name, " ".join(args.overrides), None if args.baseline else build)
    m = quality.run_cell(
        variant, 0, root, 1, quality.DATA_DIR / "explore-runs" / args.name, max_steps=args.steps
    )
    row = {
        "name": args.name,
        "steps": args.steps,
        "overrides": args.overrides,
        **{k: m[k] for k in (*quality.METRIC_KEYS, "train_wall_s", "loss_spikes")},
        "by_type": m["by_type"],
        "by_time": m["by_time"],
    }
    with open(quality.DATA_DIR / "explore.jsonl", "a") as f:
        f.write(json.dumps(row) + "\n")
    print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
