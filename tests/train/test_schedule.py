from __future__ import annotations

import itertools
import math

import pytest
import torch

from golfer.errors import ConfigError
from golfer.train import TrainConfig, lr_factor
from golfer.train.schedule import make_scheduler


def test_warmup_then_cosine_to_min() -> None:
    config = TrainConfig(warmup_steps=4, min_lr_ratio=0.1, max_steps=14)
    factors = [lr_factor(s, config, 14) for s in range(14)]
    assert factors[:4] == pytest.approx([0.25, 0.5, 0.75, 1.0])
    assert factors[4] == pytest.approx(1.0)
    # halfway through the decay the cosine is at the midpoint of 1 and the floor
    assert factors[9] == pytest.approx(0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * 0.5)))
    assert all(a >= b for a, b in itertools.pairwise(factors[4:]))
    assert lr_factor(14, config, 14) == pytest.approx(0.1)


def test_linear_and_constant() -> None:
    lin = TrainConfig(warmup_steps=0, schedule="linear", min_lr_ratio=0.0, max_steps=10)
    assert [lr_factor(s, lin, 10) for s in (0, 5, 10)] == pytest.approx([1.0, 0.5, 0.0])
    const = TrainConfig(warmup_steps=2, schedule="constant", max_steps=10)
    assert [lr_factor(s, const, 10) for s in (0, 1, 7)] == pytest.approx([0.5, 1.0, 1.0])


def test_scheduler_state_is_plain_numbers() -> None:
    p = torch.nn.Parameter(torch.zeros(1))
    opt = torch.optim.AdamW([p], lr=0.1)
    sched = make_scheduler(opt, TrainConfig(warmup_steps=2, max_steps=5), 5)
    opt.step()
    sched.step()
    state = sched.state_dict()
    assert state["last_epoch"] == 1
    assert opt.param_groups[0]["lr"] == pytest.approx(0.1)
    assert all(fn is None for fn in state["lr_lambdas"])


def test_epochs_give_the_number_of_steps() -> None:
    from golfer.train.trainer import total_steps_of

    assert total_steps_of(TrainConfig(max_steps=None, epochs=2.5, warmup_steps=0), 10) == 25
    assert total_steps_of(TrainConfig(max_steps=7, warmup_steps=0), 10) == 7
    assert total_steps_of(TrainConfig(max_steps=None, epochs=0.01, warmup_steps=0), 10) == 1


def test_a_run_shorter_than_its_warm_up_is_refused() -> None:
    # It would end at the peak learning rate (issue 15, point 4); the error names the fix.
    from golfer.train import load_experiment_config
    from golfer.train.trainer import total_steps_of

    with pytest.raises(ConfigError, match=r"train\.warmup_steps \(50\) must be below the run's 50"):
        load_experiment_config("demo", ["train.max_steps=50"])
    with pytest.raises(ConfigError, match=r"train\.warmup_steps=3"):
        TrainConfig(max_steps=30, warmup_steps=31)
    assert TrainConfig(max_steps=51, warmup_steps=50).max_steps == 51
    assert TrainConfig(max_steps=5, warmup_steps=0).warmup_steps == 0
    # With epochs the length is known only with the data.
    with pytest.raises(ConfigError, match=r"train\.warmup_steps \(100\).*2\.0 epochs of 10"):
        total_steps_of(TrainConfig(max_steps=None, epochs=2.0, warmup_steps=100), 10)
