from __future__ import annotations

from pathlib import Path

import pytest
import torch

from golfer.model.layers import MaskedBatchNorm, Norm, masked_max, masked_mean


def test_masked_pooling_by_hand() -> None:
    x = torch.tensor(
        [[[1.0, -5.0], [3.0, 2.0], [100.0, 100.0]], [[7.0, 7.0], [8.0, 8.0], [9.0, 9.0]]]
    )
    mask = torch.tensor([[True, True, False], [False, False, False]])
    assert torch.equal(masked_max(x, mask), torch.tensor([[3.0, 2.0], [0.0, 0.0]]))
    assert torch.equal(masked_mean(x, mask), torch.tensor([[2.0, -1.5], [0.0, 0.0]]))


def test_masked_pooling_ignores_inf_and_nan_padding() -> None:
    x = torch.tensor([[[1.0], [float("inf")], [float("nan")]]])
    mask = torch.tensor([[True, False, False]])
    assert masked_max(x, mask).item() == 1.0
    assert masked_mean(x, mask).item() == 1.0


def test_masked_batchnorm_matches_batchnorm_on_valid_tokens(generator: torch.Generator) -> None:
    x = torch.randn(4, 6, 3, generator=generator) * 3 + 1
    mask = torch.rand(4, 6, generator=generator) < 0.6
    ours = MaskedBatchNorm(3)
    ref = torch.nn.BatchNorm1d(3)
    padded = torch.where(mask.unsqueeze(-1), x, torch.full_like(x, 1e6))
    y = ours(padded, mask)
    y_ref = ref(x[mask])
    torch.testing.assert_close(y[mask], y_ref)
    torch.testing.assert_close(ours.running_mean, ref.running_mean)
    torch.testing.assert_close(ours.running_var, ref.running_var)
    ours.eval()
    ref.eval()
    torch.testing.assert_close(ours(x, mask)[mask], ref(x[mask]))


def test_masked_batchnorm_without_valid_tokens_keeps_running_stats() -> None:
    bn = MaskedBatchNorm(2)
    y = bn(torch.randn(3, 2), torch.zeros(3, dtype=torch.bool))
    assert torch.isfinite(y).all()
    assert torch.equal(bn.running_mean, torch.zeros(2))
    assert torch.equal(bn.running_var, torch.ones(2))


@pytest.mark.parametrize("kind", ["layer", "batch"])
def test_norm_dispatch(kind: str) -> None:
    norm = Norm(5, kind)  # type: ignore[arg-type]
    x = torch.randn(7, 5)
    y = norm(x, torch.ones(7, dtype=torch.bool))
    # Both normalise each feature (batch) or each token (layer) to zero mean.
    axis = -1 if kind == "layer" else 0
    mean = y.mean(dim=axis)
    torch.testing.assert_close(mean, torch.zeros_like(mean), atol=1e-5, rtol=0)


def _bn_rank_main(rank: int, world: int, init_file: str, out_dir: str) -> None:
    import torch.distributed as dist

    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    try:
        x, mask = _bn_inputs()
        bn = MaskedBatchNorm(3)
        mine = slice(rank * 2, rank * 2 + 2)
        xr = x[mine].clone().requires_grad_(True)
        y = bn(xr, mask[mine])
        (y * torch.arange(3.0)).sum().backward()
        torch.save(
            {"y": y.detach(), "grad": xr.grad, "running_mean": bn.running_mean},
            f"{out_dir}/rank{rank}.pt",
        )
        # Neither rank may tear the group down while the other is still inside a collective.
        dist.barrier()
    finally:
        dist.destroy_process_group()


def _bn_inputs() -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(3)
    x = torch.randn(4, 5, 3, generator=g) * 2 + 1
    mask = torch.rand(4, 5, generator=g) > 0.3
    return x, mask


@pytest.mark.slow
def test_masked_batchnorm_synchronises_across_ranks(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Spawned ranks import this module by name; under plain pytest (import mode importlib) the
    # repository root must be on their path.
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[2]))
    torch.multiprocessing.spawn(
        _bn_rank_main, args=(2, str(tmp_path / "init"), str(tmp_path)), nprocs=2, join=True
    )
    x, mask = _bn_inputs()
    x = x.clone().requires_grad_(True)
    bn = MaskedBatchNorm(3)
    y = bn(x, mask)
    (y * torch.arange(3.0)).sum().backward()
    assert x.grad is not None
    for rank in range(2):
        got = torch.load(tmp_path / f"rank{rank}.pt", weights_only=True)
        mine = slice(rank * 2, rank * 2 + 2)
        torch.testing.assert_close(got["y"], y.detach()[mine])
        torch.testing.assert_close(got["grad"], x.grad[mine])
        torch.testing.assert_close(got["running_mean"], bn.running_mean)
