"""WOMD's tf.Example records (the dataset's ``tf_example`` files) as typed scenarios.

The tf.Example layout stores a scenario as fixed-size feature arrays: every agent slot's states
split into ``past`` (10 steps), ``current`` (1) and ``future`` (80), the map as a flat list of
roadgraph samples (points with a feature id and a type code), and the signals as 16 lane slots
per step. Reading it gives the :class:`~golfer.scenario.Scenario` the same scene has as a
``Scenario`` record, less what the layout does not hold: no lane connectivity, boundaries,
neighbours or speed limits, no stop-sign lane lists, and only the roadgraph points the file kept
(the layout has room for a fixed number; a cut-off feature keeps the points before the cut, and
a record whose samples fill every slot is marked :data:`~golfer.scenario.MAP_MAY_BE_CUT`).
Agent slots that are padding (id -1, never valid) are left out.

Legend: A agent slots, T steps, N roadgraph samples, S signal slots.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from google.protobuf.message import DecodeError

from golfer.constants import MapFeatureKind
from golfer.csr import RaggedArray
from golfer.errors import DataError
from golfer.io.protos import example_pb2
from golfer.scenario import (
    MAP_MAY_BE_CUT,
    MapFeatures,
    Scenario,
    Tracks,
    TrafficSignals,
    validate_scenario,
)

TIME_PARTS = ("past", "current", "future")
"""The layout's time axis, in order; ``current`` is one step, the current time index follows
``past``."""
ROADGRAPH_KINDS: dict[int, tuple[MapFeatureKind, int]] = {
    1: (MapFeatureKind.LANE, 1),
    2: (MapFeatureKind.LANE, 2),
    3: (MapFeatureKind.LANE, 3),
    **{code: (MapFeatureKind.ROAD_LINE, code - 5) for code in range(6, 14)},
    15: (MapFeatureKind.ROAD_EDGE, 1),
    16: (MapFeatureKind.ROAD_EDGE, 2),
    17: (MapFeatureKind.STOP_SIGN, 0),
    18: (MapFeatureKind.CROSSWALK, 0),
    19: (MapFeatureKind.SPEED_BUMP, 0),
    20: (MapFeatureKind.DRIVEWAY, 0),
}
"""Roadgraph type code -> (map feature kind, its lane / road-line / road-edge type): lanes 1-3
(freeway, surface street, bike lane), road lines 6-13 (in ``RoadLineType`` order from broken
single white), road edges 15-16 (boundary, median), then stop sign, crosswalk, speed bump and
driveway."""
METADATA_SOURCE = "tf.Example"
"""``Scenario.metadata["source"]`` of a scenario read from this layout."""


def is_tf_example(data: bytes) -> bool:
    """Whether ``data`` parses as a tf.Example that holds a WOMD scenario."""
    try:
        features = example_pb2.Example.FromString(data).features.feature
    except DecodeError:
        return False
    return "scenario/id" in features and "state/current/x" in features


def parse_tf_example(data: bytes) -> Scenario:
    """The typed scenario of one serialized WOMD tf.Example record, checked for validity.

    Raises:
        DataError: the bytes are not a WOMD tf.Example, a feature is missing or has the wrong
            size, or the values are no valid scenario (the caller adds file and record).
    """
    try:
        example = example_pb2.Example.FromString(data)
    except DecodeError as exc:
        raise DataError(f"not a tf.Example record ({exc})") from None
    features = _Features(example.features.feature)
    keep, tracks, timestamps_s = _tracks(features)
    road_map, full = _roadgraph(features)
    metadata = {"source": METADATA_SOURCE}
    if full:
        metadata[MAP_MAY_BE_CUT] = "true"
    flags = {
        name: features.ints(f"state/{name}", (len(keep),))[keep]
        for name in ("is_sdc", "tracks_to_predict", "objects_of_interest", "difficulty_level")
    }
    sdc = np.flatnonzero(flags["is_sdc"] == 1)
    if len(sdc) != 1:
        raise DataError(f"tf.Example: {len(sdc)} agents marked is_sdc, expected 1")
    predict = np.flatnonzero(flags["tracks_to_predict"] == 1).astype(np.int64)
    scenario = Scenario(
        scenario_id=features.string("scenario/id"),
        timestamps_seconds=timestamps_s,
        current_time_index=features.steps("past"),
        sdc_track_index=int(sdc[0]),
        tracks=tracks,
        tracks_to_predict=predict,
        tracks_to_predict_difficulty=flags["difficulty_level"][predict].astype(np.int8),
        objects_of_interest=tracks.ids[flags["objects_of_interest"] == 1],
        map=road_map,
        signals=_signals(features, len(timestamps_s)),
        metadata=metadata,
    )
    return validate_scenario(scenario)


class _Features:
    """Typed access to the feature map of one tf.Example, with one-line errors."""

    def __init__(self, features: Mapping[str, example_pb2.Feature]) -> None:
        self._features = features

    def _get(self, key: str, kind: str) -> example_pb2.Feature:
        feature = self._features.get(key)
        if feature is None:
            raise DataError(f"tf.Example: feature {key!r} missing")
        if feature.WhichOneof("kind") != kind:
            raise DataError(f"tf.Example: feature {key!r} is not a {kind}")
        return feature

    def _shaped(self, key: str, values: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        if values.size != int(np.prod(shape)):
            raise DataError(
                f"tf.Example: feature {key!r} has {values.size} values, expected "
                f"{' x '.join(map(str, shape))}"
            )
        return values.reshape(shape)

    def floats(self, key: str, shape: tuple[int, ...]) -> np.ndarray:
        values = np.asarray(self._get(key, "float_list").float_list.value, dtype=np.float32)
        return self._shaped(key, values, shape)

    def ints(self, key: str, shape: tuple[int, ...]) -> np.ndarray:
        values = np.asarray(self._get(key, "int64_list").int64_list.value, dtype=np.int64)
        return self._shaped(key, values, shape)

    def string(self, key: str) -> str:
        values = self._get(key, "bytes_list").bytes_list.value
        if len(values) != 1:
            raise DataError(f"tf.Example: feature {key!r} has {len(values)} strings, expected 1")
        return values[0].decode("utf-8", errors="replace")

    def size(self, key: str) -> int:
        feature = self._features.get(key)
        kind = feature.WhichOneof("kind") if feature is not None else None
        if feature is None or kind is None:
            raise DataError(f"tf.Example: feature {key!r} missing")
        return len(getattr(feature, kind).value)

    def steps(self, part: str) -> int:
        """Steps of one time part: the size of its ``x`` feature over the agent slots."""
        slots = self.size("state/id")
        return self.size(f"state/{part}/x") // max(slots, 1)

    def along_time(self, name: str, rows: int, ints: bool = False) -> np.ndarray:
        """(rows, T) ``state/<part>/<name>`` of the three time parts, joined."""
        parts = []
        for part in TIME_PARTS:
            shape = (rows, self.steps(part))
            key = f"state/{part}/{name}"
            parts.append(self.ints(key, shape) if ints else self.floats(key, shape))
        return np.concatenate(parts, axis=1)


def _tracks(features: _Features) -> tuple[np.ndarray, Tracks, np.ndarray]:
    """(kept slots (A,) bool, their tracks, (T,) float64 timestamps in seconds)."""
    slots = features.size("state/id")
    ids = features.floats("state/id", (slots,))
    valid = features.along_time("valid", slots, ints=True) == 1
    keep = (ids >= 0) | valid.any(axis=1)
    if not keep.any():
        raise DataError("tf.Example: no agent slot holds an agent")

    def states(name: str, dtype: type) -> np.ndarray:
        return features.along_time(name, slots)[keep].astype(dtype)

    tracks = Tracks(
        ids=ids[keep].astype(np.int64),
        object_types=features.floats("state/type", (slots,))[keep].astype(np.int8),
        x=states("x", np.float64),
        y=states("y", np.float64),
        z=states("z", np.float64),
        length=states("length", np.float32),
        width=states("width", np.float32),
        height=states("height", np.float32),
        heading=states("bbox_yaw", np.float32),
        velocity_x=states("velocity_x", np.float32),
        velocity_y=states("velocity_y", np.float32),
        valid=valid[keep],
    )
    micros = features.along_time("timestamp_micros", slots, ints=True)[keep]
    return keep, tracks, _timestamps_s(micros, tracks.valid)


def _timestamps_s(micros: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(T,) seconds of each step: the largest timestamp of a valid state there (the layout
    stores them per agent; invalid states hold -1)."""
    stamped = np.where(valid, micros, -1).max(axis=0)
    if (stamped < 0).any():
        step = int(np.flatnonzero(stamped < 0)[0])
        raise DataError(f"tf.Example: no valid state at step {step} gives its timestamp")
    return stamped.astype(np.float64) / 1e6


