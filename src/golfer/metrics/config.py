"""Configuration of the WOMD motion metrics (``MotionMetricsConfig`` of the official protos).

The official config stores every threshold as a 32-bit float; :meth:`MetricsConfig.as_float32`
gives the values the official code effectively compares against (1.8 is 1.7999999523...), and the
metric code uses those, so a value given here as ``1.8`` behaves exactly like the official one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from golfer.config import check
from golfer.constants import ObjectType
from golfer.errors import ConfigError


@dataclass(frozen=True)
class StepConfig:
    """One measurement horizon.

    Attributes:
        measurement_step: prediction-step index (2 Hz) of the horizon, e.g. 5 for 3 s.
        lateral_miss_threshold: metres, across the ground-truth heading at that step.
        longitudinal_miss_threshold: metres, along the ground-truth heading at that step.
    """

    measurement_step: int
    lateral_miss_threshold: float
    longitudinal_miss_threshold: float

    def __post_init__(self) -> None:
        check(self.measurement_step >= 0, "measurement_step: must be >= 0")
        check(self.lateral_miss_threshold > 0, "lateral_miss_threshold: must be > 0")
        check(self.longitudinal_miss_threshold > 0, "longitudinal_miss_threshold: must be > 0")


@dataclass(frozen=True)
class MetricsConfig:
    """What the official ``MotionMetricsConfig`` holds, plus the trajectory-classifier version.

    Attributes:
        track_steps_per_second: ground-truth rate (10 Hz).
        prediction_steps_per_second: rate of predicted points (2 Hz); must divide the track rate.
        track_history_samples: past steps; also the index of the current step (10).
        track_future_samples: future steps of the ground truth (80).
        speed_lower_bound, speed_upper_bound: m/s; the speed-scale ramp between them.
        speed_scale_lower, speed_scale_upper: miss-threshold scale below/above the ramp.
        step_configurations: the measurement horizons (breakdowns are per horizon).
        max_predictions: only the first this many joint predictions (by index) count.
        trajectory_classifier: ``"2024"`` (current official classifier, used since the 2024
            challenge) or ``"2022"`` (the one of the 2022/2023 leaderboards) for mAP bucketing.
    """

    track_steps_per_second: int = 10
    prediction_steps_per_second: int = 2
    track_history_samples: int = 10
    track_future_samples: int = 80
    speed_lower_bound: float = 1.4
    speed_upper_bound: float = 11.0
    speed_scale_lower: float = 0.5
    speed_scale_upper: float = 1.0
    step_configurations: tuple[StepConfig, ...] = (
        StepConfig(5, 1.0, 2.0),
        StepConfig(9, 1.8, 3.6),
        StepConfig(15, 3.0, 6.0),
    )
    max_predictions: int = 6
    trajectory_classifier: Literal["2024", "2022"] = "2024"

    def __post_init__(self) -> None:
        check(self.track_steps_per_second > 0, "track_steps_per_second: must be > 0")
        check(self.prediction_steps_per_second > 0, "prediction_steps_per_second: must be > 0")
        check(
            self.track_steps_per_second % self.prediction_steps_per_second == 0,
            "prediction_steps_per_second: must divide track_steps_per_second",
        )
        check(self.track_history_samples >= 0, "track_history_samples: must be >= 0")
        check(
            self.track_future_samples > 0
            and (self.track_future_samples * self.prediction_steps_per_second)
            % self.track_steps_per_second
            == 0,
            "track_future_samples: must be a positive multiple of the downsampling ratio",
        )
        check(self.num_prediction_steps >= 2, "track_future_samples: need >= 2 prediction steps")
        check(self.speed_lower_bound <= self.speed_upper_bound, "speed_lower_bound: above upper")
        check(len(self.step_configurations) > 0, "step_configurations: need at least one")
        for i, step in enumerate(self.step_configurations):
            check(isinstance(step, StepConfig), f"step_configurations[{i}]: expected a StepConfig")
            check(
                step.measurement_step < self.num_prediction_steps,
                f"step_configurations[{i}].measurement_step: must be < "
                f"{self.num_prediction_steps} (the number of prediction steps)",
            )
        steps = [s.measurement_step for s in self.step_configurations]
        check(len(set(steps)) == len(steps), "step_configurations: measurement steps repeat")
        check(self.max_predictions > 0, "max_predictions: must be > 0")
        check(
            self.trajectory_classifier in ("2024", "2022"),
            "trajectory_classifier: expected '2024' or '2022'",
        )

    # --- derived quantities -----------------------------------------------------------------
    @property
    def downsample_ratio(self) -> int:
        """Track steps per prediction step (5)."""
        return self.track_steps_per_second // self.prediction_steps_per_second

    @property
    def num_prediction_steps(self) -> int:
        """Points per predicted trajectory (16)."""
        return self.track_future_samples // self.downsample_ratio

    @property
    def num_track_steps(self) -> int:
        """States per ground-truth track (91)."""
        return self.track_history_samples + self.track_future_samples + 1

    @property
    def current_step(self) -> int:
        return self.track_history_samples

    def prediction_track_steps(self) -> np.ndarray:
        """(P,) int64 track step of each prediction step: 15, 20, ..., 90."""
        p = np.arange(self.num_prediction_steps, dtype=np.int64)
        return (p + 1) * self.downsample_ratio + self.current_step

    def measurement_steps(self) -> np.ndarray:
        """(S,) int64 prediction-step index of each horizon."""
        return np.array([s.measurement_step for s in self.step_configurations], dtype=np.int64)

    def as_float32(self, name: str) -> float:
        """A float field as the official float32 proto value, widened to float64."""
        return float(np.float32(getattr(self, name)))

    def thresholds_float32(self) -> tuple[np.ndarray, np.ndarray]:
        """(S,) lateral and (S,) longitudinal thresholds as float32 values in float64 arrays."""
        lat = np.array([s.lateral_miss_threshold for s in self.step_configurations], np.float32)
        lon = np.array(
            [s.longitudinal_miss_threshold for s in self.step_configurations], np.float32
        )
        return lat.astype(np.float64), lon.astype(np.float64)

    def breakdown_names(self) -> tuple[str, ...]:
        """``TYPE_VEHICLE_5``, ... in output order: type-major, then the step configurations."""
        return tuple(
            f"TYPE_{t.name}_{s.measurement_step}"
            for t in REPORTED_OBJECT_TYPES
            for s in self.step_configurations
        )

    def type_names(self) -> tuple[str, ...]:
        """``VEHICLE``, ``PEDESTRIAN``, ``CYCLIST``: the reported types, in output order."""
        return tuple(t.name for t in REPORTED_OBJECT_TYPES)

    def time_names(self) -> tuple[str, ...]:
        """``3s``, ``5s``, ``8s``: the horizon of each step configuration."""
        return tuple(
            f"{(s.measurement_step + 1) / self.prediction_steps_per_second:g}s"
            for s in self.step_configurations
        )


REPORTED_OBJECT_TYPES = (ObjectType.VEHICLE, ObjectType.PEDESTRIAN, ObjectType.CYCLIST)
"""Object types with output entries, in output order (OTHER and UNSET are evaluated, not reported)."""

CHALLENGE_CONFIG = MetricsConfig()
"""The Waymo Open Motion challenge configuration (2022-2025) with the current (2024) classifier."""

CHALLENGE_2022_CONFIG = MetricsConfig(trajectory_classifier="2022")
"""The same thresholds with the mAP trajectory classifier of the 2022/2023 leaderboards."""

METRICS_CONFIG_PRESETS: dict[str, MetricsConfig] = {
    "challenge": CHALLENGE_CONFIG,
    "challenge_2022": CHALLENGE_2022_CONFIG,
}


def metrics_config_preset(name: str) -> MetricsConfig:
    """A named configuration (``"challenge"``, ``"challenge_2022"``); ConfigError otherwise."""
    try:
        return METRICS_CONFIG_PRESETS[name]
    except KeyError:
        raise ConfigError(
            f"unknown metrics preset {name!r} (known: {', '.join(sorted(METRICS_CONFIG_PRESETS))})"
        ) from None
