"""``golfer evaluate``: the WOMD challenge metrics of a predictions file."""

from __future__ import annotations

import argparse
import json
import sys

HELP = "compute the WOMD challenge metrics (soft mAP, mAP, minADE, ...) of predictions"
DESCRIPTION = """\
Evaluate a predictions file against the ground truth of scenario files (training or validation
split: the testing split has no future) with the challenge metrics: minADE, minFDE, miss rate,
overlap rate, mAP and soft mAP per object type and horizon (3/5/8 s), and the leaderboard
averages. Modes are ranked by score; the first 6 count.

Required targets without predictions are an error listing them (--allow-missing skips them).

examples:
  golfer evaluate --predictions preds.npz --data 'sim/validation/*.tfrecord'
  golfer evaluate --predictions preds.npz --data val.tfrecord --json > metrics.json
  golfer evaluate --predictions preds.npz --data val.tfrecord --per-target targets.csv

--per-target writes one CSV row per evaluated target: scenario_id, track_id, object_type,
trajectory_type, then per horizon min_ade, min_fde, miss, overlap, best_mode (the mode closest to
the ground truth at that horizon) and best_mode_probability, then every mode's probability.
Its per-type means equal the table's minADE, minFDE, miss and overlap rates.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--predictions", required=True, help="predictions .npz (golfer predict)")
    parser.add_argument("--data", required=True, metavar="GLOB", help="scenario TFRecord file(s)")
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object instead of tables"
    )
    parser.add_argument(
        "--allow-missing",
        action="store_true",
        help="skip required targets without predictions (counted) instead of failing",
    )
    parser.add_argument(
        "--per-target", default=None, metavar="CSV", help="also write per-target results (CSV)"
    )


def run(args: argparse.Namespace) -> int:
    from golfer.constants import MAX_TRAJECTORIES
    from golfer.io import read_scenarios
    from golfer.metrics import evaluate_predictions
    from golfer.predictions import Predictions

    predictions = Predictions.load(args.predictions).sorted_by_score(MAX_TRAJECTORIES)
    result = evaluate_predictions(
        predictions,
        read_scenarios(args.data),
        allow_missing=args.allow_missing,
        progress=sys.stderr.isatty() and not args.json,
        per_target=args.per_target is not None,
    )
    if result.targets is not None:
        result.targets.write_csv(args.per_target)
        print(f"wrote {result.targets.num_targets} targets to {args.per_target}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(result.format_table())
    return 0
