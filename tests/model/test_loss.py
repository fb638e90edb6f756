from __future__ import annotations

import dataclasses
import math

import torch
from golfer_testing.synthetic import random_batch

from golfer.model import (
    GolferModel,
    ModelOutput,
    closest_mode,
    gaussian_nll,
    golfer_loss,
    laplace_nll,
)
from golfer.model.config import ModelConfig
from golfer.model.decoder import GMMDecoder
from golfer.model.goal import GoalConditioning


def _tiny_case() -> tuple[ModelOutput, torch.Tensor, torch.Tensor]:
    means = torch.tensor([[[[0.0, 0.0], [1.0, 0.0]], [[5.0, 5.0], [5.0, 5.0]]]])
    scales = torch.tensor([[[[1.0, 2.0], [1.0, 2.0]], [[1.0, 1.0], [1.0, 1.0]]]])
    corr = torch.tensor([[[0.5, 0.0], [0.0, 0.0]]])
    logits = torch.tensor([[0.0, 1.0]])
    target = torch.tensor([[[0.0, 1.0], [1.0, 1.0]]])
    mask = torch.tensor([[True, True]])
    return ModelOutput(means, scales, corr, logits), target, mask


def _batch_with_future(target: torch.Tensor, mask: torch.Tensor) -> object:
    base = random_batch(target.shape[0], 2, 2, 3, num_future_steps=target.shape[1])
    return dataclasses.replace(base, target_future_xy=target, target_future_mask=mask)


def test_gaussian_nll_by_hand() -> None:
    # z = (0, 0.5), 1 - r^2 = 0.75: quad = 0.25 / 1.5, log det = log 2 + log(0.75) / 2.
    value = gaussian_nll(
        torch.tensor([0.0, 0.0]),
        torch.tensor([1.0, 2.0]),
        torch.tensor(0.5),
        torch.tensor([0.0, 1.0]),
    )
    expected = math.log(2 * math.pi) + math.log(2.0) + 0.5 * math.log(0.75) + 0.25 / 1.5
    assert abs(value.item() - expected) < 1e-6
    cov = torch.tensor([[1.0, 0.5 * 1 * 2], [0.5 * 1 * 2, 4.0]])
    ref = -torch.distributions.MultivariateNormal(torch.zeros(2), cov).log_prob(
        torch.tensor([0.0, 1.0])
    )
    assert abs(value.item() - ref.item()) < 1e-5


def test_golfer_loss_by_hand() -> None:
    output, target, mask = _tiny_case()
    terms = golfer_loss(output, _batch_with_future(target, mask))  # type: ignore[arg-type]
    nll1 = math.log(2 * math.pi) + math.log(2.0) + 0.5 * math.log(0.75) + 0.25 / 1.5
    nll2 = math.log(2 * math.pi) + math.log(2.0) + 0.125
    ce = math.log(1.0 + math.e)  # closest mode 0, logits (0, 1)
    assert abs(terms.nll.item() - (nll1 + nll2) / 2) < 1e-5
    assert abs(terms.ce.item() - ce) < 1e-5
    assert abs(terms.total.item() - ((nll1 + nll2) / 2 + ce)) < 1e-5
    assert terms.num_samples.item() == 1


def test_closest_mode_ignores_invalid_steps() -> None:
    target = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]])
    means = torch.stack(
        [
            torch.tensor([[0.0, 0.0], [1.0, 0.0], [50.0, 0.0]]),  # exact on valid steps
            torch.tensor([[0.0, 0.5], [1.0, 0.5], [2.0, 0.0]]),  # better only on the invalid step
        ]
    ).unsqueeze(0)
    all_valid = torch.ones(1, 3, dtype=torch.bool)
    assert closest_mode(means, target, all_valid).item() == 1
    assert closest_mode(means, target, torch.tensor([[True, True, False]])).item() == 0


def test_visible_goal_state_is_left_out_of_the_loss() -> None:
    output, target, mask = _tiny_case()
    goal = GoalConditioning(torch.tensor([[False, True]]), torch.tensor([True]))
    moved = target.clone()
    moved[0, 1] = torch.tensor([30.0, -30.0])
    with_goal = golfer_loss(output, _batch_with_future(moved, mask), goal)  # type: ignore[arg-type]
    only_first = golfer_loss(output, _batch_with_future(target, torch.tensor([[True, False]])))  # type: ignore[arg-type]
    torch.testing.assert_close(with_goal.total, only_first.total)


def test_samples_without_future_contribute_nothing() -> None:
    output, target, mask = _tiny_case()
    two = ModelOutput(
        *(
            torch.cat([t, t * 1e6 if t is output.means else t])
            for t in (output.means, output.scales, output.correlation, output.logits)
        )
    )
    terms_two = golfer_loss(
        two,
        _batch_with_future(torch.cat([target, target]), torch.cat([mask, ~mask])),  # type: ignore[arg-type]
    )
    terms_one = golfer_loss(output, _batch_with_future(target, mask))  # type: ignore[arg-type]
    torch.testing.assert_close(terms_two.total, terms_one.total)
    assert terms_two.num_samples.item() == 1


