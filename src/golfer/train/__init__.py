"""Training of the Golfer model: experiment configs, the shared step, checkpoints and the loop."""

from golfer.train.checkpoint import (
    LoadedCheckpoint,
    load_checkpoint,
    read_checkpoint,
    resolve_checkpoint_path,
    save_checkpoint,
)
from golfer.train.config import (
    PRESET_NAMES,
    ExperimentConfig,
    TrainConfig,
    experiment_from_dict,
    experiment_preset,
    load_experiment_config,
)
from golfer.train.sampler import EpochBatchSampler
from golfer.train.schedule import lr_factor
from golfer.train.step import StepResult, step
from golfer.train.trainer import TrainingDivergedError, TrainSummary, train
from golfer.train.validate import ValidationResult, validate

__all__ = [
    "PRESET_NAMES",
    "EpochBatchSampler",
    "ExperimentConfig",
    "LoadedCheckpoint",
    "StepResult",
    "TrainConfig",
    "TrainSummary",
    "TrainingDivergedError",
    "ValidationResult",
    "experiment_from_dict",
    "experiment_preset",
    "load_checkpoint",
    "load_experiment_config",
    "lr_factor",
    "read_checkpoint",
    "resolve_checkpoint_path",
    "save_checkpoint",
    "step",
    "train",
    "validate",
]
