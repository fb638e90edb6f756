from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import pytest
import torch
from golfer_testing.synthetic import random_batch

from golfer.data.batch import Batch
from golfer.model import (
    GolferModel,
    ModelConfig,
    closest_mode,
    count_parameters,
    golfer_loss,
    parameter_breakdown,
    sample_goal_conditioning,
)

VARIANTS = {
    "mnm": {},
    "attention": {"mix": "attention", "extractor_match": "matmul", "interaction_match": "matmul"},
    "batchnorm_mean": {"norm": "batch", "mix": "mean", "extractor_match": "product"},
    "attention_extractors": {
        "mix": "attention",
        "extractor_match": "matmul",
        "interaction_mix": "max",
    },
    "attention_interaction": {"interaction_mix": "attention", "interaction_match": "matmul"},
}


def _config(tiny_config: ModelConfig, variant: str) -> ModelConfig:
    return dataclasses.replace(tiny_config, **VARIANTS[variant])  # type: ignore[arg-type]


@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("batch_size", [1, 3, 6])
def test_output_shapes(tiny_config: ModelConfig, variant: str, batch_size: int) -> None:
    config = _config(tiny_config, variant)
    model = GolferModel(config)
    out = model(random_batch(batch_size, 5, 9, 4))
    assert out.means.shape == (batch_size, config.num_modes, 80, 2)
    assert out.scales.shape == (batch_size, config.num_modes, 80, 2)
    assert out.correlation.shape == (batch_size, config.num_modes, 80)
    assert out.logits.shape == (batch_size, config.num_modes)
    assert (out.scales > 0).all() and (out.correlation.abs() < 1).all()


def test_more_modes_and_empty_scenes(tiny_config: ModelConfig, generator: torch.Generator) -> None:
    model = GolferModel(dataclasses.replace(tiny_config, num_modes=16))
    batch = random_batch(2, 1, 3, 4, generator=generator)
    empty = dataclasses.replace(batch, road_mask=torch.zeros_like(batch.road_mask))
    out = model(empty)  # no other agent, no road
    assert out.means.shape[1] == 16
    assert torch.isfinite(out.means).all()


def _scramble_padding(batch: Batch, generator: torch.Generator) -> Batch:
    """Wild values (and NaN) everywhere the masks say padding, including unused slots' tokens."""

    def wild(x: torch.Tensor, keep: torch.Tensor) -> torch.Tensor:
        noise = torch.randn(x.shape, generator=generator) * 1e6
        noise[..., 0] = float("nan")
        return torch.where(keep.unsqueeze(-1), x, noise)

    agent_keep = batch.agent_token_mask & batch.agent_mask.unsqueeze(-1)
    road_keep = batch.road_token_mask & batch.road_mask.unsqueeze(-1)
    return dataclasses.replace(
        batch,
        agent_tokens=wild(batch.agent_tokens, agent_keep),
        # an unused slot may even claim valid tokens: the slot mask wins
        agent_token_mask=batch.agent_token_mask | ~batch.agent_mask.unsqueeze(-1),
        agent_context=wild(batch.agent_context, batch.agent_mask),
        road_tokens=wild(batch.road_tokens, road_keep),
        road_token_mask=batch.road_token_mask | ~batch.road_mask.unsqueeze(-1),
        road_context=wild(batch.road_context, batch.road_mask),
        target_future_xy=wild(batch.target_future_xy, batch.target_future_mask),
    )


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_padding_does_not_change_outputs(
    tiny_config: ModelConfig, variant: str, generator: torch.Generator
) -> None:
    config = _config(tiny_config, variant)
    model = GolferModel(config).train()  # BatchNorm uses batch statistics in training
    batch = random_batch(4, 6, 10, 5, generator=generator)
    goal = sample_goal_conditioning(batch, config, generator)
    scrambled = _scramble_padding(batch, generator)
    for g in (None, goal):
        a, b = model(batch, g), model(scrambled, g)
        torch.testing.assert_close(a.means, b.means)
        torch.testing.assert_close(a.scales, b.scales)
        torch.testing.assert_close(a.logits, b.logits)
        la, lb = golfer_loss(a, batch, g), golfer_loss(b, scrambled, g)
        torch.testing.assert_close(la.total, lb.total)


