"""Hand-made maps: features with points and no lane connectivity."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from golfer.csr import RaggedArray
from golfer.scenario import MapFeatures


def unconnected_map(
    ids: Sequence[int],
    kinds: Sequence[int],
    types: Sequence[int],
    points: Sequence[np.ndarray],
    speed_limit_mph: Sequence[float] | None = None,
    interpolating: Sequence[bool] | None = None,
) -> MapFeatures:
    """F features of the given (V, 3) ``points`` each, without entry, exit, stop-sign lanes,
    boundaries or neighbours; speed limits 0 and no interpolating lanes unless given."""
    f = len(ids)
    counts = [len(p) for p in points]
    xyz = np.concatenate(points).astype(np.float64) if f else np.zeros((0, 3))
    return MapFeatures.unconnected(
        ids=np.asarray(ids, np.int64),
        kinds=np.asarray(kinds, np.int8),
        types=np.asarray(types, np.int8),
        points_xyz=RaggedArray.from_counts(counts, xyz.reshape(-1, 3)),
        speed_limit_mph=None
        if speed_limit_mph is None
        else np.asarray(speed_limit_mph, np.float32),
        interpolating=None if interpolating is None else np.asarray(interpolating, np.bool_),
    )
