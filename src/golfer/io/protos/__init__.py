"""golfer's own WOMD protobuf modules, generated from the ``.proto`` files in this folder.

``scenario_pb2`` (Scenario, Track, ObjectState, DynamicMapState, RequiredPrediction),
``map_pb2`` (MapFeature and its kinds, TrafficSignalLaneState) and ``submission_pb2``
(MotionChallengeSubmission and its nested messages) are wire-compatible with the official Waymo
Open Dataset protos. Regenerate with ``bash scripts/gen_protos.sh``.
"""

from golfer.io.protos import map_pb2, scenario_pb2
from golfer.io.protos import motion_submission_pb2 as submission_pb2

__all__ = ["map_pb2", "scenario_pb2", "submission_pb2"]