def _permute(batch: Batch, agents: torch.Tensor, polylines: torch.Tensor) -> Batch:
    return dataclasses.replace(
        batch,
        agent_tokens=batch.agent_tokens[:, agents],
        agent_token_mask=batch.agent_token_mask[:, agents],
        agent_context=batch.agent_context[:, agents],
        agent_mask=batch.agent_mask[:, agents],
        road_tokens=batch.road_tokens[:, polylines],
        road_token_mask=batch.road_token_mask[:, polylines],
        road_context=batch.road_context[:, polylines],
        road_mask=batch.road_mask[:, polylines],
    )


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_permutation_invariance_over_agents_and_polylines(
    tiny_config: ModelConfig, variant: str, generator: torch.Generator
) -> None:
    model = GolferModel(_config(tiny_config, variant)).eval()
    batch = random_batch(3, 7, 12, 5, generator=generator)
    agents = torch.cat(
        [torch.zeros(1, dtype=torch.long), 1 + torch.randperm(6, generator=generator)]
    )
    polylines = torch.randperm(12, generator=generator)
    a, b = model(batch), model(_permute(batch, agents, polylines))
    torch.testing.assert_close(a.means, b.means, rtol=1e-4, atol=1e-4)
    torch.testing.assert_close(a.logits, b.logits, rtol=1e-4, atol=1e-4)
    # The target is special: swapping it with another agent changes the prediction.
    swapped = torch.tensor([1, 0, 2, 3, 4, 5, 6])
    batch_full = dataclasses.replace(batch, agent_mask=torch.ones_like(batch.agent_mask))
    c = model(_permute(batch_full, swapped, torch.arange(12)))
    assert not torch.allclose(model(batch_full).means, c.means)


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_gradients_reach_every_parameter(
    tiny_config: ModelConfig, variant: str, generator: torch.Generator
) -> None:
    config = dataclasses.replace(_config(tiny_config, variant), interaction_layers=2)
    model = GolferModel(config)
    batch = random_batch(4, 5, 8, 4, generator=generator)
    goal = sample_goal_conditioning(batch, config, generator)
    goal = dataclasses.replace(goal, join_agents=torch.tensor([True, False, True, False]))
    golfer_loss(model(batch, goal), batch, goal).total.backward()
    dead = [n for n, p in model.named_parameters() if p.grad is None or not p.grad.abs().sum() > 0]
    assert dead == []


def test_parameter_breakdown_sums_to_total(tiny_config: ModelConfig) -> None:
    model = GolferModel(tiny_config)
    parts = parameter_breakdown(model)
    total = parts.pop("total")
    assert total == count_parameters(model) == sum(parts.values())
    assert set(parts) == {
        "agent_encoder",
        "road_encoder",
        "pl2a",
        "a2a",
        "fuse_norm",
        "fuse",
        "decoder",
    }


@pytest.fixture
def one_thread() -> Iterator[None]:
    # Two threads on a shared 2-core machine mostly wait on each other for tensors this small.
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _closest_error_m(model: GolferModel, batch: Batch) -> float:
    with torch.no_grad():
        out = model(batch)
    best = closest_mode(out.means, batch.target_future_xy, batch.target_future_mask)
    means = out.means[torch.arange(batch.batch_size), best]
    err = (means - batch.target_future_xy).norm(dim=-1)
    return float(err[batch.target_future_mask].mean())


@pytest.mark.usefixtures("one_thread")
def test_tiny_model_overfits_a_handful_of_samples(tiny_config: ModelConfig) -> None:
    config = dataclasses.replace(tiny_config, hidden_dim=32, goal_enabled=False)
    model = GolferModel(config)
    # The synthetic target's history and future are one motion, so the future is learnable.
    batch = random_batch(4, 4, 6, 4, generator=torch.Generator().manual_seed(3))
    optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
    error_before = _closest_error_m(model, batch)
    losses = []
    for _ in range(150):
        optimiser.zero_grad()
        terms = golfer_loss(model(batch), batch)
        terms.total.backward()
        optimiser.step()
        losses.append(terms.total.item())
    error_after = _closest_error_m(model, batch)
    assert sum(losses[-10:]) / 10 < 0.01 * losses[0], losses
    assert error_after < 0.1 * error_before, (error_before, error_after)  # ~27 m -> < 1 m


