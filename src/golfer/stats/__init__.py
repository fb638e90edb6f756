"""Dataset statistics of WOMD-format files and their distances (``golfer stats``).

:mod:`~golfer.stats.spec` names the statistics and their bins, :mod:`~golfer.stats.measure` takes
the samples of one scenario, :mod:`~golfer.stats.histogram` accumulates them,
:mod:`~golfer.stats.collect` streams whole datasets over worker processes,
:mod:`~golfer.stats.distance` compares two datasets, :mod:`~golfer.stats.floor` measures the
distance chance alone gives a small reference, :mod:`~golfer.stats.report` prints them and
:mod:`~golfer.stats.plots` draws them.
"""

from golfer.stats.collect import collect, dataset_paths
from golfer.stats.histogram import DatasetStats, Histogram
from golfer.stats.report import Dataset, distances, format_table, to_json
from golfer.stats.spec import STATS, STATS_BY_NAME, StatKind, StatSpec

__all__ = [
    "STATS",
    "STATS_BY_NAME",
    "Dataset",
    "DatasetStats",
    "Histogram",
    "StatKind",
    "StatSpec",
    "collect",
    "dataset_paths",
    "distances",
    "format_table",
    "to_json",
]