def _roadgraph(features: _Features) -> tuple[MapFeatures, bool]:
    """The map features of the roadgraph samples (the samples of one id are the points of one
    feature, in sample order) and whether they fill every sample slot."""
    n = features.size("roadgraph_samples/id")
    ids = features.ints("roadgraph_samples/id", (n, 1))[:, 0]
    codes = features.ints("roadgraph_samples/type", (n, 1))[:, 0]
    xyz = features.floats("roadgraph_samples/xyz", (n, 3)).astype(np.float64)
    valid = features.ints("roadgraph_samples/valid", (n, 1))[:, 0] == 1
    full = bool(n and valid.all())
    ids, codes, xyz = ids[valid], codes[valid], xyz[valid]
    if not len(ids):
        return MapFeatures.empty(), full
    unknown = sorted(set(codes.tolist()) - set(ROADGRAPH_KINDS))
    if unknown:
        raise DataError(f"tf.Example: roadgraph type {unknown[0]} is not a WOMD roadgraph type")
    # Features in order of first appearance, each feature's samples in file order.
    unique, first, inverse = np.unique(ids, return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))[inverse]
    order = np.argsort(rank, kind="stable")
    feature_first = np.sort(first)
    kind_type = np.array([ROADGRAPH_KINDS[int(c)] for c in codes[feature_first]], dtype=np.int64)
    f = len(unique)
    road_map = MapFeatures.unconnected(
        ids=ids[feature_first].astype(np.int64),
        kinds=kind_type[:, 0].astype(np.int8),
        types=kind_type[:, 1].astype(np.int8),
        points_xyz=RaggedArray.from_counts(np.bincount(rank, minlength=f), xyz[order]),
    )
    return road_map, full


