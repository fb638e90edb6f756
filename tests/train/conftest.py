"""Fixtures of the training tests: a tiny experiment and samples from the real WOMD files."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
import torch
from golfer_testing.experiments import TINY_FEATURES, TINY_MODEL, tiny_experiment

from golfer.data import Sample, build_samples
from golfer.experiment import ExperimentConfig

__all__ = ["TINY_FEATURES", "TINY_MODEL", "tiny_experiment", "write_config"]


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
