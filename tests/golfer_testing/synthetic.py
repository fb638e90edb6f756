"""Random but valid :class:`~golfer.data.batch.Batch` objects, for tests and benchmarks.

The values are not a driving scene; they have the layout, masks and magnitudes of real batches
(positions of tens of metres, one-hot contexts, padded slots), which is what shape, masking and
speed checks need.
"""

from __future__ import annotations

import numpy as np
import torch

from golfer.constants import NUM_FUTURE_STEPS, NUM_HISTORY_STEPS, NUM_OBJECT_TYPES, STEP_S
from golfer.data.batch import Batch
from golfer.data.tokens import (
    AGENT_POINT_DIM,
    AGENT_SIZE,
    AGENT_VX,
    AGENT_VY,
    AGENT_X,
    AGENT_Y,
    NO_SIGNAL,
    ROAD_CTX_KIND,
    ROAD_POINT_DIM,
    ROAD_X,
    ROAD_Y,
    agent_context,
    encode_agent_tokens,
    encode_road_tokens,
    history_time_s,
    road_context,
)


def random_batch(
    batch_size: int = 4,
    num_agents: int = 8,
    num_polylines: int = 16,
    num_points: int = 10,
    *,
    num_future_steps: int = NUM_FUTURE_STEPS,
    generator: torch.Generator | None = None,
    device: torch.device | str = "cpu",
    full: bool = False,
) -> Batch:
    """A valid random batch: agent 0 in use with a valid current state, other slots partly padded.

    Args:
        batch_size, num_agents, num_polylines, num_points: B, A, P, V.
        num_future_steps: T of the target future.
        generator: CPU generator for reproducible draws.
        device: where the tensors live.
        full: every slot and token valid (benchmarks of dense scenes).
    """
    g = generator
    b, a, p, v, t = batch_size, num_agents, num_polylines, num_points, NUM_HISTORY_STEPS

    def rand(*shape: int) -> torch.Tensor:
        return torch.rand(shape, generator=g)

    def randn(*shape: int) -> torch.Tensor:
        return torch.randn(shape, generator=g)

    # One draw per token channel (the time and valid ones unused), as the batches always were.
    state = randn(b, a, t, AGENT_POINT_DIM) * 5.0
    heading = rand(b, a, t) * 6.2832
    time_s = torch.from_numpy(history_time_s(t)).float()
    # The target drives along a parabola through the origin: its history and its future are one
    # motion, so a model can learn the future from the inputs.
    speed = rand(b, 1) * 15.0
    curvature = randn(b, 1) * 0.005  # 1/m

    def along(time_s: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        travelled = speed * time_s
        return travelled, 0.5 * curvature * travelled.square()

    hist_x, hist_y = along(time_s)
    state[:, 0, :, AGENT_X] = hist_x
    state[:, 0, :, AGENT_Y] = hist_y
    state[:, 0, :, AGENT_VX] = speed
    state[:, 0, :, AGENT_VY] = curvature * speed * hist_x
    heading[:, 0] = 0.0
    if full:
        agent_token_mask = torch.ones(b, a, t, dtype=torch.bool)
        agent_mask = torch.ones(b, a, dtype=torch.bool)
        road_token_mask = torch.ones(b, p, v, dtype=torch.bool)
        road_mask = torch.ones(b, p, dtype=torch.bool)
        future_mask = torch.ones(b, num_future_steps, dtype=torch.bool)
    else:
        agent_token_mask = rand(b, a, t) < 0.8
        agent_token_mask[:, :, -1] = True
        agent_mask = rand(b, a) < 0.7
        agent_mask[:, 0] = True
        road_token_mask = rand(b, p, v) < 0.8
        road_token_mask[..., 0] = True
        road_mask = rand(b, p) < 0.7
        future_mask = rand(b, num_future_steps) < 0.9
    agent_token_mask &= agent_mask.unsqueeze(-1)
    road_token_mask &= road_mask.unsqueeze(-1)
    agent_tokens = encode_agent_tokens(
        torch.empty(b, a, t, AGENT_POINT_DIM),
        agent_token_mask,
        xy=(state[..., AGENT_X], state[..., AGENT_Y]),
        velocity_xy=(state[..., AGENT_VX], state[..., AGENT_VY]),
        heading=heading,
        size=state[..., AGENT_SIZE],
        time_s=time_s,
    )
    types = torch.randint(1, NUM_OBJECT_TYPES, (b, a), generator=g)
    no_sdc = torch.zeros(b, a, dtype=torch.bool)
    context = agent_context(types.numpy(), no_sdc.numpy(), agent_mask.numpy())

    road_xy = randn(b, p, v, ROAD_POINT_DIM) * 20.0
    angle = rand(b, p, v) * 6.2832
    road_tokens = encode_road_tokens(
        torch.empty(b, p, v, ROAD_POINT_DIM),
        road_token_mask,
        xy=(road_xy[..., ROAD_X], road_xy[..., ROAD_Y]),
        direction_xy=(angle.cos(), angle.sin()),
    )
    num_kinds = ROAD_CTX_KIND.stop - ROAD_CTX_KIND.start
    kinds = torch.randint(0, num_kinds, (b, p), generator=g).numpy()
    road = road_context(
        kinds,
        np.zeros_like(kinds),
        np.full_like(kinds, NO_SIGNAL),
        np.zeros(kinds.shape, np.float32),
        road_mask.numpy(),
    )

    fut_x, fut_y = along(torch.arange(1, num_future_steps + 1).float() * STEP_S)
    future = torch.stack([fut_x, fut_y], dim=-1)
    future = torch.where(future_mask.unsqueeze(-1), future, 0.0)
    batch = Batch(
        agent_tokens=agent_tokens,
        agent_token_mask=agent_token_mask,
        agent_context=torch.from_numpy(context),
        agent_mask=agent_mask,
        road_tokens=road_tokens,
        road_token_mask=road_token_mask,
        road_context=torch.from_numpy(road),
        road_mask=road_mask,
        target_future_xy=future,
        target_future_mask=future_mask,
        origin_xy=randn(b, 2).double() * 100.0,
        heading=rand(b).double() * 6.2832,
        track_ids=torch.arange(b, dtype=torch.int64),
        object_types=types[:, 0].clone(),
        scenario_ids=tuple(f"random{i:04d}" for i in range(b)),
    )
    return batch.to(device) if str(device) != "cpu" else batch
