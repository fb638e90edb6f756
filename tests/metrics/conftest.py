"""Builders of small official-op inputs for the metric tests."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

T = 91
TRACK_STEPS = np.arange(15, 91, 5)


def straight_agents(
    num_agents: int,
    *,
    speed: float | np.ndarray = 5.0,
    heading: float | np.ndarray = 0.0,
    spacing_m: float = 100.0,
    length: float = 4.5,
    width: float = 2.0,
) -> tuple[np.ndarray, np.ndarray]:
    """(A, 91, 7) GT of agents driving straight at constant speed, 100 m apart, all valid."""
    speed = np.broadcast_to(np.asarray(speed, np.float64), (num_agents,))
    heading = np.broadcast_to(np.asarray(heading, np.float64), (num_agents,))
    t = (np.arange(T) - 10) * 0.1
    gt = np.zeros((num_agents, T, 7), np.float32)
    gt[:, :, 0] = (
        np.arange(num_agents)[:, None] * spacing_m + np.cos(heading)[:, None] * speed[:, None] * t
    )
    gt[:, :, 1] = np.sin(heading)[:, None] * speed[:, None] * t
    gt[:, :, 2] = length
    gt[:, :, 3] = width
    gt[:, :, 4] = heading[:, None]
    gt[:, :, 5] = (np.cos(heading) * speed)[:, None]
    gt[:, :, 6] = (np.sin(heading) * speed)[:, None]
    return gt, np.ones((num_agents, T), bool)


def op_inputs(
    gt: np.ndarray,
    valid: np.ndarray,
    pred: np.ndarray,
    score: np.ndarray,
    object_type: np.ndarray | int = 1,
    indices: np.ndarray | None = None,
) -> dict[str, Any]:
    """Op arguments for one scenario; pred (M, K, P, 2) marginal groups (N = 1)."""
    m = pred.shape[0]
    idx = np.arange(m) if indices is None else np.asarray(indices)
    a = gt.shape[0]
    otype = np.broadcast_to(np.asarray(object_type, np.int64), (a,))
    return {
        "prediction_trajectory": pred[None, :, :, None].astype(np.float32),
        "prediction_score": np.asarray(score, np.float32).reshape(1, m, -1),
        "ground_truth_trajectory": gt[None].astype(np.float32),
        "ground_truth_is_valid": valid[None],
        "prediction_ground_truth_indices": idx.reshape(1, m, 1).astype(np.int64),
        "prediction_ground_truth_indices_mask": np.ones((1, m, 1), bool),
        "object_type": otype[None].copy(),
    }


def gt_predictions(gt: np.ndarray, k: int = 6) -> np.ndarray:
    """(A, K, 16, 2) predictions equal to the GT at track steps 15..90 in every mode."""
    xy = gt[:, TRACK_STEPS, :2].astype(np.float64)
    return np.repeat(xy[:, None], k, axis=1)


@pytest.fixture
def build() -> SimpleNamespace:
    """The builders above (test modules cannot import conftest under importlib mode)."""
    return SimpleNamespace(
        straight_agents=straight_agents,
        op_inputs=op_inputs,
        gt_predictions=gt_predictions,
        track_steps=TRACK_STEPS,
    )
