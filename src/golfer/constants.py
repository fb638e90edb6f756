"""Facts of the Waymo Open Motion Dataset (WOMD) and its challenge, in one place.

Every other module takes dataset facts from here. Enum values are the wire values of the
official protos (``scenario.proto``, ``map.proto``), so they can be written to and read from
real files unchanged.
"""

from __future__ import annotations

from enum import IntEnum

# --- time axis ---------------------------------------------------------------------------
STEPS_PER_SECOND = 10
"""Track rate of WOMD scenarios (10 Hz)."""
STEP_S = 1.0 / STEPS_PER_SECOND
NUM_HISTORY_STEPS = 11
"""History steps including the current one (1.1 s)."""
CURRENT_TIME_INDEX = 10
"""Index of the current step in a 91-step scenario."""
NUM_FUTURE_STEPS = 80
"""Future steps after the current one (8 s)."""
NUM_STEPS = NUM_HISTORY_STEPS + NUM_FUTURE_STEPS
"""Steps of a training/validation scenario (91); testing scenarios hold only the history."""

SPLITS = ("training", "validation", "testing")
"""The dataset's splits; testing scenarios hold only the history."""

# --- challenge / submission ------------------------------------------------------------------
MAX_PREDICTION_AGENTS = 8
"""At most this many tracks_to_predict per scenario."""
MAX_TRAJECTORIES = 6
"""At most this many trajectories per agent count in the metrics and the submission."""
SUBMISSION_STEPS_PER_SECOND = 2
SUBMISSION_STRIDE = STEPS_PER_SECOND // SUBMISSION_STEPS_PER_SECOND
"""Track steps between two submitted points (5)."""
SUBMISSION_FIRST_TRACK_STEP = 15
"""Track step of the first submitted point (0.5 s after the current step)."""
NUM_SUBMISSION_STEPS = 16
"""Points per submitted trajectory (2 Hz over 8 s)."""
SUBMISSION_TRACK_STEPS = tuple(
    SUBMISSION_FIRST_TRACK_STEP + SUBMISSION_STRIDE * i for i in range(NUM_SUBMISSION_STEPS)
)
"""Track steps 15, 20, ..., 90 of the 16 submitted points."""
MEASUREMENT_TIMES_S = (3, 5, 8)
"""Horizons at which the metrics are reported."""
MEASUREMENT_PREDICTION_STEPS = (5, 9, 15)
"""Prediction-step indices (2 Hz) of the measurement horizons."""
MEASUREMENT_TRACK_STEPS = (40, 60, 90)
"""Track-step indices (10 Hz) of the measurement horizons."""


class ObjectType(IntEnum):
    """``Track.ObjectType``."""

    UNSET = 0
    VEHICLE = 1
    PEDESTRIAN = 2
    CYCLIST = 3
    OTHER = 4


NUM_OBJECT_TYPES = len(ObjectType)
EVALUATED_OBJECT_TYPES = (ObjectType.VEHICLE, ObjectType.PEDESTRIAN, ObjectType.CYCLIST)


class Difficulty(IntEnum):
    """``RequiredPrediction.DifficultyLevel``."""

    NONE = 0
    LEVEL_1 = 1
    LEVEL_2 = 2


class MapFeatureKind(IntEnum):
    """Which ``MapFeature.feature_data`` oneof member a map feature holds (golfer's own index)."""

    LANE = 0
    ROAD_LINE = 1
    ROAD_EDGE = 2
    STOP_SIGN = 3
    CROSSWALK = 4
    SPEED_BUMP = 5
    DRIVEWAY = 6


NUM_MAP_FEATURE_KINDS = len(MapFeatureKind)
POLYGON_KINDS = (MapFeatureKind.CROSSWALK, MapFeatureKind.SPEED_BUMP, MapFeatureKind.DRIVEWAY)
"""Kinds whose points are a closed polygon rather than an open polyline."""


class LaneType(IntEnum):
    """``LaneCenter.LaneType``."""

    UNDEFINED = 0
    FREEWAY = 1
    SURFACE_STREET = 2
    BIKE_LANE = 3


class RoadLineType(IntEnum):
    """``RoadLine.RoadLineType``."""

    UNKNOWN = 0
    BROKEN_SINGLE_WHITE = 1
    SOLID_SINGLE_WHITE = 2
    SOLID_DOUBLE_WHITE = 3
    BROKEN_SINGLE_YELLOW = 4
    BROKEN_DOUBLE_YELLOW = 5
    SOLID_SINGLE_YELLOW = 6
    SOLID_DOUBLE_YELLOW = 7
    PASSING_DOUBLE_YELLOW = 8


class RoadEdgeType(IntEnum):
    """``RoadEdge.RoadEdgeType``."""

    UNKNOWN = 0
    BOUNDARY = 1
    MEDIAN = 2


class SignalState(IntEnum):
    """``TrafficSignalLaneState.State``."""

    UNKNOWN = 0
    ARROW_STOP = 1
    ARROW_CAUTION = 2
    ARROW_GO = 3
    STOP = 4
    CAUTION = 5
    GO = 6
    FLASHING_STOP = 7
    FLASHING_CAUTION = 8


NUM_SIGNAL_STATES = len(SignalState)
MAX_SIGNALS_PER_STEP = 16
"""Most signal lanes a WOMD scenario lists at one step: the tf.Example layout's slots (the real
``Scenario`` files of ../shared list up to 16, 14% of their steps exactly 16)."""

MAP_POINT_SPACING_M = 0.5
"""Typical spacing of WOMD map polyline points."""
MPH_TO_MPS = 0.44704
