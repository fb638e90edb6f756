"""Fixtures of the training tests: a tiny experiment and samples from the real WOMD files."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
import torch

from golfer.config import to_dict
from golfer.data import FeatureConfig, Sample, build_samples
from golfer.model import model_preset
from golfer.train import ExperimentConfig, TrainConfig, experiment_from_dict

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
            warmup_steps=2,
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


@pytest.fixture(autouse=True)
def one_cpu_thread() -> Iterator[None]:
    """Tiny models run several times faster on one thread than on two busy cores."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="session")
def womd_files(womd_dir: Path) -> list[Path]:
    return [
        womd_dir / "motion_data_one_scenario.tfrecord",
        womd_dir / "womd_scenario_input.tfrecord",
    ]


@pytest.fixture(scope="session")
def train_samples(womd_files: list[Path]) -> list[Sample]:
    """Every agent with a future of the two real scenarios, as tiny-config samples (~100)."""
    from golfer.io import read_scenarios

    samples: list[Sample] = []
    for scenario in read_scenarios(womd_files):
        samples.extend(build_samples(scenario, TINY_FEATURES, all_agents=True).samples)
    assert len(samples) >= 32
    return samples


@pytest.fixture(scope="session")
def train_cache(womd_files: list[Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A cache of every agent with a future of the two real scenarios, tiny feature config."""
    from golfer.data import preprocess

    cache = tmp_path_factory.mktemp("cache")
    preprocess(womd_files, cache, TINY_FEATURES, all_agents=True, progress=False)
    return cache


@pytest.fixture(scope="session")
def val_glob(womd_dir: Path) -> str:
    """Both real Scenario files (validation with the metrics on the fly)."""
    return str(womd_dir / "*scenario*.tfrecord")


def write_config(path: Path, config: ExperimentConfig) -> Path:
    from golfer.config import dump_yaml

    path.write_text(dump_yaml(config))
    return path
