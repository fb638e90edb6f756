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
from golfer.data.batch import Batch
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