def _signals(features: _Features, num_steps: int) -> TrafficSignals:
    """(T, S) lane states of the ``traffic_light_state`` features, padding slots invalid."""
    slots = features.size("traffic_light_state/current/id")
    if slots == 0:
        return TrafficSignals.empty(num_steps)
    per_part: dict[str, list[np.ndarray]] = {}
    for part in TIME_PARTS:
        steps = features.size(f"traffic_light_state/{part}/id") // max(slots, 1)
        shape = (steps, slots)
        for name in ("id", "state", "valid"):
            per_part.setdefault(name, []).append(
                features.ints(f"traffic_light_state/{part}/{name}", shape)
            )
        for name in ("x", "y", "z"):
            per_part.setdefault(name, []).append(
                features.floats(f"traffic_light_state/{part}/{name}", shape)
            )
    joined = {name: np.concatenate(parts, axis=0) for name, parts in per_part.items()}
    if len(joined["valid"]) != num_steps:
        raise DataError(
            f"tf.Example: signals have {len(joined['valid'])} steps, the agents {num_steps}"
        )
    valid = joined["valid"] == 1
    return TrafficSignals(
        lane_ids=np.where(valid, joined["id"], 0).astype(np.int64),
        states=np.where(valid, joined["state"], 0).astype(np.int8),
        stop_points_xyz=np.stack([joined[k] for k in ("x", "y", "z")], axis=-1).astype(np.float64),
        valid=valid,
    )
