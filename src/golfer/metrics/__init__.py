"""WOMD motion-prediction metrics without TensorFlow: minADE, minFDE, miss rate, overlap rate,
mAP and soft mAP, equal to the official implementation (``docs/metrics.md``).

numpy only; ``torch`` is imported only by :func:`all_gather_accumulator`.
"""

from golfer.metrics.accumulator import MotionMetricsAccumulator
from golfer.metrics.average_precision import average_precision
from golfer.metrics.config import (
    CHALLENGE_2022_CONFIG,
    CHALLENGE_CONFIG,
    METRICS_CONFIG_PRESETS,
    REPORTED_OBJECT_TYPES,
    MetricsConfig,
    StepConfig,
    metrics_config_preset,
)
from golfer.metrics.distributed import all_gather_accumulator
from golfer.metrics.evaluate import EvaluationResult, evaluate_predictions
from golfer.metrics.motion_metrics import motion_metrics
from golfer.metrics.per_target import TargetMetrics, target_metrics
from golfer.metrics.result import (
    LEADERBOARD_KEYS,
    METRIC_NAMES,
    LeaderboardSummary,
    MotionMetricsResult,
)
from golfer.metrics.trajectory_type import TrajectoryType, classify_trajectories

__all__ = [
    "CHALLENGE_2022_CONFIG",
    "CHALLENGE_CONFIG",
    "LEADERBOARD_KEYS",
    "METRICS_CONFIG_PRESETS",
    "METRIC_NAMES",
    "REPORTED_OBJECT_TYPES",
    "EvaluationResult",
    "LeaderboardSummary",
    "MetricsConfig",
    "MotionMetricsAccumulator",
    "MotionMetricsResult",
    "StepConfig",
    "TargetMetrics",
    "TrajectoryType",
    "all_gather_accumulator",
    "average_precision",
    "classify_trajectories",
    "evaluate_predictions",
    "metrics_config_preset",
    "motion_metrics",
    "target_metrics",
]
