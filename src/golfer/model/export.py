"""Export of a trained GolferModel for deployment with :func:`torch.export.export`.

The exported program takes the eight model-input tensors of a :class:`~golfer.data.batch.Batch`
(inference: fully masked future, no goal tokens) and returns the four output tensors; the batch
size is dynamic. ``torch.export.load`` reads it back without golfer's Python code.
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from golfer.atomic import atomic_path
from golfer.constants import NUM_HISTORY_STEPS
from golfer.data.batch import Batch
from golfer.data.tokens import AGENT_CONTEXT_DIM, AGENT_POINT_DIM, ROAD_CONTEXT_DIM, ROAD_POINT_DIM
from golfer.model.decoder import ModelOutput
from golfer.model.golfer import GolferModel, batch_inputs

OUTPUT_NAMES = ("means", "scales", "correlation", "logits")


class TensorGolfer(nn.Module):
    """Tensor-only wrapper of :class:`GolferModel` for export: inputs and outputs are plain tensors."""

    def __init__(self, model: GolferModel) -> None:
        super().__init__()
        self.model = model

    def forward(
        self, *inputs: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """The tensors of :data:`~golfer.model.golfer.INPUT_NAMES` -> those of :data:`OUTPUT_NAMES`."""
        out = self.model.forward_tensors(*inputs)
        return out.means, out.scales, out.correlation, out.logits


def export_model(
    model: GolferModel, example: Batch, path: str | Path | None = None
) -> torch.export.ExportedProgram:
    """Export ``model`` (in eval mode) with a dynamic batch size; optionally save it atomically.

    Args:
        model: the trained model; it is put in eval mode (BatchNorm uses running statistics).
        example: a batch of the deployment's shapes (A, P, V fixed; B dynamic). Use B >= 2:
            torch.export specialises a size-1 dimension.
        path: where to write the ``.pt2`` archive (tmp file + rename), or None.

    Returns:
        The exported program; call ``program.module()(*batch_inputs(batch))``.
    """
    model.eval()
    wrapper = TensorGolfer(model)
    inputs = batch_inputs(example)
    batch_dim = torch.export.Dim("batch", min=1, max=65536)
    # One spec per tensor, nested once: they all travel through the *inputs parameter.
    dynamic = (tuple({0: batch_dim} for _ in inputs),)
    with torch.no_grad():
        program = torch.export.export(wrapper, inputs, dynamic_shapes=dynamic)
    if path is not None:
        # torch.export.save wants a .pt2 name; atomic_path's temporary name ends in .tmp.
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                torch.export.save(program, fh)
    return program


def run_exported(program: torch.export.ExportedProgram, batch: Batch) -> ModelOutput:
    """Run an exported (or loaded) program on ``batch``."""
    means, scales, correlation, logits = program.module()(*batch_inputs(batch))
    return ModelOutput(means=means, scales=scales, correlation=correlation, logits=logits)


def example_batch(
    num_agents: int, num_polylines: int, num_points: int, num_future_steps: int, seed: int = 0
) -> Batch:
    """Two samples of the padded shapes (A, P, V), for tracing and for checking an exported program.

    The first sample has every slot and token valid, the second only the first half of its agent
    and polyline slots, so that a comparison with the eager model covers the masked paths too.
    The values are seeded noise of driving magnitudes (tens of metres), not a scene.
    """
    g = torch.Generator().manual_seed(seed)
    b, a, p, v, t = 2, num_agents, num_polylines, num_points, NUM_HISTORY_STEPS
    agent_mask = torch.ones(b, a, dtype=torch.bool)
    agent_mask[1, max(1, a // 2) :] = False
    road_mask = torch.ones(b, p, dtype=torch.bool)
    road_mask[1, max(1, p // 2) :] = False
    agent_token_mask = agent_mask.unsqueeze(-1).expand(b, a, t).clone()
    road_token_mask = road_mask.unsqueeze(-1).expand(b, p, v).clone()
    return Batch(
        agent_tokens=torch.randn(b, a, t, AGENT_POINT_DIM, generator=g) * 10.0,
        agent_token_mask=agent_token_mask,
        agent_context=torch.rand(b, a, AGENT_CONTEXT_DIM, generator=g).round(),
        agent_mask=agent_mask,
        road_tokens=torch.randn(b, p, v, ROAD_POINT_DIM, generator=g) * 20.0,
        road_token_mask=road_token_mask,
        road_context=torch.rand(b, p, ROAD_CONTEXT_DIM, generator=g).round(),
        road_mask=road_mask,
        target_future_xy=torch.zeros(b, num_future_steps, 2),
        target_future_mask=torch.zeros(b, num_future_steps, dtype=torch.bool),
        origin_xy=torch.zeros(b, 2, dtype=torch.float64),
        heading=torch.zeros(b, dtype=torch.float64),
        track_ids=torch.arange(b, dtype=torch.int64),
        object_types=torch.ones(b, dtype=torch.int64),
        scenario_ids=("example0", "example1"),
    )
