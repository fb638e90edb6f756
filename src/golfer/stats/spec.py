"""The statistics ``golfer stats`` measures: names, units, bins, and how they are compared.

Every statistic is a histogram with fixed bins (continuous) or a count per category
(categorical), so partial results of many files and processes add up exactly and two datasets
are compared bin by bin. Values outside a continuous statistic's range count in its first or
last bin.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from golfer.constants import MapFeatureKind, SignalState
from golfer.metrics.trajectory_type import TrajectoryType


class StatKind(str, Enum):
    """How a statistic is binned and which distance compares two datasets."""

    CONTINUOUS = "continuous"
    """Histogram over fixed bins; compared with the Wasserstein-1 distance (in its unit)."""
    CATEGORICAL = "categorical"
    """Counts per category; compared with the Jensen-Shannon distance (base 2, in [0, 1])."""


@dataclass(frozen=True)
class StatSpec:
    """One statistic.

    Attributes:
        name: dotted name, e.g. ``speed_mps.vehicle``.
        group: plot group (one PNG per group).
        kind: continuous or categorical.
        unit: unit of the values (continuous) or ``"share"`` (categorical).
        help: what one sample is.
        edges: (B + 1,) float64 bin edges (continuous only).
        categories: category names (categorical only); values are indices into them.
    """

    name: str
    group: str
    kind: StatKind
    unit: str
    help: str
    edges: np.ndarray = field(default_factory=lambda: np.zeros(0))
    categories: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind is StatKind.CONTINUOUS:
            if self.edges.ndim != 1 or len(self.edges) < 2 or np.any(np.diff(self.edges) <= 0):
                raise ValueError(f"{self.name}: edges must rise, at least two")
        elif not self.categories:
            raise ValueError(f"{self.name}: a categorical statistic needs categories")

    @property
    def num_bins(self) -> int:
        return len(self.edges) - 1 if self.kind is StatKind.CONTINUOUS else len(self.categories)

    @property
    def centres(self) -> np.ndarray:
        """(B,) bin centres of a continuous statistic."""
        return (self.edges[:-1] + self.edges[1:]) / 2.0

    def bin_counts(self, values: np.ndarray) -> np.ndarray:
        """(B,) int64 counts of (N,) ``values`` (continuous: clipped into range)."""
        values = np.asarray(values)
        if self.kind is StatKind.CATEGORICAL:
            return np.bincount(values.astype(np.int64), minlength=self.num_bins)[: self.num_bins]
        index = np.searchsorted(self.edges, values, side="right") - 1
        index = np.clip(index, 0, self.num_bins - 1)
        return np.bincount(index, minlength=self.num_bins).astype(np.int64)


OBJECT_TYPES = ("vehicle", "pedestrian", "cyclist")
"""Object types measured separately, in ``ObjectType`` order starting at VEHICLE."""
MAP_KINDS = tuple(kind.name.lower() for kind in MapFeatureKind)
TRAJECTORY_TYPES = (*(t.name.lower() for t in TrajectoryType), "unclassifiable")
SIGNAL_STATES = tuple(state.name.lower() for state in SignalState)
VALIDITY_PATTERNS = ("full", "enters", "leaves", "enters_and_leaves", "gaps", "never_valid")
"""Shape of a track's valid mask: valid throughout; invalid only at the start; only at the end;
at both ends; invalid steps between valid ones; no valid step."""
TTC_HORIZON_S = 10.0
"""Time-to-collision beyond this (or none) counts in the last bin."""
YAW_RATE_MIN_SPEED_MPS = 1.0
"""Yaw rate is measured only while moving at least this fast (heading is noise at rest)."""


def _c(name: str, group: str, unit: str, help_: str, lo: float, hi: float, step: float) -> StatSpec:
    edges = np.arange(lo, hi + step / 2.0, step, dtype=np.float64)
    return StatSpec(name, group, StatKind.CONTINUOUS, unit, help_, edges=edges)


def _k(name: str, group: str, help_: str, categories: tuple[str, ...]) -> StatSpec:
    return StatSpec(name, group, StatKind.CATEGORICAL, "share", help_, categories=categories)


def _track_specs() -> list[StatSpec]:
    return [
        _c("tracks_per_scenario", "tracks", "tracks", "tracks of a scenario", 0, 300, 5),
        *(
            _c(
                f"tracks_per_scenario.{t}",
                "tracks",
                "tracks",
                f"{t} tracks of a scenario",
                0,
                300,
                5,
            )
            for t in OBJECT_TYPES
        ),
        _c("valid_fraction", "tracks", "fraction", "valid steps of a track / steps", 0, 1.02, 0.02),
        _c(
            "gaps_per_track", "tracks", "gaps", "runs of invalid steps between valid ones", 0, 10, 1
        ),
        _k("validity_pattern", "tracks", "shape of a track's valid mask", VALIDITY_PATTERNS),
    ]


def _motion_specs() -> list[StatSpec]:
    specs: list[StatSpec] = []
    for t in OBJECT_TYPES:
        specs += [
            _c(f"speed_mps.{t}", "motion", "m/s", f"speed at a valid {t} step", 0, 40, 0.5),
            _c(
                f"accel_mps2.{t}",
                "motion",
                "m/s2",
                f"speed change between two valid {t} steps / 0.1 s",
                -10,
                10,
                0.25,
            ),
            _c(
                f"jerk_mps3.{t}",
                "motion",
                "m/s3",
                f"acceleration change over three valid {t} steps / 0.1 s",
                -60,
                60,
                1,
            ),
            _c(
                f"yaw_rate_radps.{t}",
                "motion",
                "rad/s",
                f"heading change between two valid moving {t} steps / 0.1 s",
                -2,
                2,
                0.05,
            ),
        ]
    return specs


def _target_specs() -> list[StatSpec]:
    return [
        _c(
            "targets_per_scenario", "targets", "targets", "tracks_to_predict of a scenario", 0, 9, 1
        ),
        _k(
            "target_trajectory_type",
            "targets",
            "official trajectory class of a target (golfer.metrics, 2024 rules)",
            TRAJECTORY_TYPES,
        ),
        _c(
            "target_nn_distance_m",
            "targets",
            "m",
            "distance from a target to the nearest other valid track, current step",
            0,
            100,
            1,
        ),
        _c(
            "target_ttc_s",
            "targets",
            "s",
            f"constant-velocity time to collision of a target, current step (>= {TTC_HORIZON_S:g}: none)",
            0,
            TTC_HORIZON_S + 0.25,
            0.25,
        ),
        _c(
            "objects_of_interest",
            "targets",
            "objects",
            "objects_of_interest of a scenario",
            0,
            10,
            1,
        ),
    ]


def _map_specs() -> list[StatSpec]:
    return [
        _k("map_feature_kind", "map", "kind of a map feature", MAP_KINDS),
        *(
            _c(
                f"map_features_per_scenario.{kind}",
                "map",
                "features",
                f"{kind} features of a scenario",
                0,
                400 if kind in ("lane", "road_line", "road_edge") else 40,
                5 if kind in ("lane", "road_line", "road_edge") else 1,
            )
            for kind in MAP_KINDS
        ),
        _c("lane_length_m", "map", "m", "polyline length of a lane", 0, 300, 2),
        _c(
            "map_points_per_km2",
            "map",
            "points/km2",
            "map points of a scenario / area of their bounding box",
            0,
            1_000_000,
            10_000,
        ),
    ]


def _signal_specs() -> list[StatSpec]:
    return [
        _k(
            "signal_state", "signals", "state of a valid signal lane state, any step", SIGNAL_STATES
        ),
        _c(
            "signal_lanes_per_step",
            "signals",
            "lanes",
            "valid signal lane states of one dynamic map state",
            0,
            60,
            1,
        ),
    ]


def _specs() -> tuple[StatSpec, ...]:
    """Every statistic, group by group, in report order."""
    groups = (_track_specs, _motion_specs, _target_specs, _map_specs, _signal_specs)
    return tuple(spec for group in groups for spec in group())


STATS: tuple[StatSpec, ...] = _specs()
"""Every statistic, in report order."""
STATS_BY_NAME = {spec.name: spec for spec in STATS}
