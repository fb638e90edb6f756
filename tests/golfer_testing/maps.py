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
    empty = MapFeatures.empty()
    return MapFeatures(
        ids=np.asarray(ids, np.int64),
        kinds=np.asarray(kinds, np.int8),
        types=np.asarray(types, np.int8),
        points_xyz=RaggedArray.from_counts(counts, xyz.reshape(-1, 3)),
        speed_limit_mph=np.asarray(
            speed_limit_mph if speed_limit_mph is not None else [0.0] * f, np.float32
        ),
        interpolating=np.asarray(
            interpolating if interpolating is not None else [False] * f, np.bool_
        ),
        entry_lane_ids=RaggedArray.empty(f),
        exit_lane_ids=RaggedArray.empty(f),
        stop_sign_lane_ids=RaggedArray.empty(f),
        left_boundaries=RaggedArray.empty(f, (4,)),
        right_boundaries=RaggedArray.empty(f, (4,)),
        left_neighbors=RaggedArray.empty(f, (5,)),
        right_neighbors=RaggedArray.empty(f, (5,)),
        neighbor_boundaries=empty.neighbor_boundaries,
    )
