"""The Golfer network: MnM blocks, hierarchical encoder, masked goal conditioning, GMM decoder, loss,
and the one step (goal sampling, forward, loss) that training, validation and inference share."""

from golfer.model.config import PRESETS, ModelConfig, model_preset
from golfer.model.decoder import ModelOutput
from golfer.model.export import example_batch, export_model, run_exported
from golfer.model.goal import (
    GoalConditioning,
    GoalTokens,
    build_goal_tokens,
    no_goal,
    sample_goal_conditioning,
)
from golfer.model.golfer import (
    INPUT_NAMES,
    GolferModel,
    batch_inputs,
    count_parameters,
    parameter_breakdown,
)
from golfer.model.loss import (
    LossTerms,
    closest_mode,
    gaussian_nll,
    golfer_loss,
    laplace_nll,
    nll_floor,
)
from golfer.model.mnm import MnMBlock, MnMContextBlock
from golfer.model.step import StepResult, step

__all__ = [
    "INPUT_NAMES",
    "PRESETS",
    "GoalConditioning",
    "GoalTokens",
    "GolferModel",
    "LossTerms",
    "MnMBlock",
    "MnMContextBlock",
    "ModelConfig",
    "ModelOutput",
    "StepResult",
    "batch_inputs",
    "build_goal_tokens",
    "closest_mode",
    "count_parameters",
    "example_batch",
    "export_model",
    "gaussian_nll",
    "golfer_loss",
    "laplace_nll",
    "model_preset",
    "nll_floor",
    "no_goal",
    "parameter_breakdown",
    "run_exported",
    "sample_goal_conditioning",
    "step",
]
