"""The command line the repository's dataset-summary scripts share: ``DATA... [--limit N]``, one
JSON object printed, a file that matches nothing or will not parse named in a one-line error."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable

from golfer.errors import GolferError

Measure = Callable[[list[str], int], dict[str, object]]


def run(doc: str, prog: str, measure: Measure) -> None:
    """Parse the command line (the description is ``doc``'s first paragraph), then print
    ``measure(data, limit)`` as JSON."""
    parser = argparse.ArgumentParser(prog=prog, description=doc.split("\n\n")[0])
    parser.add_argument("data", nargs="+", help="WOMD-format files, directories or globs")
    parser.add_argument("--limit", type=int, default=1000, help="scenarios read at most")
    args = parser.parse_args()
    if args.limit < 1:
        parser.error("--limit must be at least 1")
    try:
        summary = measure(args.data, args.limit)
    except GolferError as exc:
        parser.exit(1, f"{prog}: {exc}\n")
    print(json.dumps(summary))
