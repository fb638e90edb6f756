from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import torch
from golfer_testing.synthetic import random_batch

from golfer.model import GolferModel, ModelConfig
from golfer.model.export import export_model, run_exported


@pytest.mark.slow  # tracing the whole network takes 5-10 s on 2 cores
def test_exported_program_equals_eager(tiny_config: ModelConfig, tmp_path: Path) -> None:
    config = dataclasses.replace(tiny_config, norm="batch")
    model = GolferModel(config)
    model.train()
    model(random_batch(4))  # move the BatchNorm running statistics away from their init
    path = tmp_path / "golfer.pt2"
    export_model(model, random_batch(3, 6, 8, 5), path)
    assert path.is_file() and not list(tmp_path.glob("*.tmp*"))
    program = torch.export.load(path)
    for batch_size in (2, 5):  # the batch size is dynamic
        batch = random_batch(
            batch_size, 6, 8, 5, generator=torch.Generator().manual_seed(batch_size)
        )
        with torch.no_grad():
            eager = model(batch)
        exported = run_exported(program, batch)
        for name in ("means", "scales", "correlation", "logits"):
            torch.testing.assert_close(getattr(exported, name), getattr(eager, name))
