"""Fixtures of the model tests: seeded generators and tiny configurations."""

from __future__ import annotations

import pytest
import torch

from golfer.model import ModelConfig, model_preset


@pytest.fixture
def generator() -> torch.Generator:
    return torch.Generator().manual_seed(1234)


@pytest.fixture(autouse=True)
def _seed() -> None:
    torch.manual_seed(0)


@pytest.fixture
def tiny_config() -> ModelConfig:
    """Narrower than ``small`` so that the many model tests stay fast."""
    return model_preset(
        "small", hidden_dim=16, decoder_hidden_dim=32, agent_layers=1, road_layers=1
    )
