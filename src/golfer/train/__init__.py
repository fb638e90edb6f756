"""Training of the Golfer model: the loop, its sampler, schedule, validation and DDP helpers.

The experiment configuration and checkpoints live in :mod:`golfer.experiment` and the shared step
in :mod:`golfer.model.step`; they are re-exported here because every training script needs them.
"""

from golfer.experiment import (
    PRESET_NAMES,
    ExperimentConfig,
    LoadedCheckpoint,
    TrainConfig,
    experiment_from_dict,
    experiment_preset,
    load_checkpoint,
    load_experiment_config,
    read_checkpoint,
    resolve_checkpoint_path,
    save_checkpoint,
)
from golfer.model.step import StepResult, step
from golfer.train.sampler import EpochBatchSampler
from golfer.train.schedule import lr_factor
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