def test_input_scaling_divides_positions_and_velocities(tiny_config: ModelConfig) -> None:
    from golfer.data.tokens import AGENT_VX, AGENT_VY, AGENT_X, AGENT_Y, ROAD_X, ROAD_Y

    batch = random_batch(3, 4, 5, 6, generator=torch.Generator().manual_seed(3))
    scaled = dataclasses.replace(tiny_config, position_scale_m=20.0, velocity_scale_mps=5.0)
    torch.manual_seed(1)
    plain_model = GolferModel(tiny_config).eval()
    scaled_model = GolferModel(scaled).eval()
    scaled_model.load_state_dict(plain_model.state_dict())  # the scales are no weights
    agents = batch.agent_tokens.clone()
    agents[..., [AGENT_X, AGENT_Y]] *= 20.0
    agents[..., [AGENT_VX, AGENT_VY]] *= 5.0
    roads = batch.road_tokens.clone()
    roads[..., [ROAD_X, ROAD_Y]] *= 20.0
    big = dataclasses.replace(batch, agent_tokens=agents, road_tokens=roads)
    with torch.no_grad():
        expected = plain_model(batch)
        actual = scaled_model(big)
        unscaled = plain_model(big)
    torch.testing.assert_close(actual.means, expected.means, rtol=1e-4, atol=1e-4)
    torch.testing.assert_close(actual.logits, expected.logits, rtol=1e-4, atol=1e-4)
    assert not torch.allclose(unscaled.means, expected.means, atol=1e-3)


def test_constant_velocity_anchor_is_the_baseline_of_a_zero_decoder(
    tiny_config: ModelConfig,
) -> None:
    from golfer.data.tokens import AGENT_VX, AGENT_VY

    config = dataclasses.replace(tiny_config, trajectory_anchor="constant_velocity")
    model = GolferModel(config).eval()
    with torch.no_grad():
        model.decoder.branches.weights[-1].zero_()
        model.decoder.branches.biases[-1].zero_()
    batch = random_batch(2, 3, 4, 5, generator=torch.Generator().manual_seed(4))
    agents = batch.agent_tokens.clone()
    agents[0, 0, -1, [AGENT_VX, AGENT_VY]] = torch.tensor([2.0, -1.0])
    batch = dataclasses.replace(batch, agent_tokens=agents)
    with torch.no_grad():
        means = model(batch).means
    # 2 m/s forward, 1 m/s to the right: (0.2, -0.1) m after one step, (16, -8) m after 8 s.
    torch.testing.assert_close(means[0, :, 0], torch.tensor([0.2, -0.1]).expand(6, 2))
    torch.testing.assert_close(means[0, :, -1], torch.tensor([16.0, -8.0]).expand(6, 2))


def test_initial_scale_sets_the_fresh_standard_deviations(tiny_config: ModelConfig) -> None:
    config = dataclasses.replace(tiny_config, initial_scale_m=4.0)
    model = GolferModel(config).eval()
    with torch.no_grad():
        model.decoder.branches.weights[-1].zero_()
        scales = model(random_batch(2, 3, 4, 5)).scales
    torch.testing.assert_close(scales, torch.full_like(scales, 4.0))


def test_constant_velocity_anchor_averages_the_recent_valid_velocities() -> None:
    from golfer.data.tokens import AGENT_POINT_DIM, AGENT_VX, AGENT_VY
    from golfer.model.golfer import constant_velocity_anchor

    tokens = torch.zeros(2, 1, 5, AGENT_POINT_DIM)
    mask = torch.ones(2, 1, 5, dtype=torch.bool)
    # Sample 0: vx 9 (too old to count), 1, 2 (invalid: not counted), 3 -> mean 2 m/s over
    # the last 3 steps' valid ones (1 and 3); vy 0. Sample 1: current state invalid -> 0.
    tokens[0, 0, 1:, AGENT_VX] = torch.tensor([9.0, 1.0, 2.0, 3.0])
    mask[0, 0, 3] = False
    tokens[1, 0, :, AGENT_VY] = 5.0
    mask[1, 0, -1] = False
    anchor = constant_velocity_anchor(tokens, mask, 10, velocity_steps=3)
    torch.testing.assert_close(anchor[0, -1], torch.tensor([2.0, 0.0]))  # 1 s at 2 m/s
    torch.testing.assert_close(anchor[1], torch.zeros(10, 2))
    current = constant_velocity_anchor(tokens, mask, 10)
    torch.testing.assert_close(current[0, 0], torch.tensor([0.3, 0.0]))
