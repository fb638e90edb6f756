"""Short recipe-exploration cells on a fixed subset of the quality benchmark's data.

One cell = the ``demo`` experiment with ``key=value`` overrides, trained for ``--steps`` on the
first ``--train-shards`` training shards of ``--data`` (default ``bench/data/quality/full``: run
``bench/quality.py`` once to simulate it, or ``--simulate`` a small set of its own) and
evaluated on its first ``--val-shards`` validation shards, seed 0.
Single short runs: for choosing what to measure properly with ``bench/quality.py``, not for
quoting as results.

    python bench/quality_explore.py NAME [--steps 300] [key=value ...]
    python bench/quality_explore.py cv --baseline
    python bench/quality_explore.py --simulate 300,60 --data bench/data/quality/explore_src

Prints one JSON object and appends it, stamped with the commit, the date, the data's stamp
and the load, to ``bench/results/quality_explore.jsonl`` (``bench/quality.py --render`` lists
the rows of the current simulator in ``docs/quality.md``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import quality

EXPLORE_RESULTS = quality.REPO / "bench" / "results" / "quality_explore.jsonl"


def _subset(root: Path, out: Path, train_shards: int, val_shards: int) -> Path:
    for folder, n in (("train", train_shards), ("val", val_shards)):
        (out / folder).mkdir(parents=True, exist_ok=True)
        for shard in sorted((root / folder).glob("*.tfrecord-*"))[:n]:
            link = out / folder / shard.name
            if not link.is_symlink():
                link.symlink_to(shard.resolve())
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("name", nargs="?", default="")
    parser.add_argument("overrides", nargs="*", help="experiment key=value overrides")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--train-shards", type=int, default=10)
    parser.add_argument("--val-shards", type=int, default=5)
    parser.add_argument("--baseline", action="store_true", help="constant velocity instead")
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument(
        "--data", type=Path, default=quality.DATA_DIR / "full", help="simulated data folder"
    )
    parser.add_argument(
        "--simulate",
        metavar="TRAIN,VAL",
        help="only simulate TRAIN training and VAL validation scenarios into --data",
    )
    args = parser.parse_intermixed_args()
    if args.simulate:
        n_train, n_val = (int(x) for x in args.simulate.split(","))
        spec = quality.DataSpec(train_scenarios=n_train, val_scenarios=n_val, seed=2000)
        print(quality.prepare_data(args.data, spec, 2, print))
        return 0
    if not args.name:
        parser.error("a cell NAME is needed (or --simulate)")

    from golfer.config import to_dict
    from golfer.experiment import experiment_from_dict, experiment_preset

    root = _subset(
        args.data,
        quality.DATA_DIR / f"explore-{args.data.name}-{args.train_shards}-{args.val_shards}",
        args.train_shards,
        args.val_shards,
    )

    def build() -> object:
        return experiment_from_dict(to_dict(experiment_preset("demo")), args.overrides)

    variant = quality.Variant(args.name, " ".join(args.overrides), None if args.baseline else build)
    m = quality.run_cell(
        variant,
        args.seed,
        root,
        1,
        quality.DATA_DIR / "explore-runs" / args.name,
        max_steps=args.steps,
    )
    stamp = json.loads((args.data / "stamp.json").read_text())
    row = {
        "commit": quality._git_commit(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "data": stamp["key"],
        "simulator": stamp["simulator"],
        "data_spec": stamp["spec"],
        "load_average_1m": m["load_average_1m"],
        "name": args.name,
        "steps": args.steps,
        "seed": args.seed,
        "overrides": args.overrides,
        **{
            k: m.get(k)
            for k in (
                *quality.METRIC_KEYS,
                "train_wall_s",
                "train_cpu_s",
                "loss_spikes",
                "loss_spikes_abs_median",
                "max_loss_after_warmup",
                "final_loss",
            )
        },
        "by_type": m["by_type"],
        "by_time": m["by_time"],
    }
    EXPLORE_RESULTS.parent.mkdir(parents=True, exist_ok=True)
    with open(EXPLORE_RESULTS, "a") as f:
        f.write(json.dumps(row) + "\n")
    print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
