"""The typed in-memory WOMD scenario: dataclasses of numpy arrays with valid masks.

Shapes use the project legend: A tracks, T steps, F map features, N map points, S signal slots
per step, R required predictions. Values are in the world frame of the scenario, metres, seconds
and radians. Conversion from and to the ``Scenario`` protobuf lives in :mod:`golfer.io.convert`.

Map features are stored flat: the points of feature ``f`` are ``points_xyz[f]``, a row of a
:class:`~golfer.csr.RaggedArray`; lane connectivity lists are ragged arrays too, so no Python
object exists per feature or per point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from golfer.constants import (
    Difficulty,
    LaneType,
    MapFeatureKind,
    ObjectType,
    RoadEdgeType,
    RoadLineType,
    SignalState,
)
from golfer.csr import RaggedArray
from golfer.errors import DataError

MAX_ABS_COORDINATE_M = 1.0e7
"""Largest coordinate magnitude of a valid scenario (|x|, |y|, |z|, metres; a quarter of the
Earth's circumference). Keeps every difference of two coordinates far inside float32."""
MAX_BOX_SIZE_M = 1.0e3
"""Largest box length, width or height of a valid state (metres)."""
MAX_ABS_SPEED_MPS = 1.0e3
"""Largest velocity component of a valid state (metres per second, about three times the speed
of sound)."""
MAX_ABS_HEADING_RAD = 1.0e3
"""Largest heading magnitude of a valid state; headings are kept as stored, not wrapped."""
MAX_SPEED_LIMIT_MPH = 1.0e3
"""Largest lane speed limit (miles per hour)."""
MAP_MAY_BE_CUT = "map_may_be_cut"
"""``Scenario.metadata`` key; ``"true"``: the map may lack features of the scene (a WOMD
tf.Example whose roadgraph fills every sample slot of its layout was cut to fit), so statistics
of whole maps leave it out."""


def _check_shape(name: str, array: np.ndarray, shape: tuple[int | None, ...], dtype: type) -> None:
    if not isinstance(array, np.ndarray):
        raise DataError(f"{name}: expected a numpy array, got {type(array).__name__}")
    if array.ndim != len(shape) or any(
        s is not None and s != a for s, a in zip(shape, array.shape)
    ):
        raise DataError(f"{name}: expected shape {shape}, got {array.shape}")
    if array.dtype != np.dtype(dtype):
        raise DataError(f"{name}: expected dtype {np.dtype(dtype)}, got {array.dtype}")


def _check_ragged(
    name: str, ragged: RaggedArray, rows: int, value_shape: tuple[int, ...], dtype: type
) -> None:
    if not isinstance(ragged, RaggedArray):
        raise DataError(f"{name}: expected a RaggedArray, got {type(ragged).__name__}")
    if ragged.num_rows != rows:
        raise DataError(f"{name}: expected {rows} rows, got {ragged.num_rows}")
    _check_shape(f"{name} values", ragged.values, (None, *value_shape), dtype)


@dataclass(frozen=True, eq=False)
class Tracks:
    """Object tracks of a scenario.

    Attributes:
        ids: (A,) int64 object ids, unique.
        object_types: (A,) int8 :class:`~golfer.constants.ObjectType` values.
        x, y, z: (A, T) float64 box centre, metres, world frame.
        length, width, height: (A, T) float32 box size, metres.
        heading: (A, T) float32 yaw, radians, as stored (not necessarily in [-pi, pi)).
        velocity_x, velocity_y: (A, T) float32 metres per second, world frame.
        valid: (A, T) bool; values at invalid states are meaningless and must be ignored.
    """

    ids: np.ndarray
    object_types: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    length: np.ndarray
    width: np.ndarray
    height: np.ndarray
    heading: np.ndarray
    velocity_x: np.ndarray
    velocity_y: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        _check_shape("tracks.ids", self.ids, (None,), np.int64)
        a = self.ids.shape[0]
        _check_shape("tracks.object_types", self.object_types, (a,), np.int8)
        _check_shape("tracks.valid", self.valid, (a, None), np.bool_)
        t = self.valid.shape[1]
        for name in ("x", "y", "z"):
            _check_shape(f"tracks.{name}", getattr(self, name), (a, t), np.float64)
        for name in ("length", "width", "height", "heading", "velocity_x", "velocity_y"):
            _check_shape(f"tracks.{name}", getattr(self, name), (a, t), np.float32)
        if len(np.unique(self.ids)) != a:
            raise DataError("tracks.ids: ids must be unique")

    @property
    def num_tracks(self) -> int:
        return int(self.ids.shape[0])

    @property
    def num_steps(self) -> int:
        return int(self.valid.shape[1])

    def xy(self) -> np.ndarray:
        """(A, T, 2) float64 positions."""
        return np.stack([self.x, self.y], axis=-1)


@dataclass(frozen=True, eq=False)
class MapFeatures:
    """All static map features of a scenario, flat.

    The per-feature lists are :class:`~golfer.csr.RaggedArray` s with one row per feature
    (F rows) unless said otherwise.

    Attributes:
        ids: (F,) int64 feature ids.
        kinds: (F,) int8 :class:`~golfer.constants.MapFeatureKind`.
        types: (F,) int8 lane type, road-line type or road-edge type by kind; 0 for other kinds.
        points_xyz: values (N, 3) float64 polyline or polygon points of each feature (a stop sign
            has its position).
        speed_limit_mph: (F,) float32 lane speed limit (0 where unset or not a lane).
        interpolating: (F,) bool ``LaneCenter.interpolating`` (junction-internal lanes).
        entry_lane_ids: values int64, each lane's entry lane ids.
        exit_lane_ids: values int64, each lane's exit lane ids.
        stop_sign_lane_ids: values int64, each stop sign's controlled lane ids.
        left_boundaries: values (M, 4) int64, each lane's left boundary segments, rows
            ``(lane_start_index, lane_end_index, boundary_feature_id, boundary_type)``.
        right_boundaries: the same on the right.
        left_neighbors: values (M, 5) int64, each lane's left neighbours, rows
            ``(feature_id, self_start_index, self_end_index, neighbor_start_index,
            neighbor_end_index)``.
        right_neighbors: the same on the right.
        neighbor_boundaries: one row per value of ``left_neighbors`` followed by one per value
            of ``right_neighbors``: each neighbour's boundary segments, values (M, 4) as in
            ``left_boundaries``.
    """

    ids: np.ndarray
    kinds: np.ndarray
    types: np.ndarray
    points_xyz: RaggedArray
    speed_limit_mph: np.ndarray
    interpolating: np.ndarray
    entry_lane_ids: RaggedArray
    exit_lane_ids: RaggedArray
    stop_sign_lane_ids: RaggedArray
    left_boundaries: RaggedArray
    right_boundaries: RaggedArray
    left_neighbors: RaggedArray
    right_neighbors: RaggedArray
    neighbor_boundaries: RaggedArray

    def __post_init__(self) -> None:
        _check_shape("map.ids", self.ids, (None,), np.int64)
        f = self.ids.shape[0]
        _check_shape("map.kinds", self.kinds, (f,), np.int8)
        _check_shape("map.types", self.types, (f,), np.int8)
        _check_ragged("map.points_xyz", self.points_xyz, f, (3,), np.float64)
        _check_shape("map.speed_limit_mph", self.speed_limit_mph, (f,), np.float32)
        _check_shape("map.interpolating", self.interpolating, (f,), np.bool_)
        for name in ("entry_lane_ids", "exit_lane_ids", "stop_sign_lane_ids"):
            _check_ragged(f"map.{name}", getattr(self, name), f, (), np.int64)
        for name in ("left_boundaries", "right_boundaries"):
            _check_ragged(f"map.{name}", getattr(self, name), f, (4,), np.int64)
        for name in ("left_neighbors", "right_neighbors"):
            _check_ragged(f"map.{name}", getattr(self, name), f, (5,), np.int64)
        n_neighbors = len(self.left_neighbors.values) + len(self.right_neighbors.values)
        _check_ragged(
            "map.neighbor_boundaries", self.neighbor_boundaries, n_neighbors, (4,), np.int64
        )
        if f and (self.kinds.min() < 0 or self.kinds.max() >= len(MapFeatureKind)):
            raise DataError("map.kinds: values outside MapFeatureKind")

    @property
    def num_features(self) -> int:
        return int(self.ids.shape[0])

    @classmethod
    def unconnected(
        cls,
        ids: np.ndarray,
        kinds: np.ndarray,
        types: np.ndarray,
        points_xyz: RaggedArray,
        speed_limit_mph: np.ndarray | None = None,
        interpolating: np.ndarray | None = None,
    ) -> MapFeatures:
        """F features without entry, exit or stop-sign lanes, boundaries or neighbours (a
        layout that stores none, hand-made maps); speed limits 0 and no interpolating lanes
        unless given."""
        f = len(ids)
        return cls(
            ids=ids,
            kinds=kinds,
            types=types,
            points_xyz=points_xyz,
            speed_limit_mph=np.zeros(f, np.float32) if speed_limit_mph is None else speed_limit_mph,
            interpolating=np.zeros(f, np.bool_) if interpolating is None else interpolating,
            **{
                name: RaggedArray.empty(f, shape)
                for name, shape in _CONNECTIVITY_ROWS.items()
                if name != "neighbor_boundaries"
            },
            neighbor_boundaries=RaggedArray.empty(0, (4,)),
        )

    @classmethod
    def empty(cls) -> MapFeatures:
        """A map with no features (legal: WOMD test scenarios have empty roadgraphs)."""
        return cls(
            ids=np.zeros(0, np.int64),
            kinds=np.zeros(0, np.int8),
            types=np.zeros(0, np.int8),
            points_xyz=RaggedArray.empty(0, (3,), np.float64),
            speed_limit_mph=np.zeros(0, np.float32),
            interpolating=np.zeros(0, np.bool_),
            **{name: RaggedArray.empty(0, shape) for name, shape in _CONNECTIVITY_ROWS.items()},
        )


_CONNECTIVITY_ROWS: dict[str, tuple[int, ...]] = {
    "entry_lane_ids": (),
    "exit_lane_ids": (),
    "stop_sign_lane_ids": (),
    "left_boundaries": (4,),
    "right_boundaries": (4,),
    "left_neighbors": (5,),
    "right_neighbors": (5,),
    "neighbor_boundaries": (4,),
}
"""Value shape of each int64 connectivity field of :class:`MapFeatures`."""


@dataclass(frozen=True, eq=False)
class TrafficSignals:
    """Traffic-signal lane states per step, padded to S slots per step.

    Attributes:
        lane_ids: (T, S) int64 controlled lane id.
        states: (T, S) int8 :class:`~golfer.constants.SignalState`.
        stop_points_xyz: (T, S, 3) float64 stop point of the lane.
        valid: (T, S) bool; false for padding slots.
    """

    lane_ids: np.ndarray
    states: np.ndarray
    stop_points_xyz: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        _check_shape("signals.valid", self.valid, (None, None), np.bool_)
        t, s = self.valid.shape
        _check_shape("signals.lane_ids", self.lane_ids, (t, s), np.int64)
        _check_shape("signals.states", self.states, (t, s), np.int8)
        _check_shape("signals.stop_points_xyz", self.stop_points_xyz, (t, s, 3), np.float64)

    @property
    def num_steps(self) -> int:
        return int(self.valid.shape[0])

    @classmethod
    def empty(cls, num_steps: int) -> TrafficSignals:
        return cls(
            lane_ids=np.zeros((num_steps, 0), np.int64),
            states=np.zeros((num_steps, 0), np.int8),
            stop_points_xyz=np.zeros((num_steps, 0, 3), np.float64),
            valid=np.zeros((num_steps, 0), np.bool_),
        )


@dataclass(frozen=True, eq=False)
class Scenario:
    """One WOMD scenario.

    Attributes:
        scenario_id: as stored.
        timestamps_seconds: (T,) float64.
        current_time_index: index of the current step (10 in WOMD).
        sdc_track_index: index into ``tracks`` of the self-driving car.
        tracks: the object tracks (A tracks of T steps).
        tracks_to_predict: (R,) int64 indices into ``tracks``, in proto order.
        tracks_to_predict_difficulty: (R,) int8 :class:`~golfer.constants.Difficulty`.
        objects_of_interest: (O,) int64 object ids.
        map: static map features.
        signals: dynamic map states, one row per step of ``dynamic_map_states``.
    """

    scenario_id: str
    timestamps_seconds: np.ndarray
    current_time_index: int
    sdc_track_index: int
    tracks: Tracks
    tracks_to_predict: np.ndarray
    tracks_to_predict_difficulty: np.ndarray
    objects_of_interest: np.ndarray
    map: MapFeatures
    signals: TrafficSignals
    metadata: dict[str, str] = field(default_factory=dict)
    """Free-form provenance (e.g. the simulator's seed); not part of the WOMD format."""

    def __post_init__(self) -> None:
        _check_shape("timestamps_seconds", self.timestamps_seconds, (None,), np.float64)
        t = self.timestamps_seconds.shape[0]
        if self.tracks.num_tracks and self.tracks.num_steps != t:
            raise DataError(f"tracks have {self.tracks.num_steps} steps, timestamps {t}")
        if not 0 <= self.current_time_index < max(t, 1):
            raise DataError(f"current_time_index {self.current_time_index} outside [0, {t})")
        a = self.tracks.num_tracks
        if a and not 0 <= self.sdc_track_index < a:
            raise DataError(f"sdc_track_index {self.sdc_track_index} outside [0, {a})")
        _check_shape("tracks_to_predict", self.tracks_to_predict, (None,), np.int64)
        r = self.tracks_to_predict.shape[0]
        _check_shape(
            "tracks_to_predict_difficulty", self.tracks_to_predict_difficulty, (r,), np.int8
        )
        if r and (self.tracks_to_predict.min() < 0 or self.tracks_to_predict.max() >= a):
            raise DataError(f"tracks_to_predict: indices outside [0, {a})")
        _check_shape("objects_of_interest", self.objects_of_interest, (None,), np.int64)

    @property
    def num_steps(self) -> int:
        return int(self.timestamps_seconds.shape[0])

    @property
    def sdc_track_id(self) -> int:
        return int(self.tracks.ids[self.sdc_track_index])

    def track_index(self, track_id: int) -> int:
        """Index of the track with ``track_id``; :class:`DataError` if there is none."""
        hits = np.flatnonzero(self.tracks.ids == track_id)
        if hits.size == 0:
            raise DataError(f"scenario {self.scenario_id}: no track with id {track_id}")
        return int(hits[0])


# --- value checks ---------------------------------------------------------------------------
#
# The dataclasses check shapes and dtypes on build; :func:`validate_scenario` checks values, on
# read (golfer.io) and wherever data comes from outside. It is vectorised: a few passes over the
# state and point arrays, about a millisecond for a WOMD scenario.


def _first_bad(mask: np.ndarray) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def _track_problem(t: Tracks) -> str | None:
    limits = (
        ("x", MAX_ABS_COORDINATE_M),
        ("y", MAX_ABS_COORDINATE_M),
        ("z", MAX_ABS_COORDINATE_M),
        ("velocity_x", MAX_ABS_SPEED_MPS),
        ("velocity_y", MAX_ABS_SPEED_MPS),
        ("heading", MAX_ABS_HEADING_RAD),
    )
    for name, bound in limits:
        values = getattr(t, name)
        bad = t.valid & ~(np.abs(values) <= bound)  # NaN compares false: caught too
        if bad.any():
            a, step = _first_bad(bad)
            return (
                f"track {a} (id {int(t.ids[a])}), step {step}: {name} is {float(values[a, step])!r} "
                f"at a valid state (allowed: finite, |{name}| <= {bound:g})"
            )
    for name in ("length", "width", "height"):
        values = getattr(t, name)
        bad = t.valid & ~((values >= 0) & (values <= MAX_BOX_SIZE_M))
        if bad.any():
            a, step = _first_bad(bad)
            return (
                f"track {a} (id {int(t.ids[a])}), step {step}: {name} is {float(values[a, step])!r} "
                f"at a valid state (allowed: 0 to {MAX_BOX_SIZE_M:g} m)"
            )
    bad = (t.object_types < 0) | (t.object_types >= len(ObjectType))
    if bad.any():
        (a,) = _first_bad(bad)
        return f"track {a} (id {int(t.ids[a])}): object type {int(t.object_types[a])} is unknown"
    return None


_TYPE_LIMITS = (
    (MapFeatureKind.LANE, len(LaneType)),
    (MapFeatureKind.ROAD_LINE, len(RoadLineType)),
    (MapFeatureKind.ROAD_EDGE, len(RoadEdgeType)),
)


def _map_problem(m: MapFeatures) -> str | None:
    ids, counts = np.unique(m.ids, return_counts=True)
    if (counts > 1).any():
        return f"map feature id {int(ids[counts > 1][0])} occurs {int(counts.max())} times"
    bad = ~(np.abs(m.points_xyz.values) <= MAX_ABS_COORDINATE_M)
    if bad.any():
        point, axis = _first_bad(bad)
        offsets = m.points_xyz.offsets
        f = int(np.searchsorted(offsets, point, side="right") - 1)
        return (
            f"map feature {f} (id {int(m.ids[f])}), point {point - int(offsets[f])}: "
            f"{'xyz'[axis]} is {float(m.points_xyz.values[point, axis])!r} "
            f"(allowed: finite, |{'xyz'[axis]}| <= {MAX_ABS_COORDINATE_M:g})"
        )
    bad = ~((m.speed_limit_mph >= 0) & (m.speed_limit_mph <= MAX_SPEED_LIMIT_MPH))
    if bad.any():
        (f,) = _first_bad(bad)
        return (
            f"map feature {f} (id {int(m.ids[f])}): speed limit {float(m.speed_limit_mph[f])!r} mph "
            f"(allowed: 0 to {MAX_SPEED_LIMIT_MPH:g})"
        )
    for kind, count in _TYPE_LIMITS:
        bad = (m.kinds == kind) & ((m.types < 0) | (m.types >= count))
        if bad.any():
            (f,) = _first_bad(bad)
            return f"map feature {f} (id {int(m.ids[f])}): {kind.name.lower()} type {int(m.types[f])} is unknown"
    return None


def _signal_problem(sig: TrafficSignals) -> str | None:
    bad = sig.valid & ((sig.states < 0) | (sig.states >= len(SignalState)))
    if bad.any():
        step, slot = _first_bad(bad)
        return f"traffic signal, step {step}, lane state {slot}: state {int(sig.states[step, slot])} is unknown"
    bad = sig.valid[..., None] & ~(np.abs(sig.stop_points_xyz) <= MAX_ABS_COORDINATE_M)
    if bad.any():
        step, slot, axis = _first_bad(bad)
        return (
            f"traffic signal, step {step}, lane state {slot}: stop point {'xyz'[axis]} is "
            f"{float(sig.stop_points_xyz[step, slot, axis])!r}"
        )
    return None


def scenario_problem(scenario: Scenario) -> str | None:
    """What makes ``scenario`` invalid, naming the track, step, feature or field; ``None`` if valid.

    A valid scenario has, beyond the shapes its dataclasses check on build:

    - finite, strictly increasing timestamps;
    - at every valid state: finite coordinates with magnitude <= :data:`MAX_ABS_COORDINATE_M`,
      box sizes in [0, :data:`MAX_BOX_SIZE_M`], velocity components within
      :data:`MAX_ABS_SPEED_MPS`, a finite heading within :data:`MAX_ABS_HEADING_RAD`
      (values at invalid states are not looked at: WOMD stores stale ones there);
    - known object types, difficulties, lane/road-line/road-edge types and signal states;
    - ``tracks_to_predict`` without repeats; map feature ids without repeats;
    - finite, bounded map points and signal stop points; speed limits in
      [0, :data:`MAX_SPEED_LIMIT_MPH`].
    """
    ts = scenario.timestamps_seconds
    if not np.isfinite(ts).all():
        step = int(np.flatnonzero(~np.isfinite(ts))[0])
        return f"timestamp {step} is {float(ts[step])!r}"
    if ts.size > 1 and not (np.diff(ts) > 0).all():
        step = int(np.flatnonzero(~(np.diff(ts) > 0))[0]) + 1
        return f"timestamps do not increase at step {step} ({ts[step - 1]!r} then {ts[step]!r})"
    problem = _track_problem(scenario.tracks)
    if problem:
        return problem
    ttp = scenario.tracks_to_predict
    values, counts = np.unique(ttp, return_counts=True)
    if (counts > 1).any():
        index = int(values[counts > 1][0])
        return f"tracks_to_predict names track {index} (id {int(scenario.tracks.ids[index])}) twice"
    diff = scenario.tracks_to_predict_difficulty
    bad = (diff < 0) | (diff >= len(Difficulty))
    if bad.any():
        (r,) = _first_bad(bad)
        return f"tracks_to_predict {r}: difficulty {int(diff[r])} is unknown"
    return _map_problem(scenario.map) or _signal_problem(scenario.signals)


def validate_scenario(scenario: Scenario) -> Scenario:
    """``scenario`` if it is valid (see :func:`scenario_problem`), else :class:`DataError`."""
    problem = scenario_problem(scenario)
    if problem:
        raise DataError(f"scenario {scenario.scenario_id}: invalid: {problem}")
    return scenario
