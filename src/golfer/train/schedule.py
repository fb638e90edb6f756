"""Learning-rate schedule: linear warm-up, then cosine, linear or constant decay."""

from __future__ import annotations

import math

import torch

from golfer.experiment.config import TrainConfig


def lr_factor(step: int, config: TrainConfig, total_steps: int) -> float:
    """Multiplier of ``config.lr`` for optimizer step ``step`` (0-based) of ``total_steps``."""
    warmup = config.warmup_steps
    if warmup and step < warmup:
        return (step + 1) / warmup
    if config.schedule == "constant":
        return 1.0
    decay_steps = max(1, total_steps - warmup)
    progress = min(1.0, (step - warmup) / decay_steps)
    lo = config.min_lr_ratio
    if config.schedule == "linear":
        return lo + (1.0 - lo) * (1.0 - progress)
    return lo + (1.0 - lo) * 0.5 * (1.0 + math.cos(math.pi * progress))


def make_scheduler(
    optimizer: torch.optim.Optimizer, config: TrainConfig, total_steps: int
) -> torch.optim.lr_scheduler.LambdaLR:
    """A LambdaLR over :func:`lr_factor` (its state_dict holds only numbers)."""

    def factor(step: int) -> float:
        return lr_factor(step, config, total_steps)

    return torch.optim.lr_scheduler.LambdaLR(optimizer, factor)
