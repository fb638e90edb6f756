from __future__ import annotations

import dataclasses

import pytest
import torch
from golfer_testing.synthetic import random_batch

from golfer.data.tokens import (
    AGENT_TIME,
    AGENT_VALID,
    AGENT_X,
    AGENT_Y,
    ROAD_CTX_IS_GOAL,
    ROAD_X,
    ROAD_Y,
)
from golfer.errors import ShapeError
from golfer.model import (
    GoalConditioning,
    GolferModel,
    ModelConfig,
    no_goal,
    sample_goal_conditioning,
)
from golfer.model.goal import build_goal_tokens


def test_at_most_one_visible_valid_state(
    tiny_config: ModelConfig, generator: torch.Generator
) -> None:
    tiny_config = dataclasses.replace(tiny_config, goal_mask_unit="state")
    batch = random_batch(64, 2, 2, 2, generator=generator)
    goal = sample_goal_conditioning(batch, tiny_config, generator)
    counts = goal.visible_mask.sum(dim=1)
    assert counts.max().item() == 1
    assert not (goal.visible_mask & ~batch.target_future_mask).any()
    # 1 - 0.85^72 (about 72 valid steps) is ~1: nearly every sample shows one state.
    assert counts.sum().item() >= 60


def test_mask_ratio_and_coin_statistics(
    tiny_config: ModelConfig, generator: torch.Generator
) -> None:
    config = dataclasses.replace(
        tiny_config, goal_mask_unit="state", goal_max_visible=80, goal_join_agents_prob=0.25
    )
    batch = random_batch(400, 2, 2, 2, generator=generator, full=True)
    goal = sample_goal_conditioning(batch, config, generator)
    fraction = goal.visible_mask.float().mean().item()
    assert abs(fraction - 0.15) < 0.01
    assert abs(goal.join_agents.float().mean().item() - 0.25) < 0.07


def test_per_sample_reading_masks_whole_samples(
    tiny_config: ModelConfig, generator: torch.Generator
) -> None:
    config = dataclasses.replace(tiny_config, goal_mask_unit="sample", goal_max_visible=1)
    assert tiny_config.goal_mask_unit == "sample"  # the default
    batch = random_batch(2000, 2, 2, 2, generator=generator, full=True)
    goal = sample_goal_conditioning(batch, config, generator)
    counts = goal.visible_mask.sum(dim=1)
    # Each sample shows exactly one state or none; 85% of them none (binomial sd ~0.8%).
    assert set(counts.unique().tolist()) <= {0, 1}
    assert abs((counts == 0).float().mean().item() - 0.85) < 0.03
    # The visible step is uniform over the 80 valid steps: both halves of the future are used.
    steps = goal.visible_mask.float().argmax(dim=1)[counts == 1]
    assert 0.35 < (steps < 40).float().mean().item() < 0.65


def test_per_sample_reading_shows_the_cap_or_every_valid_state(
    tiny_config: ModelConfig, generator: torch.Generator
) -> None:
    config = dataclasses.replace(
        tiny_config, goal_mask_unit="sample", goal_mask_ratio=0.0, goal_max_visible=3
    )
    batch = random_batch(64, 2, 2, 2, generator=generator)
    mask = batch.target_future_mask.clone()
    mask[0] = False
    mask[0, 5] = mask[0, 7] = True  # two valid steps only: both shown
    batch = dataclasses.replace(batch, target_future_mask=mask)
    goal = sample_goal_conditioning(batch, config, generator)
    counts = goal.visible_mask.sum(dim=1)
    assert counts[0].item() == 2 and goal.visible_mask[0, 5] and goal.visible_mask[0, 7]
    assert not (goal.visible_mask & ~mask).any()
    expected = mask.sum(dim=1).clamp(max=3)
    assert torch.equal(counts, expected)


def test_unknown_mask_unit_is_a_config_error(tiny_config: ModelConfig) -> None:
    from golfer.errors import ConfigError

    with pytest.raises(ConfigError, match="goal_mask_unit"):
        dataclasses.replace(tiny_config, goal_mask_unit="batch")  # type: ignore[arg-type]


def test_disabled_or_zero_cap_masks_everything(
    tiny_config: ModelConfig, generator: torch.Generator
) -> None:
    batch = random_batch(8, 2, 2, 2, generator=generator)
    for config in (
        dataclasses.replace(tiny_config, goal_enabled=False),
        dataclasses.replace(tiny_config, goal_max_visible=0),
    ):
        assert not sample_goal_conditioning(batch, config, generator).visible_mask.any()


