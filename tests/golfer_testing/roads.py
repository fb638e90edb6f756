"""A bare simulator road map: no lanes known to SUMO, no signals, no trip edges."""

from __future__ import annotations

import numpy as np

from golfer.scenario import MapFeatures
from golfer.sim.network import RoadMap


def bare_road(features: MapFeatures | None = None) -> RoadMap:
    """A :class:`RoadMap` of ``features`` (default: none) and nothing else."""
    return RoadMap(
        map=MapFeatures.empty() if features is None else features,
        lane_ids={},
        lane_edge={},
        tls_ids=(),
        link_tls=np.zeros(0, np.int64),
        link_index=np.zeros(0, np.int64),
        link_lane_id=np.zeros(0, np.int64),
        link_stop_xyz=np.zeros((0, 3)),
        link_arrow=np.zeros(0, np.bool_),
        junction_types=(),
        vehicle_edges=(),
        bike_edges=(),
        walk_edges=(),
    )
