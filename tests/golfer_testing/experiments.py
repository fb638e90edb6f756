"""A tiny experiment: a model and features small enough for a training step in milliseconds."""

from __future__ import annotations

from golfer.config import to_dict
from golfer.data import FeatureConfig
from golfer.experiment import ExperimentConfig, TrainConfig, experiment_from_dict
from golfer.model import model_preset

TINY_FEATURES = FeatureConfig(max_agents=8, max_polylines=24, points_per_polyline=10)
TINY_MODEL = model_preset(
    "small", hidden_dim=16, num_heads=2, decoder_hidden_dim=32, agent_layers=1, road_layers=1
)


def tiny_experiment(*overrides: str, **train: object) -> ExperimentConfig:
    """A model and features small enough for a step in milliseconds; ``train`` sets TrainConfig."""
    base = ExperimentConfig(
        features=TINY_FEATURES,
        model=TINY_MODEL,
        train=TrainConfig(
            batch_size=8,
            max_steps=6,
            warmup_steps=1,
            num_workers=0,
            checkpoint_every=3,
            log_every=1,
            amp="off",
            cpu_threads=1,
        ),
    )
    data = to_dict(base)
    data["train"].update(train)
    return experiment_from_dict(data, overrides)
