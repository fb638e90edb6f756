"""``golfer stats``: dataset statistics of WOMD Scenario files, side by side with distances."""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pathlib import Path

    from golfer.progress import Progress
    from golfer.stats import Dataset, DatasetStats
    from golfer.stats.collect import PartResult

HELP = "dataset statistics of WOMD files; several datasets side by side"
DESCRIPTION = """\
Measure the statistics of one or more datasets of WOMD TFRecords (real or simulated; Scenario
or tf.Example records), streaming record by record over --workers processes:

  scenarios; tracks per scenario (all and by type); valid-step fraction, gaps and validity
  pattern of every track; speed, acceleration, jerk and yaw rate by type (yaw rate only while
  moving >= 1 m/s); targets per scenario and the official trajectory type of every target (the
  classifier of golfer.metrics); nearest-neighbour distance and constant-velocity time to
  collision of the targets at the current step; objects_of_interest; map features by kind and
  per scenario, lane length, map points per km2; signal states and signal lanes per step.

Each DATA is one dataset: a TFRecord file, a directory or a glob (quote it), or several joined
by commas. A tf.Example whose roadgraph fills every slot of its layout may have had its map cut
to fit: it counts in every statistic but the map ones. With two or more datasets, the first is
the reference: each statistic gets the distance of every other dataset to it, the Wasserstein-1 distance in the statistic's unit for
continuous statistics and the Jensen-Shannon distance (base 2, 0..1) for categorical ones.

--chance DRAWS (two or more datasets) also draws DRAWS random samples of the reference's
number of scenarios from each other dataset (per statistic, as many as gave the reference samples
of it) and measures each sample against the whole of its dataset: the 90th percentile of those
distances ("chance p90") is what chance alone gives a reference that small. A distance under
it, the reference cannot tell from none (with the three real scenes of ../shared/womd, most
target and cyclist statistics); a change that halves a distance shows only where the half stays
above the chance median (in the JSON).

--json prints one JSON object (every histogram, its bins, and the distances) instead of the
table; --plots DIR writes one overlay PNG per group of statistics (needs matplotlib).

examples:
  golfer stats data/sim/validation.tfrecord-*
  golfer stats ../shared/womd/motion_data_one_scenario.tfrecord,../shared/womd/womd_scenario_input.tfrecord \\
      'data/sim/*.tfrecord-*' --labels womd,sim --plots plots/
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "data",
        nargs="+",
        metavar="DATA",
        help="dataset: file, directory or glob; commas join several",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object, not the table")
    parser.add_argument(
        "--plots", metavar="DIR", help="write overlay PNGs (stats_<group>.png) to DIR"
    )
    parser.add_argument(
        "--labels", metavar="A,B,...", help="names of the datasets, comma-separated (default: DATA)"
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=min(4, os.cpu_count() or 1),
        metavar="W",
        help="reading processes (default: %(default)s)",
    )
    parser.add_argument(
        "--skip-corrupt",
        action="store_true",
        help="skip corrupt and non-Scenario records with a warning (default: stop)",
    )
    parser.add_argument(
        "--chance",
        type=int,
        default=0,
        metavar="DRAWS",
        help="with 2+ datasets: samples of the reference's size to draw from each other "
        "dataset for the distance chance alone gives (default: 0, none; 500 is steady)",
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def _labels(args: argparse.Namespace) -> list[str]:
    from golfer.errors import DataError

    if args.labels is None:
        return list(args.data)
    labels = args.labels.split(",")
    if len(labels) != len(args.data):
        raise DataError(f"--labels: {len(labels)} label(s) for {len(args.data)} dataset(s)")
    return labels


def _advance(bar: Progress[None], part: PartResult) -> None:
    bar.update(part.stats.scenarios)


def _dataset(
    label: str,
    paths: list[Path],
    stats: DatasetStats,
    each: list[DatasetStats] | None,
    earlier: list[Dataset],
    draws: int,
) -> Dataset:
    """A measured dataset; after the reference and with ``each``, with its chance quantiles."""
    from golfer.errors import DataError
    from golfer.stats import Dataset
    from golfer.stats.floor import floor_quantiles, reference_sizes, sample_distances

    if each is None:
        return Dataset(label, tuple(paths), stats)
    reference = earlier[0].stats
    size = reference.scenarios
    if len(each) < size:
        raise DataError(
            f"--chance: {label} has {len(each)} scenario(s), fewer than the reference's {size}"
        )
    chance = floor_quantiles(sample_distances(each, reference_sizes(reference), draws))
    return Dataset(label, tuple(paths), stats, chance=chance, chance_draws=draws)


def run(args: argparse.Namespace) -> int:
    from golfer.errors import DataError
    from golfer.progress import Progress
    from golfer.stats import collect, dataset_paths, format_table, to_json
    from golfer.stats.plots import write_plots

    if args.workers < 1:
        raise DataError(f"--workers must be at least 1, got {args.workers}")
    if args.chance < 0:
        raise DataError(f"--chance must be at least 0, got {args.chance}")
    labels = _labels(args)
    datasets: list[Dataset] = []
    for label, spec in zip(labels, args.data):
        paths = dataset_paths(spec)
        bar: Progress[None] = Progress(
            desc=f"stats {label}", unit="scenario", enabled=not args.no_progress
        )
        each: list[DatasetStats] | None = [] if args.chance and datasets else None
        with bar:
            stats, skipped = collect(
                paths,
                workers=args.workers,
                skip_corrupt=args.skip_corrupt,
                on_part=functools.partial(_advance, bar),
                per_scenario=each,
            )
        if skipped:
            print(f"golfer stats: {label}: skipped {skipped} corrupt record(s)", file=sys.stderr)
        if stats.scenarios == 0:
            raise DataError(f"{spec}: no readable scenarios")
        datasets.append(_dataset(label, paths, stats, each, datasets, args.chance))
    if args.json:
        print(json.dumps(to_json(datasets)))
    else:
        print(format_table(datasets))
    if args.plots:
        for path in write_plots(datasets, args.plots):
            print(path, file=sys.stderr)
    return 0
