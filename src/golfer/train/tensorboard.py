"""The one import site of TensorBoard: a writer when it is installed, a no-op otherwise.

The trainer writes ``train/*`` (loss, nll, ce, lr, grad_norm, samples_per_s,
data_wait_fraction) every ``log_every`` steps, ``val/*`` (the leaderboard summary and the loss)
at each validation, and ``val/prediction_*`` pictures of a few validation scenarios.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, Protocol

log = logging.getLogger(__name__)
_warned = False


class ScalarWriter(Protocol):
    def add_scalar(self, tag: str, value: float, step: int) -> Any: ...

    def add_image(self, tag: str, img_tensor: Any, global_step: int, *, dataformats: str) -> Any:
        """An (H, W, 3) uint8 picture with ``dataformats="HWC"``."""

    def flush(self) -> Any: ...

    def close(self) -> Any: ...


class NullWriter:
    """Stands in for SummaryWriter on ranks other than 0 and without TensorBoard."""

    def add_scalar(self, tag: str, value: float, step: int) -> None:
        del tag, value, step

    def add_image(self, tag: str, img_tensor: Any, global_step: int, *, dataformats: str) -> None:
        del tag, img_tensor, global_step, dataformats

    def flush(self) -> None:
        pass

    def close(self) -> None:
        pass


def open_writer(log_dir: str | Path) -> ScalarWriter:
    """A TensorBoard SummaryWriter on ``log_dir``; without tensorboard, warn once and log nothing."""
    global _warned
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        if not _warned:
            log.warning(
                "tensorboard is not installed: no TensorBoard logs (pip install 'golfer[tensorboard]')"
            )
            _warned = True
        return NullWriter()
    writer: ScalarWriter = SummaryWriter(log_dir=str(log_dir))
    return writer
