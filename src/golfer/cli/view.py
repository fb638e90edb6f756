"""``golfer view``: the web viewer, one self-contained HTML file."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from golfer.predictions import Predictions

HELP = "write the interactive web viewer of scenarios and predictions (one HTML file)"
DESCRIPTION = """\
Write one self-contained HTML file (script and data inside; open it in any browser, no server,
no network) that shows each scenario: the map with lanes, road lines and edges, crosswalks, stop
signs and the traffic-signal states of every step; agents as oriented boxes by type; history;
the targets' ground truth; and for each --predictions file the K modes of every target, in one
hue family per target, darker and thicker the likelier, one line style per file.

In the page: a time slider and play/pause (space) over the whole scenario, zoom (wheel) and pan
(drag), f or double-click to fit the view to the targets, a scenario list with search, toggles
per layer, per predictions file and per target, and hover details (track id, type, speed, mode
probability, the target's minADE/minFDE per horizon where the data has the future).
Open a scenario directly with FILE.html#scenario=ID (and &track=ID to focus one target).

--predictions takes NAME=PATH (or PATH: the name is the file stem), repeatable, to compare
models, e.g. golfer against the constant-velocity baseline.

examples:
  golfer view --data val.tfrecord --predictions preds.npz --out viewer.html
  golfer view --data 'val/*.tfrecord' --predictions golfer=a.npz --predictions cv=cv.npz \\
      --max-scenarios 20 --out viewer.html
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from golfer.cli.viz import add_selection_arguments

    parser.add_argument("--data", required=True, metavar="GLOB", help="scenario TFRecord file(s)")
    parser.add_argument(
        "--predictions",
        action="append",
        default=[],
        metavar="[NAME=]PATH",
        help="predictions .npz to show (repeatable)",
    )
    parser.add_argument("--out", required=True, metavar="HTML", help="output file")
    add_selection_arguments(
        parser, 50, "at most this many scenarios (default 50; the data travels inside the page)"
    )
    parser.add_argument("--title", default="golfer viewer", help="page title")


def named_predictions(specs: list[str]) -> dict[str, Predictions]:
    """{name: Predictions} of ``NAME=PATH`` or ``PATH`` specs (name: the file stem)."""
    from pathlib import Path

    from golfer.errors import DataError
    from golfer.predictions import Predictions

    out: dict[str, Predictions] = {}
    for spec in specs:
        name, sep, path = spec.partition("=")
        if not sep:
            name, path = Path(spec).stem, spec
        if name in out:
            raise DataError(f"--predictions: the name {name!r} is given twice (use NAME=PATH)")
        out[name] = Predictions.load(path)
    return out


def run(args: argparse.Namespace) -> int:
    from golfer.errors import DataError
    from golfer.io import read_scenarios
    from golfer.viz.viewer import write_viewer

    if args.max_scenarios < 1:
        raise DataError("--max-scenarios must be >= 1")
    path = write_viewer(
        args.out,
        read_scenarios(args.data),
        named_predictions(args.predictions),
        scenario_ids=args.scenario_id,
        max_scenarios=args.max_scenarios,
        title=args.title,
    )
    size_mb = path.stat().st_size / 1e6
    print(f"wrote {path} ({size_mb:.1f} MB)")
    return 0
