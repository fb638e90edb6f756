"""Distances between two datasets' histograms of one statistic.

Continuous statistics: the Wasserstein-1 (earth mover's) distance between the binned
distributions, each bin's mass at its centre, in the statistic's unit. Categorical statistics:
the Jensen-Shannon distance (base 2, 0 = same shares, 1 = disjoint). Both via SciPy.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import jensenshannon
from scipy.stats import wasserstein_distance

from golfer.stats.histogram import Histogram
from golfer.stats.spec import StatKind, StatSpec


def distance(spec: StatSpec, a: Histogram, b: Histogram) -> float:
    """Distance from ``a`` to ``b`` for ``spec``; NaN when either side has no samples."""
    if a.counts.sum() == 0 or b.counts.sum() == 0:
        return float("nan")
    if spec.kind is StatKind.CATEGORICAL:
        return float(jensenshannon(a.shares(), b.shares(), base=2.0))
    centres = spec.centres
    return float(
        wasserstein_distance(
            centres,
            centres,
            u_weights=a.counts.astype(np.float64),
            v_weights=b.counts.astype(np.float64),
        )
    )
