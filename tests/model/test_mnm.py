from __future__ import annotations

import itertools

import pytest
import torch
from torch import nn

from golfer.model.mnm import MnMBlock, MnMContextBlock

KINDS = [
    ("max", "concat"),
    ("max", "product"),
    ("mean", "concat"),
    ("mean", "product"),
    ("attention", "matmul"),
]


def _sets(
    generator: torch.Generator, n_sets: int = 5, n: int = 7, d: int = 8
) -> tuple[torch.Tensor, torch.Tensor]:
    x = torch.randn(n_sets, n, d, generator=generator)
    mask = torch.rand(n_sets, n, generator=generator) < 0.6
    mask[0] = False  # one set without valid tokens
    mask[1] = True
    mask[2, 0] = True
    return x, mask


def _wild(x: torch.Tensor, mask: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    noise = torch.randn(x.shape, generator=generator) * 1e3
    return torch.where(mask.unsqueeze(-1), x, noise)


@pytest.mark.parametrize(
    ("mix", "match", "norm"), [(*k, n) for k, n in itertools.product(KINDS, ["layer", "batch"])]
)
def test_padding_never_reaches_valid_outputs(
    mix: str, match: str, norm: str, generator: torch.Generator
) -> None:
    block = MnMBlock(8, 2, mix=mix, match=match, norm=norm)  # type: ignore[arg-type]
    ctx_block = MnMContextBlock(8, 2, mix=mix, match=match, norm=norm)  # type: ignore[arg-type]
    x, mask = _sets(generator)
    c = torch.randn(5, 8, generator=generator)
    c_mask = torch.ones(5, dtype=torch.bool)
    y1 = block(x, mask)
    y2 = block(_wild(x, mask, generator), mask)
    torch.testing.assert_close(y1[mask], y2[mask])
    assert torch.equal(y1[~mask], torch.zeros_like(y1[~mask]))
    (x1, c1), (x2, c2) = (
        ctx_block(x, c, mask, c_mask),
        ctx_block(_wild(x, mask, generator), c, mask, c_mask),
    )
    torch.testing.assert_close(x1[mask], x2[mask])
    torch.testing.assert_close(c1, c2)
    assert torch.isfinite(c1).all()


@pytest.mark.parametrize(("mix", "match"), KINDS)
def test_token_permutation_equivariance(mix: str, match: str, generator: torch.Generator) -> None:
    block = MnMBlock(8, 4, mix=mix, match=match)  # type: ignore[arg-type]
    ctx_block = MnMContextBlock(8, 4, mix=mix, match=match)  # type: ignore[arg-type]
    x, mask = _sets(generator)
    c = torch.randn(5, 8, generator=generator)
    c_mask = torch.ones(5, dtype=torch.bool)
    perm = torch.randperm(x.shape[1], generator=generator)
    torch.testing.assert_close(block(x, mask)[:, perm], block(x[:, perm], mask[:, perm]))
    x1, c1 = ctx_block(x, c, mask, c_mask)
    x2, c2 = ctx_block(x[:, perm], c, mask[:, perm], c_mask)
    torch.testing.assert_close(x1[:, perm], x2)
    torch.testing.assert_close(c1, c2)


def _reference_pool_block(
    block: MnMBlock, x: torch.Tensor, mask: torch.Tensor, heads: int, normalized: bool = False
) -> torch.Tensor:
    """The block's equations written out with plain tensor maths, one head at a time."""
    assert block.mix is not None and block.match is not None
    ln1, ln2 = block.norm1.layer, block.norm2.layer
    assert ln1 is not None and ln2 is not None
    xn = ln1(x)
    proj = block.mix.proj(xn)
    context = torch.stack(
        [
            proj[i][mask[i]].max(dim=0).values if mask[i].any() else torch.zeros(x.shape[-1])
            for i in range(len(x))
        ]
    )
    m = block.match
    # Match(C, X) reads the raw tokens, as the paper writes; Norm(X) in the pre-norm variant.
    v = m.value(xn if normalized else x)
    e = x.shape[-1] // heads
    outs = []
    for h in range(heads):
        vh, ch = v[..., h * e : (h + 1) * e], context[:, None, h * e : (h + 1) * e]
        qh = ch @ m.query_weight[h] + m.query_bias[h]
        if m.kind == "concat":
            # a linear map of [V, Q] whose V block is the identity (W_v already maps V)
            w = torch.cat([torch.eye(e), torch.eye(e)], dim=0)
            outs.append(torch.cat([vh, qh.expand_as(vh)], dim=-1) @ w)
        else:
            outs.append(vh * qh)
    s = m.out(torch.cat(outs, dim=-1)) + x
    out = block.mlp.fc2(torch.relu(block.mlp.fc1(ln2(s)))) + s
    return torch.where(mask.unsqueeze(-1), out, 0.0)


@pytest.mark.parametrize("match", ["concat", "product"])
@pytest.mark.parametrize("normalized", [False, True])
def test_pool_block_equals_its_equations(
    match: str, normalized: bool, generator: torch.Generator
) -> None:
    block = MnMBlock(8, 2, mix="max", match=match, match_normalized=normalized)  # type: ignore[arg-type]
    x, mask = _sets(generator)
    expected = _reference_pool_block(block, x, mask, heads=2, normalized=normalized)
    torch.testing.assert_close(block(x, mask), expected)


class _PreNormTransformer(nn.Module):
    """A textbook pre-norm transformer encoder block built from torch.nn parts."""

    def __init__(self, d: int, heads: int, ffn: int) -> None:
        super().__init__()
        self.ln1 = nn.LayerNorm(d)
        self.attn = nn.MultiheadAttention(d, heads, batch_first=True)
        self.ln2 = nn.LayerNorm(d)
        self.mlp = nn.Sequential(nn.Linear(d, ffn), nn.ReLU(), nn.Linear(ffn, d))

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        h = self.ln1(x)
        s = x + self.attn(h, h, h, key_padding_mask=~mask, need_weights=False)[0]
        return s + self.mlp(self.ln2(s))


def _copy_into_reference(block: MnMBlock, ref: _PreNormTransformer) -> None:
    assert block.attention is not None
    with torch.no_grad():
        ref.attn.in_proj_weight.copy_(block.attention.qkv.weight)
        ref.attn.in_proj_bias.copy_(block.attention.qkv.bias)
        ref.attn.out_proj.weight.copy_(block.attention.out.weight)
        ref.attn.out_proj.bias.copy_(block.attention.out.bias)
        ref.ln1.load_state_dict(block.norm1.layer.state_dict())  # type: ignore[union-attr]
        ref.ln2.load_state_dict(block.norm2.layer.state_dict())  # type: ignore[union-attr]
        ref.mlp[0].load_state_dict(block.mlp.fc1.state_dict())
        ref.mlp[2].load_state_dict(block.mlp.fc2.state_dict())


def test_attention_instance_is_a_pre_norm_transformer_block(generator: torch.Generator) -> None:
    block = MnMBlock(8, 2, mix="attention", match="matmul", mlp_ratio=3)
    ref = _PreNormTransformer(8, 2, 24)
    _copy_into_reference(block, ref)
    x, mask = _sets(generator)
    keep = mask.any(dim=1)  # MultiheadAttention returns NaN for sets with nothing to attend to
    ours = block(x, mask)[keep]
    theirs = ref(x[keep], mask[keep])
    torch.testing.assert_close(ours[mask[keep]], theirs[mask[keep]])


def test_attention_context_block_treats_the_context_as_a_token(generator: torch.Generator) -> None:
    ctx_block = MnMContextBlock(8, 2, mix="attention", match="matmul")
    assert ctx_block.joint is not None
    ref = _PreNormTransformer(8, 2, 16)
    _copy_into_reference(ctx_block.joint, ref)
    x, mask = _sets(generator)
    c = torch.randn(5, 8, generator=generator)
    x_out, c_out = ctx_block(x, c, mask, torch.ones(5, dtype=torch.bool))
    z = ref(
        torch.cat([c[:, None], x], dim=1),
        torch.cat([torch.ones(5, 1, dtype=torch.bool), mask], dim=1),
    )
    torch.testing.assert_close(c_out, z[:, 0])
    torch.testing.assert_close(x_out[mask], z[:, 1:][mask])


def test_context_block_uses_the_context(generator: torch.Generator) -> None:
    ctx_block = MnMContextBlock(8, 2, mix="max", match="product")
    x, mask = _sets(generator)
    c = torch.randn(5, 8, generator=generator)
    c_mask = torch.ones(5, dtype=torch.bool)
    x1, c1 = ctx_block(x, c, mask, c_mask)
    # LayerNorm ignores shifts and scales of c, so draw a new one.
    x2, c2 = ctx_block(x, torch.randn(5, 8, generator=generator), mask, c_mask)
    assert not torch.allclose(x1[mask], x2[mask])
    assert not torch.allclose(c1[1], c2[1])
    # An empty set pools to zeros: its context output depends on nothing but the weights.
    assert torch.equal(c1[0], c2[0])


def test_rejects_mismatched_kinds() -> None:
    with pytest.raises(ValueError, match="does not go with"):
        MnMBlock(8, 2, mix="attention", match="concat")
    with pytest.raises(ValueError, match="divisible"):
        MnMBlock(8, 3)
