"""``golfer viz``: pictures of scenarios and predictions."""

from __future__ import annotations

import argparse

HELP = "draw scenarios and predictions (PNG per scenario, GIF on request)"
DESCRIPTION = """\
Draw each scenario around its targets: lanes, road lines and edges, crosswalks, stop signs,
signal states at the current step, agents as oriented boxes, history, ground truth, and with
--predictions the predicted modes, each target's in its own hue family (darker and thicker =
likelier). The view is sized to the targets and their likely modes (probability >= 0.1); the
legend is beside the map. One PNG per scenario in DIR (named after the scenario id); --gif adds
an animation over the scenario's steps in which agents, ground truth and predicted positions move.
Needs matplotlib and Pillow: pip install 'golfer[viz]'. For an interactive view, see golfer view.

examples:
  golfer viz --data val.tfrecord --predictions preds.npz --out pictures --max-scenarios 10
  golfer viz --data val.tfrecord --scenario-id 637f20cafde22ff8 --gif --out pictures
"""


def add_selection_arguments(
    parser: argparse.ArgumentParser, max_default: int | None, max_help: str
) -> None:
    """``--scenario-id`` (repeatable) and ``--max-scenarios`` (shared with ``golfer view``)."""
    parser.add_argument(
        "--scenario-id",
        action="append",
        default=None,
        metavar="ID",
        help="only this scenario (repeatable)",
    )
    parser.add_argument("--max-scenarios", type=int, default=max_default, help=max_help)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True, metavar="GLOB", help="scenario TFRecord file(s)")
    parser.add_argument("--predictions", default=None, help="predictions .npz to draw")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    add_selection_arguments(parser, None, "at most this many scenarios")
    parser.add_argument(
        "--gif", action="store_true", help="also write an animated GIF per scenario"
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (default: a bar on a terminal, else a line every 10 s)",
    )


def run(args: argparse.Namespace) -> int:
    from golfer.errors import DataError
    from golfer.io import read_scenarios
    from golfer.predictions import Predictions
    from golfer.viz.pictures import render_scenarios

    if args.max_scenarios is not None and args.max_scenarios < 1:
        raise DataError("--max-scenarios must be >= 1")
    predictions = Predictions.load(args.predictions) if args.predictions else None
    written = render_scenarios(
        read_scenarios(args.data),
        args.out,
        predictions,
        scenario_ids=args.scenario_id,
        max_scenarios=args.max_scenarios,
        gif=args.gif,
        progress=not args.no_progress,
    )
    print(f"wrote {len(written)} files to {args.out}")
    return 0
