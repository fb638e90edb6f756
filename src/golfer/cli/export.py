"""``golfer export``: a trained checkpoint as a ``torch.export`` program for deployment."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

HELP = "export a trained checkpoint for deployment (torch.export .pt2 program)"
DESCRIPTION = """\
Export the model of a checkpoint (a .pt file or a run directory: best.pt, else last.pt) as a
torch.export program with a dynamic batch size, so it runs without golfer's Python model code:

    program = torch.export.load("golfer.pt2")
    means, scales, correlation, logits = program.module()(*inputs)

The inputs are the eight tensors of golfer.model.INPUT_NAMES (agent_tokens, agent_token_mask,
agent_context, agent_mask, road_tokens, road_token_mask, road_context, road_mask), padded to the
checkpoint's feature sizes: A = features.max_agents, P = features.max_polylines,
V = features.points_per_polyline (golfer.data.collate(samples, num_agents=A, num_polylines=P)).
The export is checked against the eager model on a random batch before it is written (atomically).

Example:
  golfer export --checkpoint runs/demo --out golfer.pt2
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--checkpoint", required=True, type=Path, help="checkpoint or run dir")
    parser.add_argument("--out", required=True, type=Path, help="the .pt2 file to write")


def run(args: argparse.Namespace) -> int:
    import torch

    from golfer.errors import GolferError
    from golfer.experiment import load_checkpoint
    from golfer.model import example_batch, export_model, run_exported

    loaded = load_checkpoint(args.checkpoint, device="cpu")
    features = loaded.config.features
    example = example_batch(
        features.max_agents,
        features.max_polylines,
        features.points_per_polyline,
        loaded.config.model.num_future_steps,
    )
    export_model(loaded.model, example, args.out)
    with torch.no_grad():
        eager = loaded.model(example)
    # The written archive must compute what the model computes before anyone deploys it.
    exported = run_exported(torch.export.load(args.out), example)
    try:
        torch.testing.assert_close(exported.means, eager.means, rtol=1e-4, atol=1e-4)
        torch.testing.assert_close(exported.logits, eager.logits, rtol=1e-4, atol=1e-4)
    except AssertionError as exc:
        args.out.unlink(missing_ok=True)
        raise GolferError(
            f"{args.out}: the exported program differs from the model: {exc}"
        ) from None
    shapes = {
        "agents": features.max_agents,
        "polylines": features.max_polylines,
        "points_per_polyline": features.points_per_polyline,
    }
    print(json.dumps({"out": str(args.out), "step": loaded.step, "padded_sizes": shapes}))
    return 0
