"""The official op's entry point, without TensorFlow: ``motion_metrics(...)``.

Drop-in for ``waymo_open_dataset.metrics.ops.py_metrics_ops.motion_metrics`` (same arguments,
minus ``object_id``/``scenario_id``: each batch row is one scenario and agents are identified by
their index), returning a :class:`MotionMetricsResult` that also holds soft mAP.

Differences from the op: bad input raises ``ValueError`` naming the argument instead of aborting
the process; a masked-in index pointing at an agent that is invalid at every step is an error
(the op silently evaluates track 0 instead); batch rows are never merged by scenario id.
"""

from __future__ import annotations

from typing import Any

from golfer.metrics.accumulator import MotionMetricsAccumulator
from golfer.metrics.config import CHALLENGE_CONFIG, MetricsConfig
from golfer.metrics.result import MotionMetricsResult


def motion_metrics(
    prediction_trajectory: Any,
    prediction_score: Any,
    ground_truth_trajectory: Any,
    ground_truth_is_valid: Any,
    prediction_ground_truth_indices: Any,
    prediction_ground_truth_indices_mask: Any,
    object_type: Any,
    config: MetricsConfig = CHALLENGE_CONFIG,
) -> MotionMetricsResult:
    """WOMD motion metrics of one batch, per object type and measurement step.

    Legend: B scenarios, M prediction groups, K joint predictions (modes), N agents per joint
    prediction (1 in the motion challenge), P = 16 prediction steps (track steps 15, 20, ..., 90),
    A ground-truth agents, T = 91 track steps.

    Args:
        prediction_trajectory: (B, M, K, N, P, 2) float, x/y per prediction step.
        prediction_score: (B, M, K) float, confidence per joint prediction (raw; only the first
            ``config.max_predictions`` by index count).
        ground_truth_trajectory: (B, A, T, 7) float: x, y, length, width, heading, velocity_x,
            velocity_y. Values of invalid states are read where the official code reads them
            (current velocity, box size), so pass them unchanged.
        ground_truth_is_valid: (B, A, T) bool.
        prediction_ground_truth_indices: (B, M, N) int, GT agent of each predicted slot.
        prediction_ground_truth_indices_mask: (B, M, N) bool, slots in use; a group without any
            slot in use is padding.
        object_type: (B, A) int, ``Track.ObjectType`` values.
        config: metric configuration (default: the challenge preset).

    Returns:
        Per-breakdown arrays (``TYPE_VEHICLE_5`` ... ``TYPE_CYCLIST_15``) of minADE, minFDE, miss
        rate, overlap rate, mAP and soft mAP; -1 where no group of the type exists.

    Raises:
        ValueError: naming the argument, for wrong shapes or dtypes, non-finite values, indices
            out of range or an empty batch.
    """
    acc = MotionMetricsAccumulator(config)
    acc.update(
        prediction_trajectory,
        prediction_score,
        ground_truth_trajectory,
        ground_truth_is_valid,
        prediction_ground_truth_indices,
        prediction_ground_truth_indices_mask,
        object_type,
    )
    return acc.result()
