"""Predicting: model inference, the file runner (one checkpoint or an ensemble), the baseline.

:mod:`~golfer.predict.inference` turns model outputs into world-frame predictions (it imports
torch); :mod:`~golfer.predict.runner` predicts scenario files with checkpoints or the baseline;
:mod:`~golfer.predict.ensemble` is the paper's weighted k-means of several models' modes;
:mod:`~golfer.predict.baseline` is constant velocity.
"""

from golfer.predict.baseline import (
    ConstantVelocityConfig,
    constant_velocity,
    constant_velocity_scenario,
)
from golfer.predict.ensemble import (
    EnsembleResult,
    ensemble_predictions,
    pooled_top_k,
    weighted_kmeans,
)
from golfer.predict.runner import (
    PredictResult,
    fill_missing_targets,
    predict_baseline,
    predict_checkpoints,
)

__all__ = [
    "ConstantVelocityConfig",
    "EnsembleResult",
    "PredictResult",
    "constant_velocity",
    "constant_velocity_scenario",
    "ensemble_predictions",
    "fill_missing_targets",
    "pooled_top_k",
    "predict_baseline",
    "predict_checkpoints",
    "weighted_kmeans",
]
