from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from golfer_testing.synthetic import random_batch

from golfer.errors import DataError
from golfer.model import GolferModel, ModelOutput, model_preset
from golfer.predict.inference import output_to_predictions, predict_batches


def test_agent_frame_to_world_and_softmax_scores() -> None:
    batch = random_batch(batch_size=1, generator=torch.Generator().manual_seed(0))
    batch = batch.__class__(
        **{
            **batch.__dict__,
            "origin_xy": torch.tensor([[10.0, 5.0]], dtype=torch.float64),
            "heading": torch.tensor([math.pi / 2], dtype=torch.float64),
        }
    )
    means = torch.zeros(1, 2, 80, 2)
    means[0, 0, :, 0] = torch.arange(80, dtype=torch.float32)  # mode 0 drives straight ahead
    means[0, 1, :, 1] = 1.0  # mode 1 sits 1 m to the left
    output = ModelOutput(
        means=means,
        scales=torch.ones(1, 2, 80, 2),
        correlation=torch.zeros(1, 2, 80),
        logits=torch.tensor([[0.0, math.log(3.0)]]),
    )
    pred = output_to_predictions(output, batch)
    # heading +90 degrees: ahead is world +y, left is world -x
    np.testing.assert_allclose(pred.trajectories_xy[0, 0, :, 0], 10.0, atol=1e-5)
    np.testing.assert_allclose(pred.trajectories_xy[0, 0, :, 1], 5.0 + np.arange(80), atol=1e-4)
    np.testing.assert_allclose(pred.trajectories_xy[0, 1], np.tile([9.0, 5.0], (80, 1)), atol=1e-5)
    np.testing.assert_allclose(pred.scores, [[0.25, 0.75]], atol=1e-6)
    assert pred.scenario_ids.tolist() == list(batch.scenario_ids)


def test_predict_batches_covers_every_target() -> None:
    torch.manual_seed(0)
    model = GolferModel(model_preset("small", hidden_dim=16, decoder_hidden_dim=16)).train()
    g = torch.Generator().manual_seed(1)
    batches = [random_batch(batch_size=3, generator=g), random_batch(batch_size=2, generator=g)]
    batches[1] = batches[1].__class__(
        **{**batches[1].__dict__, "track_ids": batches[1].track_ids + 1000}
    )
    pred = predict_batches(model, batches, "cpu")
    assert not model.training
    assert pred.trajectories_xy.shape == (5, 6, 80, 2)
    np.testing.assert_allclose(pred.scores.sum(axis=1), 1.0, rtol=1e-5)
    with pytest.raises(DataError, match="no samples"):
        predict_batches(model, [], "cpu")
