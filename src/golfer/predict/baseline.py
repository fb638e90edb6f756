"""The constant-velocity baseline, in golfer's predictions format.

Each target moves on from its state at the current step with its current velocity, for the 80
future steps. With several ``speed_factors`` the baseline gives one mode per factor (the
velocity scaled by it), scored by ``exp(-|log factor|)`` normalised per target, so the plain
rollout (factor 1) ranks first and slower/faster variants follow; a factor of 0 ("stays") gets
the score of factor 0.5. The default is the classic single-mode baseline (K = 1, score 1).

Where the velocity at the current step is not finite, the target is taken as standing still.
Targets not valid at the current step roll out from their last valid history state (the time
since that state is added), so every required target receives a prediction.

Legend: R targets of a scenario, K modes, T = 80 future steps.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from golfer.config import check
from golfer.constants import NUM_FUTURE_STEPS, STEP_S
from golfer.errors import DataError
from golfer.predictions import Predictions
from golfer.scenario import Scenario


@dataclass(frozen=True)
class ConstantVelocityConfig:
    """Modes of the constant-velocity baseline.

    Attributes:
        speed_factors: one mode per factor (>= 0): the current velocity scaled by it.
    """

    speed_factors: tuple[float, ...] = (1.0,)

    def __post_init__(self) -> None:
        check(len(self.speed_factors) >= 1, "speed_factors: at least one factor")
        check(
            all(np.isfinite(f) and f >= 0 for f in self.speed_factors),
            "speed_factors: factors must be finite and >= 0",
        )
        check(
            len(set(self.speed_factors)) == len(self.speed_factors),
            "speed_factors: factors must be distinct",
        )

    def mode_scores(self) -> np.ndarray:
        """(K,) float32 normalised scores of the modes."""
        f = np.maximum(np.asarray(self.speed_factors, np.float64), 0.5)
        s = np.exp(-np.abs(np.log(f)))
        return (s / s.sum()).astype(np.float32)


def constant_velocity_scenario(
    scenario: Scenario, config: ConstantVelocityConfig = ConstantVelocityConfig()
) -> Predictions:
    """Constant-velocity predictions of the ``tracks_to_predict`` of one scenario."""
    tracks = scenario.tracks
    idx = scenario.tracks_to_predict
    r = int(idx.shape[0])
    cur = scenario.current_time_index
    valid = tracks.valid[idx, : cur + 1]  # (R, H)
    if r and not valid.any(axis=1).all():
        bad = tracks.ids[idx][~valid.any(axis=1)].tolist()
        raise DataError(
            f"scenario {scenario.scenario_id}: tracks {bad} have no valid state up to the current step"
        )
    # Index of the last valid state up to the current step (the current one where valid).
    last = cur - np.argmax(valid[:, ::-1], axis=1)  # (R,)
    x = tracks.x[idx, last]
    y = tracks.y[idx, last]
    vel = np.stack([tracks.velocity_x[idx, last], tracks.velocity_y[idx, last]], -1).astype(
        np.float64
    )
    vel = np.where(np.isfinite(vel), vel, 0.0)
    factors = np.asarray(config.speed_factors, np.float64)  # (K,)
    # Seconds from the last valid state to each future step 1..80 after the current one.
    dt = ((cur - last)[:, None] + np.arange(1, NUM_FUTURE_STEPS + 1)[None, :]) * STEP_S  # (R, T)
    disp = factors[None, :, None, None] * vel[:, None, None, :] * dt[:, None, :, None]
    traj = np.stack([x, y], -1)[:, None, None, :] + disp  # (R, K, T, 2)
    scores = np.broadcast_to(config.mode_scores(), (r, len(factors)))
    return Predictions(
        scenario_ids=np.full(
            r, scenario.scenario_id, dtype=f"<U{max(1, len(scenario.scenario_id))}"
        ),
        track_ids=tracks.ids[idx].astype(np.int64),
        object_types=tracks.object_types[idx].astype(np.int8),
        trajectories_xy=traj.astype(np.float32),
        scores=np.ascontiguousarray(scores, dtype=np.float32),
    )


def constant_velocity(
    scenarios: Iterable[Scenario], config: ConstantVelocityConfig = ConstantVelocityConfig()
) -> Predictions:
    """Constant-velocity predictions of every scenario's ``tracks_to_predict``.

    Raises:
        DataError: no scenario has a target.
    """
    parts = [constant_velocity_scenario(s, config) for s in scenarios]
    parts = [p for p in parts if p.num_targets]
    if not parts:
        raise DataError("constant velocity: the scenarios hold no tracks_to_predict")
    return Predictions.concatenate(parts)
