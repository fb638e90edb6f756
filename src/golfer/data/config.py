"""The feature configuration: every size and radius of the agent-centric samples, in one place.

A cache stores the :class:`FeatureConfig` it was built with; a model trained on a cache is only
valid for inputs built with the same configuration, so loading a cache with another one is an
error (:func:`golfer.config.config_differences` names the fields that differ).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from golfer.config import check, config_differences
from golfer.constants import NUM_HISTORY_STEPS


@dataclass(frozen=True)
class FeatureConfig:
    """Sizes of the agent-centric representation.

    Attributes:
        max_agents: agent slots per sample (the target at index 0 and the SDC always included).
        agent_radius_m: agents farther than this from the target (at their last valid history
            state) are left out; the target and the SDC are always kept.
        num_history_steps: history steps per agent, the current one included (11 in WOMD).
        max_polylines: polylines per sample, the nearest ones.
        points_per_polyline: points per polyline; longer map features are cut into several.
        road_point_stride: keep every n-th point of lanes, road lines and edges (WOMD points are ~0.5 m apart, so 2 gives
            ~1 m spacing); the last point of each feature is always kept.
        road_radius_m: polylines whose nearest point is farther than this from the target are left
            out. Together with ``agent_radius_m`` this bounds the coordinates stored in fp16.
        road_ahead_s: polylines are ranked by their distance to the target's path over the next
            ``road_ahead_s`` seconds at its current velocity (a segment from its position, at
            most ``road_radius_m`` long) instead of to its position: with a fixed number of
            polylines, a fast target keeps the road it drives into rather than the road behind
            it. 0 ranks by the distance to the position.
        close_polygons: repeat the first point of crosswalks, speed bumps and driveways at
            their end, so their closing edge is a token too.
        min_future_steps: with ``all_agents`` (training), an agent valid at the current step is a
            target only if at least this many of its future states are valid.
    """

    max_agents: int = 64
    agent_radius_m: float = 100.0
    num_history_steps: int = NUM_HISTORY_STEPS
    max_polylines: int = 256
    points_per_polyline: int = 20
    road_point_stride: int = 2
    road_radius_m: float = 100.0
    road_ahead_s: float = 0.0
    close_polygons: bool = True
    min_future_steps: int = 10

    def __post_init__(self) -> None:
        check(self.max_agents >= 2, "max_agents must be >= 2 (the target and the SDC)")
        check(self.agent_radius_m > 0, "agent_radius_m must be > 0")
        check(self.num_history_steps >= 1, "num_history_steps must be >= 1")
        check(self.max_polylines >= 1, "max_polylines must be >= 1")
        check(self.points_per_polyline >= 2, "points_per_polyline must be >= 2")
        check(self.road_point_stride >= 1, "road_point_stride must be >= 1")
        check(self.road_radius_m > 0, "road_radius_m must be > 0")
        check(self.road_ahead_s >= 0, "road_ahead_s must be >= 0")
        check(self.min_future_steps >= 1, "min_future_steps must be >= 1")
        # Bounds of coordinates in the agent frame must stay where fp16 keeps ~6 cm.
        check(
            max(self.agent_radius_m, self.road_radius_m * (2 if self.road_ahead_s else 1)) <= 200.0,
            "agent_radius_m and road_radius_m (twice it with road_ahead_s) must be <= 200 (the "
            "cache stores fp16 positions)",
        )


def preprocess_command(config: FeatureConfig, *, all_agents: bool) -> str:
    """The ``golfer preprocess`` command that builds a cache with ``config`` (placeholders for
    the data and the output), each field that differs from the default as a ``--set``."""
    changed = config_differences(FeatureConfig(), config)
    sets = [f"--set {key}={json.dumps(value)}" for key, (_, value) in changed.items()]
    flags = [*sets, *(["--all-agents"] if all_agents else [])]
    return " ".join(["golfer preprocess --data 'TRAINING_FILES' --out NEW_CACHE", *flags])
