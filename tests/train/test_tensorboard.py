from __future__ import annotations

import logging
import sys
from pathlib import Path

import pytest

from golfer.train import tensorboard


def test_writer_logs_scalars(tmp_path: Path) -> None:
    writer = tensorboard.open_writer(tmp_path / "tb")
    writer.add_scalar("train/loss", 1.5, 3)
    writer.close()
    assert list((tmp_path / "tb").glob("events.out.tfevents.*"))


def test_without_tensorboard_warn_once_and_go_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.setitem(sys.modules, "torch.utils.tensorboard", None)  # import now fails
    monkeypatch.setattr(tensorboard, "_warned", False)
    with caplog.at_level(logging.WARNING):
        first = tensorboard.open_writer(tmp_path / "a")
        second = tensorboard.open_writer(tmp_path / "b")
    assert isinstance(first, tensorboard.NullWriter) and isinstance(second, tensorboard.NullWriter)
    first.add_scalar("x", 1.0, 0)
    assert sum("tensorboard is not installed" in r.message for r in caplog.records) == 1
    assert not (tmp_path / "a").exists()
