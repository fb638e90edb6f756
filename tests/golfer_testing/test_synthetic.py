from __future__ import annotations

import torch

from golfer.data.tokens import AGENT_VALID, AGENT_X
from golfer_testing.synthetic import random_batch


def test_random_batch_is_valid_and_reproducible() -> None:
    a = random_batch(3, 5, 7, 4, generator=torch.Generator().manual_seed(1))
    b = random_batch(3, 5, 7, 4, generator=torch.Generator().manual_seed(1))
    assert torch.equal(a.agent_tokens, b.agent_tokens)
    assert a.agent_mask[:, 0].all()
    assert a.agent_token_mask[:, 0, -1].all()  # the target's current state
    assert torch.equal(a.agent_tokens[..., AGENT_VALID].bool(), a.agent_token_mask)
    assert not a.agent_tokens[~a.agent_token_mask].any()  # padding is zero
    # The target's current position is the frame origin.
    assert torch.equal(a.agent_tokens[:, 0, -1, AGENT_X], torch.zeros(3))


def test_full_batch_has_no_padding() -> None:
    batch = random_batch(2, 3, 4, 5, full=True)
    for mask in (batch.agent_token_mask, batch.road_token_mask, batch.target_future_mask):
        assert mask.all()
