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

--predictions takes NAME=PATH (or PATH: the name is the file stem) and may be repeated to compare
runs side by side: the tables follow one another, --json prints {NAME: {...}}.

--report DIR writes the HTML evaluation report to DIR/index.html: the leaderboard of every file
side by side, every metric by type and horizon, per-target minADE/minFDE distributions, the
calibration of mode probabilities, the worst targets with thumbnails linking into DIR/viewer.html
(the web viewer, see golfer view), provenance; beside it targets_NAME.csv and metrics.json.

  golfer evaluate --predictions golfer=preds.npz --predictions cv=baseline.npz \
      --data 'val/*.tfrecord' --report report
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--predictions",
        required=True,
        action="append",
        metavar="[NAME=]PATH",
        help="predictions .npz (golfer predict); repeatable",
    )
    parser.add_argument("--data", required=True, metavar="GLOB", help="scenario TFRecord file(s)")
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object instead of tables"
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (default: a bar on a terminal, else a line every 10 s)",
    )
    parser.add_argument(
        "--allow-missing",
        action="store_true",
        help="skip required targets without predictions (counted) instead of failing",
    )
    parser.add_argument(
        "--per-target", default=None, metavar="CSV", help="also write per-target results (CSV)"
    )
    parser.add_argument(
        "--report", default=None, metavar="DIR", help="also write the HTML report (and viewer) here"
    )
    parser.add_argument(
        "--worst", type=int, default=12, help="worst targets listed in the report (default 12)"
    )


def run(args: argparse.Namespace) -> int:
    from golfer.cli.view import named_predictions
    from golfer.errors import DataError
    from golfer.io import read_scenarios
    from golfer.metrics import evaluate_predictions

    named = named_predictions(args.predictions)
    if args.per_target and len(named) > 1:
        raise DataError("--per-target takes one predictions file; with several, use --report")
    want_rows = args.per_target is not None or args.report is not None
    results = {}
    for name, predictions in named.items():
        results[name] = evaluate_predictions(
            predictions.challenge_modes(),
            read_scenarios(args.data),
            allow_missing=args.allow_missing,
            progress=not args.no_progress,
            per_target=want_rows,
        )
    if args.per_target:
        (result,) = results.values()
        assert result.targets is not None
        result.targets.write_csv(args.per_target)
        print(f"wrote {result.targets.num_targets} targets to {args.per_target}", file=sys.stderr)
    if args.report:
        _report(args, named, results)
    if args.json:
        dicts = {name: r.to_dict() for name, r in results.items()}
        print(json.dumps(next(iter(dicts.values())) if len(dicts) == 1 else dicts))
    else:
        for name, result in results.items():
            if len(results) > 1:
                print(f"== {name} ==")
            print(result.format_table())
    return 0


def _report(args: argparse.Namespace, named: dict, results: dict) -> None:
    from golfer.io import expand_paths, read_scenarios
    from golfer.pipeline.report import default_provenance, write_report

    paths = [spec.partition("=")[2] if "=" in spec else spec for spec in args.predictions]
    provenance = default_provenance(expand_paths(args.data), dict(zip(named, paths)))
    specs = " ".join(f"--predictions {spec}" for spec in args.predictions)
    provenance["command"] = f"golfer evaluate {specs} --data '{args.data}' --report {args.report}"
    written = write_report(
        args.report,
        results,
        named,
        lambda: read_scenarios(args.data),
        provenance=provenance,
        num_worst=args.worst,
    )
    print(f"wrote the report {written.index} and the viewer {written.viewer}", file=sys.stderr)
