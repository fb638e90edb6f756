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


def random_batch(seed: int, b: int = 12, m: int = 4, k: int = 6, a: int = 10) -> dict[str, Any]:
    """Random scenes with near-miss predictions, ties, invalid steps and padding."""
    rng = np.random.default_rng(seed)
    t = np.arange(91)
    speed = rng.uniform(0, 15, (b, a))
    h0 = rng.uniform(-np.pi, np.pi, (b, a))
    yaw = rng.uniform(-0.05, 0.05, (b, a))
    heading = h0[..., None] + yaw[..., None] * (t - 10)
    step = speed[..., None, None] * 0.1 * np.stack([np.cos(heading), np.sin(heading)], -1)
    xy = np.cumsum(step, axis=2) + rng.uniform(-10, 10, (b, a, 1, 2))
    gt = np.zeros((b, a, 91, 7), np.float32)
    gt[..., :2] = xy
    gt[..., 2] = rng.uniform(1, 5, (b, a, 1))
    gt[..., 3] = rng.uniform(0.5, 2.2, (b, a, 1))
    gt[..., 4] = heading
    gt[..., 5:7] = step / 0.1
    valid = rng.uniform(size=(b, a, 91)) > 0.1
    valid[:, -1] = False  # padding agent
    idx = np.stack([rng.permutation(a - 1)[:m] for _ in range(b)])[..., None]
    mask = rng.uniform(size=(b, m, 1)) > 0.15
    tsteps = np.arange(15, 91, 5)
    gt_p = gt[np.arange(b)[:, None], idx[..., 0]][:, :, tsteps, :2]  # (b, m, 16, 2)
    noise = rng.normal(0, rng.uniform(0.1, 3, (b, m, k, 1, 1)), (b, m, k, 16, 2))
    pred = (gt_p[:, :, None] + np.cumsum(noise * 0.3, axis=3))[:, :, :, None].astype(np.float32)
    score = (rng.integers(0, 5, (b, m, k)) / 5.0).astype(np.float32)
    otype = rng.integers(0, 5, (b, a))
    return {
        "prediction_trajectory": pred,
        "prediction_score": score,
        "ground_truth_trajectory": gt,
        "ground_truth_is_valid": valid,
        "prediction_ground_truth_indices": idx.astype(np.int64),
        "prediction_ground_truth_indices_mask": mask,
        "object_type": otype,
    }


@pytest.fixture(scope="session")
def build() -> SimpleNamespace:
    """The builders above (test modules cannot import conftest under importlib mode)."""
    return SimpleNamespace(
        straight_agents=straight_agents,
        op_inputs=op_inputs,
        gt_predictions=gt_predictions,
        track_steps=TRACK_STEPS,
        random_batch=random_batch,
    )
