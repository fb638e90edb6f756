"""What a run is: the experiment configuration and the checkpoints that store it.

Predicting, exporting and training all read checkpoints, so their types live here rather than in
:mod:`golfer.train`: loading a model for inference does not import the trainer.
"""

from golfer.experiment.checkpoint import (
    LoadedCheckpoint,
    load_checkpoint,
    read_checkpoint,
    resolve_checkpoint_path,
    save_checkpoint,
)
from golfer.experiment.config import (
    PRESET_NAMES,
    ExperimentConfig,
    TrainConfig,
    experiment_from_dict,
    experiment_preset,
    load_experiment_config,
)

__all__ = [
    "PRESET_NAMES",
    "ExperimentConfig",
    "LoadedCheckpoint",
    "TrainConfig",
    "experiment_from_dict",
    "experiment_preset",
    "load_checkpoint",
    "load_experiment_config",
    "read_checkpoint",
    "resolve_checkpoint_path",
    "save_checkpoint",
]