def test_sampling_is_reproducible(tiny_config: ModelConfig) -> None:
    batch = random_batch(8, 2, 2, 2)
    a = sample_goal_conditioning(batch, tiny_config, torch.Generator().manual_seed(5))
    b = sample_goal_conditioning(batch, tiny_config, torch.Generator().manual_seed(5))
    assert torch.equal(a.visible_mask, b.visible_mask) and torch.equal(a.join_agents, b.join_agents)


def test_goal_tokens_by_hand() -> None:
    batch = random_batch(2, 3, 4, 5)
    future = batch.target_future_xy.clone()
    future[0, 9] = torch.tensor([12.0, -3.0])
    future_mask = batch.target_future_mask.clone()
    future_mask[:, 9] = True
    batch = dataclasses.replace(batch, target_future_xy=future, target_future_mask=future_mask)
    visible = torch.zeros(2, 80, dtype=torch.bool)
    visible[0, 9] = True
    tokens = build_goal_tokens(batch, GoalConditioning(visible, torch.tensor([True, False])), 1)
    assert tokens.agent_tokens.shape == (2, 1, 1, batch.agent_tokens.shape[-1])
    assert tokens.agent_mask.tolist() == [[True], [False]]
    assert tokens.road_mask.tolist() == [[False], [False]]  # sample 1 shows nothing
    token = tokens.agent_tokens[0, 0, 0]
    assert token[AGENT_X].item() == 12.0 and token[AGENT_Y].item() == -3.0
    assert abs(token[AGENT_TIME].item() - 1.0) < 1e-6  # step 9 is 1.0 s after the current one
    assert token[AGENT_VALID].item() == 1.0
    as_road = build_goal_tokens(batch, GoalConditioning(visible, torch.tensor([False, False])), 1)
    assert as_road.road_mask.tolist() == [[True], [False]]
    assert as_road.road_tokens[0, 0, 0, ROAD_X].item() == 12.0
    assert as_road.road_tokens[0, 0, 0, ROAD_Y].item() == -3.0
    assert as_road.road_context[0, 0, ROAD_CTX_IS_GOAL].item() == 1.0
    too_many = visible.clone()
    too_many[0, 10] = True
    future_mask[0, 10] = True
    batch = dataclasses.replace(batch, target_future_mask=future_mask)
    with pytest.raises(ShapeError, match="more than 1 visible"):
        build_goal_tokens(batch, GoalConditioning(too_many, torch.tensor([True, False])), 1)


def test_fully_masked_goal_equals_inference(
    tiny_config: ModelConfig, generator: torch.Generator
) -> None:
    model = GolferModel(tiny_config).eval()
    batch = random_batch(4, generator=generator)
    a, b = model(batch), model(batch, no_goal(batch))
    torch.testing.assert_close(a.means, b.means)
    torch.testing.assert_close(a.logits, b.logits)


def test_visible_goal_changes_the_prediction(
    tiny_config: ModelConfig, generator: torch.Generator
) -> None:
    model = GolferModel(tiny_config).eval()
    batch = random_batch(4, generator=generator)
    shown = dataclasses.replace(tiny_config, goal_mask_ratio=0.0)  # every sample shows a state
    goal = sample_goal_conditioning(batch, shown, generator)
    assert goal.visible_mask.any(dim=1).all()
    plain = model(batch).means
    as_agent = model(
        batch, dataclasses.replace(goal, join_agents=torch.ones(4, dtype=torch.bool))
    ).means
    as_road = model(
        batch, dataclasses.replace(goal, join_agents=torch.zeros(4, dtype=torch.bool))
    ).means
    for conditioned in (as_agent, as_road):
        assert not torch.allclose(plain, conditioned)
    assert not torch.allclose(as_agent, as_road)


def test_goal_conditioning_validates_shapes() -> None:
    with pytest.raises(ShapeError, match="visible_mask"):
        GoalConditioning(torch.zeros(2, 80), torch.zeros(2, dtype=torch.bool))
    with pytest.raises(ShapeError, match="join_agents"):
        GoalConditioning(torch.zeros(2, 80, dtype=torch.bool), torch.zeros(3, dtype=torch.bool))


def test_more_goal_tokens_than_history_steps(
    tiny_config: ModelConfig, generator: torch.Generator
) -> None:
    config = dataclasses.replace(tiny_config, goal_mask_unit="state", goal_max_visible=20)
    model = GolferModel(config)
    batch = random_batch(3, 4, 5, 3, generator=generator)  # T = 11 and V = 3 < 20
    goal = sample_goal_conditioning(batch, config, generator)
    assert (goal.visible_mask.sum(dim=1) > 11).any()
    out = model(batch, goal)
    assert out.means.shape == (3, config.num_modes, 80, 2)
    assert torch.isfinite(out.means).all()
