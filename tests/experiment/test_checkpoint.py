# ruff: noqa: NPY002  (the legacy global numpy generator is what checkpoints must restore)
from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
import torch
from golfer_testing.experiments import tiny_experiment

from golfer.config import to_dict
from golfer.errors import CheckpointError
from golfer.experiment import load_checkpoint, read_checkpoint, save_checkpoint
from golfer.experiment.checkpoint import capture_rng_state, restore_rng_state
from golfer.model import GolferModel, model_preset


def _write(path: Path, model: GolferModel, config_model: object = None, **extra: object) -> Path:
    config = tiny_experiment()
    data = to_dict(config)
    if config_model is not None:
        data["model"] = to_dict(config_model)
    return save_checkpoint(path, {"config": data, "step": 7, "model": model.state_dict(), **extra})


def test_round_trip_rebuilds_the_model(tmp_path: Path) -> None:
    config = tiny_experiment()
    torch.manual_seed(0)
    model = GolferModel(config.model)
    path = _write(tmp_path / "run" / "checkpoints" / "last.pt", model, metrics={"soft_map": 0.25})
    loaded = load_checkpoint(tmp_path / "run")  # a run directory resolves to its checkpoint
    assert loaded.path == path and loaded.step == 7
    assert loaded.config == config
    assert loaded.metrics == {"soft_map": 0.25}
    assert not loaded.model.training
    for key, value in model.state_dict().items():
        assert torch.equal(loaded.model.state_dict()[key], value)
    # nothing but the file remains next to it: the write was atomic
    assert [p.name for p in path.parent.iterdir()] == ["last.pt"]


def test_rng_states_round_trip_through_a_weights_only_file(tmp_path: Path) -> None:
    torch.manual_seed(1)
    np.random.seed(2)
    random.seed(3)
    torch.rand(3), np.random.rand(), random.random()
    save_checkpoint(
        tmp_path / "c.pt",
        {"config": {}, "step": 0, "model": {}, "rng": capture_rng_state()},
    )
    expected = (torch.rand(5), np.random.rand(5), [random.random() for _ in range(5)])
    state = torch.load(tmp_path / "c.pt", weights_only=True)
    restore_rng_state(state["rng"])
    assert torch.equal(torch.rand(5), expected[0])
    assert np.array_equal(np.random.rand(5), expected[1])
    assert [random.random() for _ in range(5)] == expected[2]


class _Payload:
    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (print, ("this must never run",))


def test_arbitrary_objects_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "evil.pt"
    torch.save({"format": "golfer-checkpoint", "version": 1, "x": _Payload()}, path)
    with pytest.raises(CheckpointError, match="cannot read checkpoint"):
        read_checkpoint(path)


def test_corrupted_truncated_and_foreign_files(tmp_path: Path) -> None:
    model = GolferModel(tiny_experiment().model)
    good = _write(tmp_path / "good.pt", model)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint" * 100)
    for path in (truncated, garbage):
        with pytest.raises(CheckpointError, match=str(path)):
            load_checkpoint(path)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(2)}, foreign)
    with pytest.raises(CheckpointError, match="not a golfer checkpoint"):
        load_checkpoint(foreign)
    with pytest.raises(CheckpointError, match="not found"):
        load_checkpoint(tmp_path / "missing.pt")
    (tmp_path / "empty_dir").mkdir()
    with pytest.raises(CheckpointError, match="no checkpoint"):
        load_checkpoint(tmp_path / "empty_dir")


def test_weights_of_another_model_config(tmp_path: Path) -> None:
    other = model_preset("small")  # wider than the tiny model the stored config describes
    path = _write(tmp_path / "c.pt", GolferModel(other))
    with pytest.raises(CheckpointError, match="another model configuration"):
        load_checkpoint(path)
    ok = _write(tmp_path / "ok.pt", GolferModel(other), config_model=other)
    with pytest.raises(CheckpointError, match="hidden_dim"):
        load_checkpoint(ok, expected_config=tiny_experiment())


def test_no_changed_byte_gives_a_changed_checkpoint(tmp_path: Path) -> None:
    # Issue 17 (6): corruptions that torch still loads (tensor bytes are not checksummed by it)
    # gave a model with changed weights; the content hash catches every one. A flip that still
    # loads is one in bytes no content depends on (zip padding, an unused pickle memo index):
    # what loads must then be exactly what was written.
    config = tiny_experiment()
    torch.manual_seed(0)
    model = GolferModel(config.model)
    path = _write(tmp_path / "c.pt", model)
    original = load_checkpoint(path)
    data = bytearray(path.read_bytes())
    rng = np.random.default_rng(0)
    refused = 0
    for _ in range(40):
        damaged = bytearray(data)
        for pos in rng.integers(0, len(data), 3):
            damaged[pos] ^= 1 << int(rng.integers(0, 8))
        bad = tmp_path / "bad.pt"
        bad.write_bytes(bytes(damaged))
        try:
            loaded = load_checkpoint(bad)
        except CheckpointError:
            refused += 1
            continue
        assert loaded.config == original.config and loaded.step == original.step
        for name, tensor in original.model.state_dict().items():
            assert torch.equal(loaded.model.state_dict()[name], tensor), name
    assert refused >= 30  # most random flips land in content


def test_a_changed_tensor_with_a_valid_container_is_refused(tmp_path: Path) -> None:
    config = tiny_experiment()
    model = GolferModel(config.model)
    path = _write(tmp_path / "c.pt", model)
    state = torch.load(path, weights_only=True)
    key = next(iter(state["model"]))
    state["model"][key] = state["model"][key] + 1.0
    torch.save(state, path)  # a well-formed file whose content no longer matches its hash
    with pytest.raises(CheckpointError, match="sha256"):
        load_checkpoint(path)
    with pytest.raises(CheckpointError, match="sha256"):
        read_checkpoint(path)


def test_version_1_checkpoints_still_load(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    config = tiny_experiment()
    model = GolferModel(config.model)
    payload = {
        "format": "golfer-checkpoint",
        "version": 1,
        "config": to_dict(config),
        "step": 3,
        "model": model.state_dict(),
    }
    torch.save(payload, tmp_path / "old.pt")
    assert load_checkpoint(tmp_path / "old.pt").step == 3
    assert "no content hash" in caplog.text
