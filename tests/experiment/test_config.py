from __future__ import annotations

from pathlib import Path

import pytest

from golfer.config import dump_yaml
from golfer.errors import ConfigError
from golfer.experiment import (
    PRESET_NAMES,
    ExperimentConfig,
    experiment_preset,
    load_experiment_config,
)

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_config_files_equal_presets(name: str) -> None:
    assert load_experiment_config(REPO / "configs" / f"{name}.yaml") == experiment_preset(name)


def test_preset_name_and_overrides() -> None:
    config = load_experiment_config("demo", ["train.lr=0.5", "model.hidden_dim=64"])
    assert config.train.lr == 0.5
    assert config.model.hidden_dim == 64
    assert config.features == experiment_preset("demo").features


def test_yaml_round_trip(tmp_path: Path) -> None:
    config = load_experiment_config("womd_8gpu", ["train.val_data=/data/val/*"])
    path = tmp_path / "c.yaml"
    path.write_text(dump_yaml(config))
    assert load_experiment_config(path) == config


def test_missing_sections_take_defaults(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("train:\n  lr: 0.01\n")
    config = load_experiment_config(path)
    assert config.train.lr == 0.01
    assert config.model == ExperimentConfig().model


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("train:\n  lr_max: 0.1\n", "train.lr_max"),
        ("model:\n  hidden: 3\n", "model.hidden"),
        ("optimiser: {}\n", "optimiser"),
        ("train:\n  batch_size: many\n", "train.batch_size"),
        ("train:\n  amp: fp8\n", "train.amp"),
        ("train:\n  batch_size: 0\n", "batch_size"),
        ("train:\n  epochs: 3\n", "max_steps"),
        ("features:\n  max_agents: 1\n", "max_agents"),
        ("train:\n  ema_decay: 1.0\n", "ema_decay"),
    ],
)
def test_errors_name_the_key_and_file(tmp_path: Path, text: str, key: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=key) as info:
        load_experiment_config(path)
    assert str(path) in str(info.value)


def test_override_errors_name_the_key() -> None:
    with pytest.raises(ConfigError, match=r"train\.nope"):
        load_experiment_config("demo", ["train.nope=1"])
    with pytest.raises(ConfigError, match=r"train\.lr"):
        load_experiment_config("demo", ["train.lr=fast"])


def test_missing_file_and_unknown_preset() -> None:
    with pytest.raises(ConfigError, match="not found"):
        load_experiment_config("no/such/file.yaml")
    with pytest.raises(ConfigError, match="unknown preset"):
        experiment_preset("huge")
