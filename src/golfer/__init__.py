"""golfer: multi-agent trajectory prediction on the Waymo Open Motion Dataset, without TensorFlow.

Import has no side effects; heavy and optional dependencies load only where they are used.
"""

from golfer.errors import (
    CheckpointError,
    ConfigError,
    DataError,
    GolferError,
    MissingDependencyError,
    RecordError,
    ShapeError,
)
from golfer.predictions import Predictions
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals

__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    # golfer.Predictor loads the inference stage (and torch) only when it is asked for.
    if name == "Predictor":
        from golfer.predict.predictor import Predictor

        return Predictor
    raise AttributeError(f"module 'golfer' has no attribute {name!r}")


__all__ = [
    "CheckpointError",
    "ConfigError",
    "DataError",
    "GolferError",
    "MapFeatures",
    "MissingDependencyError",
    "Predictions",
    "Predictor",
    "RecordError",
    "Scenario",
    "ShapeError",
    "Tracks",
    "TrafficSignals",
    "__version__",
]