def test_batch_without_any_future_gives_zero_and_finite_gradients(tiny_config: ModelConfig) -> None:
    model = GolferModel(tiny_config)
    batch = random_batch(3)
    batch = dataclasses.replace(
        batch, target_future_mask=torch.zeros_like(batch.target_future_mask)
    )
    terms = golfer_loss(model(batch), batch)
    assert terms.total.item() == 0.0
    terms.total.backward()
    for p in model.parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all()


def test_loss_is_finite_for_extreme_decoder_inputs(tiny_config: ModelConfig) -> None:
    decoder = GMMDecoder(tiny_config)
    f = torch.randn(4, tiny_config.hidden_dim) * 1e4
    output = decoder(f)
    assert (output.scales >= tiny_config.min_scale_m).all()
    assert (output.scales <= tiny_config.max_scale_m).all()
    assert (output.correlation.abs() <= tiny_config.max_correlation).all()
    batch = random_batch(4)
    terms = golfer_loss(output, batch)
    assert torch.isfinite(terms.total)
    terms.total.backward()
    for p in decoder.parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all()


def test_laplace_nll_by_hand() -> None:
    # |d| = (1, 3), b = (0.5, 2): log 4 + log 1 + 1 / 0.5 + 3 / 2.
    value = laplace_nll(
        torch.tensor([0.0, 0.0]), torch.tensor([0.5, 2.0]), torch.tensor([-1.0, 3.0])
    )
    assert abs(value.item() - (math.log(4.0) + 2.0 + 1.5)) < 1e-6
    ref = -torch.distributions.Laplace(torch.zeros(2), torch.tensor([0.5, 2.0])).log_prob(
        torch.tensor([-1.0, 3.0])
    )
    assert abs(value.item() - ref.sum().item()) < 1e-5


def test_golfer_loss_laplace_by_hand() -> None:
    output, target, mask = _tiny_case()
    terms = golfer_loss(output, _batch_with_future(target, mask), likelihood="laplace")  # type: ignore[arg-type]
    # Mode 0 is closest; errors (0, 1) and (0, 1) at scales (1, 2): log 4 + log 2 + 1 / 2 each.
    nll = math.log(4.0) + math.log(2.0) + 0.5
    assert abs(terms.nll.item() - nll) < 1e-5
    assert abs(terms.ce.item() - math.log(1.0 + math.e)) < 1e-5


def test_laplace_nll_grows_linearly_with_the_error() -> None:
    # What keeps a far-off sample from dominating a batch: 10x the error, 10x the NLL's error
    # term under Laplace, 100x under a Gaussian.
    scales = torch.tensor([0.2, 0.2])
    near, far = torch.tensor([1.0, 0.0]), torch.tensor([10.0, 0.0])
    zero = torch.zeros(2)
    lap = [
        laplace_nll(zero, scales, x).item() - laplace_nll(zero, scales, zero).item()
        for x in (near, far)
    ]
    gau = [
        gaussian_nll(zero, scales, torch.tensor(0.0), x).item()
        - gaussian_nll(zero, scales, torch.tensor(0.0), zero).item()
        for x in (near, far)
    ]
    assert abs(lap[1] / lap[0] - 10.0) < 1e-4
    assert abs(gau[1] / gau[0] - 100.0) < 1e-3


def test_laplace_decoder_has_no_correlation(tiny_config: ModelConfig) -> None:
    config = dataclasses.replace(tiny_config, likelihood="laplace")
    out = GMMDecoder(config)(torch.randn(3, config.hidden_dim))
    assert torch.equal(out.correlation, torch.zeros_like(out.correlation))
    assert bool((out.scales >= config.min_scale_m).all())


def test_nll_floor_is_the_nll_of_an_exact_mean_at_the_bounds() -> None:
    from golfer.model import nll_floor

    zero = torch.zeros(2)
    tight = torch.full((2,), 0.05)
    gauss = gaussian_nll(zero, tight, torch.tensor(0.99), zero).item()
    assert abs(nll_floor("gaussian", 0.05, 0.99) - gauss) < 1e-5
    assert abs(nll_floor("laplace", 0.05, 0.99) - laplace_nll(zero, tight, zero).item()) < 1e-5
    # Any error or larger scale costs more.
    assert gaussian_nll(zero, tight, torch.tensor(0.5), torch.tensor([0.01, 0.0])).item() > gauss
    assert laplace_nll(zero, tight * 2, zero).item() > nll_floor("laplace", 0.05, 0.99)


def test_closest_mode_by_endpoint() -> None:
    target = torch.tensor([[[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]])
    means = torch.stack(
        [
            torch.tensor(
                [[1.0, 0.0], [2.0, 0.0], [4.0, 0.0]]
            ),  # best on average, 1 m off at the end
            torch.tensor([[0.0, 0.0], [0.0, 0.0], [3.0, 0.2]]),  # far on the way, 0.2 m at the end
        ]
    ).unsqueeze(0)
    valid = torch.ones(1, 3, dtype=torch.bool)
    assert closest_mode(means, target, valid, "ade").item() == 0
    assert closest_mode(means, target, valid, "fde").item() == 1
    # The last *valid* step is the endpoint: with step 2 invalid, mode 0 is exact at step 1.
    assert closest_mode(means, target, torch.tensor([[True, True, False]]), "fde").item() == 0
