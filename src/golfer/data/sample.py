"""One agent-centric training/inference sample (numpy), and the result of building a scenario's.

Legend: A agents (target at index 0), T history steps, P polylines, V points per polyline,
D features. Positions and directions are in the target's agent frame. Context vectors
are kept as small integer codes here and in the cache; :func:`golfer.data.collate.collate`
expands them into the one-hot layouts of :mod:`golfer.data.tokens`.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from golfer.constants import NUM_FUTURE_STEPS
from golfer.data.tokens import AGENT_POINT_DIM, ROAD_POINT_DIM
from golfer.errors import ShapeError

# Skip reasons, counted per item (a scenario or a target), never a crash of a whole run.
SKIP_NO_TARGETS = "no_tracks_to_predict"
SKIP_TARGET_INVALID = "target_invalid_at_current_step"
SKIP_NONFINITE = "target_state_not_finite"
SKIP_CORRUPT_RECORD = "corrupt_record"
"""A record that is corrupt or no consistent Scenario (the reader cannot tell them apart)."""


@dataclass(frozen=True, eq=False)
class Sample:
    """One target's features.

    Attributes:
        agent_tokens: (A, T, AGENT_POINT_DIM) float32 history tokens (zeros where invalid).
        agent_token_mask: (A, T) bool valid history states.
        agent_object_types: (A,) int8 :class:`~golfer.constants.ObjectType`.
        agent_is_sdc: (A,) bool.
        road_tokens: (P, V, ROAD_POINT_DIM) float32 (zeros where invalid).
        road_token_mask: (P, V) bool; a prefix of each row.
        road_kinds: (P,) int8 :class:`~golfer.constants.MapFeatureKind`.
        road_types: (P,) int8 lane, road-line or road-edge type by kind (0 otherwise).
        road_signal_states: (P,) int8 :class:`~golfer.constants.SignalState` at the current
            step, :data:`~golfer.data.tokens.NO_SIGNAL` where no signal controls the lane.
        road_speed_limit_mps: (P,) float32 (0 where unknown).
        future_xy: (80, 2) float32 target future, agent frame (zeros where invalid).
        future_mask: (80,) bool (all false on the testing split).
        origin_xy: (2,) float64 world position of the frame's origin.
        heading: world heading of the frame's +x axis, radians.
        scenario_id, track_id, object_type: identity of the target.
    """

    agent_tokens: np.ndarray
    agent_token_mask: np.ndarray
    agent_object_types: np.ndarray
    agent_is_sdc: np.ndarray
    road_tokens: np.ndarray
    road_token_mask: np.ndarray
    road_kinds: np.ndarray
    road_types: np.ndarray
    road_signal_states: np.ndarray
    road_speed_limit_mps: np.ndarray
    future_xy: np.ndarray
    future_mask: np.ndarray
    origin_xy: np.ndarray
    heading: float
    scenario_id: str
    track_id: int
    object_type: int

    def __post_init__(self) -> None:
        a, t = self.agent_token_mask.shape
        p, v = self.road_token_mask.shape
        expect = {
            "agent_tokens": (a, t, AGENT_POINT_DIM),
            "agent_object_types": (a,),
            "agent_is_sdc": (a,),
            "road_tokens": (p, v, ROAD_POINT_DIM),
            "road_kinds": (p,),
            "road_types": (p,),
            "road_signal_states": (p,),
            "road_speed_limit_mps": (p,),
            "future_xy": (NUM_FUTURE_STEPS, 2),
            "future_mask": (NUM_FUTURE_STEPS,),
            "origin_xy": (2,),
        }
        for name, shape in expect.items():
            actual = tuple(getattr(self, name).shape)
            if actual != shape:
                raise ShapeError(f"sample.{name}: expected shape {shape}, got {actual}")
        if a < 1:
            raise ShapeError("sample: needs at least the target agent")

    @property
    def num_agents(self) -> int:
        return int(self.agent_token_mask.shape[0])

    @property
    def num_polylines(self) -> int:
        return int(self.road_token_mask.shape[0])


@dataclass
class SampleSet:
    """The samples built from one or more scenarios, and the items skipped, by reason."""

    samples: list[Sample] = field(default_factory=list)
    skipped: Counter[str] = field(default_factory=Counter)
    num_scenarios: int = 0

    def extend(self, other: SampleSet) -> None:
        self.samples.extend(other.samples)
        self.skipped.update(other.skipped)
        self.num_scenarios += other.num_scenarios
