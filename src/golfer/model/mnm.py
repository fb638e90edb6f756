"""The MnM (Mix and Match) block, multi-head, in both variants.

Legend: N sets, n tokens per set, D features (D = H heads x E per head).

Token-only variant ``X <- MnM(X, M)``, as in the paper::

    C = Mix(Norm(X), M);  S = Match(C, X) + X;  X = act(Norm(S) W1) W2 + S

Variant with a given query/context vector ``X, C <- MnM(X, C, M)``, as in the paper::

    S = Match(C, X) + X;  C = Mix(Norm(S), M)
    X = act(Norm(S) W1) W2 + S;  C = act(Norm(C) W3) W4 + C

Mix is a masked max- or mean-pool of a linear projection (one context vector per set; each head
pools its own channel slice), Match combines each head of that context with every token by
concatenation or element-wise product followed by a linear map, then an output projection.
Self-attention is the special case Mix = softmax(QK^T / sqrt(E)), Match = matmul with the values:
with ``mix="attention"`` the token-only block *is* a pre-norm transformer block, and the context
variant treats C as one more token of the set (a CLS-style query), so the attention baseline keeps
the width and depth of the MnM network. Its values come from ``Norm(X)``, as in every pre-norm
transformer; the pooling instances match against the raw ``X`` exactly as the paper writes, unless
``match_normalized`` is set: then Match reads ``Norm(X)`` (and ``Norm(C)`` in the context variant),
so that every sub-layer sees normalised inputs as in a pre-norm transformer.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from golfer.model.config import ActivationKind, MatchKind, MixKind, NormKind
from golfer.model.layers import MLP, Norm, masked_max, masked_mean


def _check_kinds(dim: int, num_heads: int, mix: MixKind, match: MatchKind) -> None:
    if dim % num_heads != 0:
        raise ValueError(f"dim {dim} is not divisible by num_heads {num_heads}")
    if mix not in ("max", "mean", "attention"):
        raise ValueError(f"unknown mix {mix!r}")
    if match not in ("concat", "product", "matmul"):
        raise ValueError(f"unknown match {match!r}")
    if (mix == "attention") != (match == "matmul"):
        raise ValueError(f"mix {mix!r} does not go with match {match!r}")


def _zero_padding(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    # Keeps padded rows finite and constant, so no later product or pooling can pick them up.
    return torch.where(mask.unsqueeze(-1), x, torch.zeros_like(x))


class PoolMix(nn.Module):
    """Multi-head pooling Mix: ``C = pool_n(X W + b)`` over the valid tokens (zeros for empty sets).

    Each head pools its own E-channel slice of the projection.
    """

    def __init__(self, dim: int, kind: MixKind) -> None:
        super().__init__()
        if kind not in ("max", "mean"):
            raise ValueError(f"PoolMix takes 'max' or 'mean', got {kind!r}")
        self.kind = kind
        self.proj = nn.Linear(dim, dim)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """x (N, n, D), mask (N, n) -> C (N, D)."""
        y = self.proj(x)
        return masked_max(y, mask) if self.kind == "max" else masked_mean(y, mask)


class PoolMatch(nn.Module):
    """Multi-head Match of one context vector per set with every token of the set.

    With ``V = X W_v`` and, per head h, ``Q_h = C_h W_h + b_h`` (head h of the context informs only
    head h of the tokens): ``concat`` gives ``[V, Q] -> V + Q`` (a linear map of the concatenation),
    ``product`` gives ``V * Q``; an output projection over the heads follows. Per-head maps on the
    token side would compose with ``W_v`` and the output projection into one linear map, so the
    per-token cost stays two D x D products, as for attention's values and output.
    """

    def __init__(self, dim: int, num_heads: int, kind: MatchKind) -> None:
        super().__init__()
        if kind not in ("concat", "product"):
            raise ValueError(f"PoolMatch takes 'concat' or 'product', got {kind!r}")
        self.kind = kind
        self.num_heads = num_heads
        e = dim // num_heads
        self.value = nn.Linear(dim, dim)
        bound = 1.0 / math.sqrt(e)
        self.query_weight = nn.Parameter(torch.empty(num_heads, e, e).uniform_(-bound, bound))
        self.query_bias = nn.Parameter(torch.empty(num_heads, e).uniform_(-bound, bound))
        self.out = nn.Linear(dim, dim)

    def query(self, context: torch.Tensor) -> torch.Tensor:
        """Per-head context map: context (N, D) -> (N, D)."""
        n_sets, dim = context.shape
        c = context.view(n_sets, self.num_heads, dim // self.num_heads)
        q = torch.einsum("nhe,hef->nhf", c, self.query_weight) + self.query_bias
        return q.reshape(n_sets, dim)

    def forward(self, context: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """context (N, D), x (N, n, D) -> (N, n, D)."""
        v = self.value(x)
        q = self.query(context).unsqueeze(1)
        return self.out(v + q if self.kind == "concat" else v * q)


class MultiHeadAttention(nn.Module):
    """Masked multi-head self-attention: Mix = softmax(QK^T / sqrt(E)), Match = matmul with V.

    Parameters are laid out like :class:`torch.nn.MultiheadAttention` (``qkv`` = in_proj,
    ``out`` = out_proj). Padded keys get the most negative finite score rather than -inf.
    """

    def __init__(self, dim: int, num_heads: int) -> None:
        super().__init__()
        self.num_heads = num_heads
        self.qkv = nn.Linear(dim, 3 * dim)
        self.out = nn.Linear(dim, dim)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """x (N, n, D), mask (N, n) -> (N, n, D)."""
        n_sets, n_tokens, dim = x.shape
        h = self.num_heads
        qkv = self.qkv(x).view(n_sets, n_tokens, 3, h, dim // h).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]
        # A set without valid tokens attends over its padding, which keeps the (unused) outputs
        # and their gradients finite.
        key_mask = mask | ~mask.any(dim=-1, keepdim=True)
        # The mask follows q's dtype, which autocast may have lowered.
        bias = torch.zeros(n_sets, 1, 1, n_tokens, dtype=q.dtype, device=x.device)
        bias = bias.masked_fill(~key_mask.view(n_sets, 1, 1, n_tokens), torch.finfo(q.dtype).min)
        y = F.scaled_dot_product_attention(q, k, v, attn_mask=bias)
        return self.out(y.transpose(1, 2).reshape(n_sets, n_tokens, dim))


class MnMBlock(nn.Module):
    """``X <- MnM(X, M)``: a multi-head MnM block over a padded token set.

    With ``mix="attention"`` (and ``match="matmul"``) this is exactly a pre-norm transformer
    encoder block: ``S = MHA(LN(X)) + X; X = W2 act(W1 LN(S)) + S``.
    """

    def __init__(
        self,
        dim: int,
        num_heads: int,
        *,
        mix: MixKind = "max",
        match: MatchKind = "concat",
        norm: NormKind = "layer",
        activation: ActivationKind = "relu",
        mlp_ratio: int = 2,
        match_normalized: bool = False,
    ) -> None:
        super().__init__()
        _check_kinds(dim, num_heads, mix, match)
        self.match_normalized = match_normalized
        self.norm1 = Norm(dim, norm)
        self.attention = MultiHeadAttention(dim, num_heads) if mix == "attention" else None
        self.mix = PoolMix(dim, mix) if mix != "attention" else None
        self.match = PoolMatch(dim, num_heads, match) if mix != "attention" else None
        self.norm2 = Norm(dim, norm)
        self.mlp = MLP(dim, mlp_ratio * dim, dim, activation)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """x (N, n, D), mask (N, n) bool -> (N, n, D) (padded rows zero)."""
        xn = self.norm1(x, mask)
        if self.attention is not None:
            s = self.attention(xn, mask) + x
        else:
            assert self.mix is not None and self.match is not None
            s = self.match(self.mix(xn, mask), xn if self.match_normalized else x) + x
        out = self.mlp(self.norm2(s, mask)) + s
        return _zero_padding(out, mask)


class MnMContextBlock(nn.Module):
    """``X, C <- MnM(X, C, M)``: tokens matched with a given context/query vector per set.

    With ``mix="attention"`` C joins the set as its first token and the pair goes through one
    pre-norm transformer block (the attention baseline of this variant). ``update_tokens=False``
    (a last block whose tokens nobody reads) skips the token MLP and returns X = S; the attention
    instance ignores it, since its one MLP also updates C.
    """

    def __init__(
        self,
        dim: int,
        num_heads: int,
        *,
        mix: MixKind = "max",
        match: MatchKind = "concat",
        norm: NormKind = "layer",
        activation: ActivationKind = "relu",
        mlp_ratio: int = 2,
        update_tokens: bool = True,
        match_normalized: bool = False,
    ) -> None:
        super().__init__()
        _check_kinds(dim, num_heads, mix, match)
        self.joint: MnMBlock | None = None
        if mix == "attention":
            self.joint = MnMBlock(
                dim,
                num_heads,
                mix=mix,
                match=match,
                norm=norm,
                activation=activation,
                mlp_ratio=mlp_ratio,
            )
            return
        # Norms of Match's inputs, only for the pre-norm variant (match_normalized).
        self.norm_x = Norm(dim, norm) if match_normalized else None
        self.norm_c = Norm(dim, norm) if match_normalized else None
        self.match = PoolMatch(dim, num_heads, match)
        self.norm_s = Norm(dim, norm)
        self.mix = PoolMix(dim, mix)
        self.mlp_x = MLP(dim, mlp_ratio * dim, dim, activation) if update_tokens else None
        self.norm_c2 = Norm(dim, norm)
        self.mlp_c = MLP(dim, mlp_ratio * dim, dim, activation)

    def forward(
        self, x: torch.Tensor, c: torch.Tensor, mask: torch.Tensor, c_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """One block.

        Args:
            x: (N, n, D) tokens.
            c: (N, D) context/query vector of each set.
            mask: (N, n) bool valid tokens.
            c_mask: (N,) bool sets whose context counts (BatchNorm statistics only).

        Returns:
            x (N, n, D) with padded rows zero, c (N, D).
        """
        if self.joint is not None:
            z = torch.cat([c.unsqueeze(1), x], dim=1)
            z_mask = torch.cat([c_mask.unsqueeze(1), mask], dim=1)
            z = self.joint(z, z_mask)
            return z[:, 1:], z[:, 0]
        if self.norm_x is not None and self.norm_c is not None:
            s = self.match(self.norm_c(c, c_mask), self.norm_x(x, mask)) + x
        else:
            s = self.match(c, x) + x
        sn = self.norm_s(s, mask)
        c_new = self.mix(sn, mask)
        x_new = _zero_padding(s if self.mlp_x is None else self.mlp_x(sn) + s, mask)
        c_new = self.mlp_c(self.norm_c2(c_new, c_mask)) + c_new
        return x_new, c_new
