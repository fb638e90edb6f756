"""Pictures of a model's predictions on the first validation scenarios, for TensorBoard."""

from __future__ import annotations

import itertools
import logging

import torch

from golfer.errors import DataError, MissingDependencyError
from golfer.experiment.config import ExperimentConfig
from golfer.train.tensorboard import ScalarWriter

log = logging.getLogger(__name__)


def log_prediction_pictures(
    writer: ScalarWriter,
    model: torch.nn.Module,
    config: ExperimentConfig,
    step: int,
    device: torch.device,
) -> int:
    """Draw the predictions of the first ``train.val_pictures`` validation scenarios as
    ``val/prediction_<i>`` images at ``step``; returns how many were drawn.

    Without matplotlib (the viz extra) nothing is drawn, with a warning. The model is left in
    eval mode.
    """
    n = config.train.val_pictures
    if not n or not config.train.val_data:
        return 0
    from golfer.data import iter_scenario_batches
    from golfer.io import read_scenarios
    from golfer.predict.inference import predict_batches
    from golfer.viz.draw import render_rgb

    scenarios = list(itertools.islice(read_scenarios(config.train.val_data), n))
    batches = iter_scenario_batches(scenarios, config.features, config.train.val_batch_size)
    try:
        predictions = predict_batches(model, batches, device)
    except DataError:
        return 0  # no target could be featurised: nothing to draw
    try:
        for i, scenario in enumerate(scenarios):
            image = render_rgb(scenario, predictions)
            writer.add_image(f"val/prediction_{i}", image, step, dataformats="HWC")
    except MissingDependencyError as exc:
        log.warning("no prediction pictures in TensorBoard: %s", exc)
        return 0
    return len(scenarios)
