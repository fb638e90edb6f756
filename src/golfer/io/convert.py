"""Conversion between the ``Scenario`` protobuf and golfer's typed :class:`~golfer.scenario.Scenario`.

Both directions run per track and per map feature in Python (protobuf messages give no bulk
access), but never per point or per state. Reading parses the record with the "view" messages of
``scenario_view.proto``, which hand over each ObjectState and MapPoint as its encoded bytes; all
states (A * T) and all points (N) are then decoded at once with numpy record views of their wire
layout (the layouts WOMD writes, in field order or reversed), and only messages in any other
layout go through protobuf one by one. Writing encodes whole state and point blocks with numpy and
gives them to protobuf as bytes. ``bench/read_speed.py`` measures this against the plain
accessor-based conversion and against the bare protobuf parse (figures: docs/benchmarks.md).

Invalid states keep the values stored in the file (WOMD has zeros or stale values there), and
headings are kept as stored, so a read -> write -> read round trip gives equal arrays.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from itertools import chain
from operator import attrgetter
from typing import Any

import numpy as np
from google.protobuf.message import DecodeError

from golfer.constants import MapFeatureKind
from golfer.csr import RaggedArray
from golfer.errors import DataError
from golfer.io.protos import map_pb2, scenario_pb2
from golfer.io.protos import scenario_view_pb2 as view_pb2
from golfer.scenario import (
    MapFeatures,
    Scenario,
    Tracks,
    TrafficSignals,
    validate_scenario,
)

# Oneof member name of each MapFeatureKind, in kind order.
_KIND_FIELDS = (
    "lane",
    "road_line",
    "road_edge",
    "stop_sign",
    "crosswalk",
    "speed_bump",
    "driveway",
)
_KIND_OF_FIELD = {name: MapFeatureKind(i) for i, name in enumerate(_KIND_FIELDS)}

_STATE_FIELDS = (
    "center_x",
    "center_y",
    "center_z",
    "length",
    "width",
    "height",
    "heading",
    "velocity_x",
    "velocity_y",
    "valid",
)
_get_state = attrgetter(*_STATE_FIELDS)
_get_xyz = attrgetter("x", "y", "z")
_get_boundary = attrgetter(
    "lane_start_index", "lane_end_index", "boundary_feature_id", "boundary_type"
)
_get_neighbor = attrgetter(
    "feature_id", "self_start_index", "self_end_index", "neighbor_start_index", "neighbor_end_index"
)
_get_lane_state = attrgetter("lane", "state")


# --- wire layouts decoded (and encoded) in bulk with numpy ------------------------------------
#
# A tag byte is (field number << 3 | wire type); wire type 0 varint, 1 fixed64, 5 fixed32.
# A message whose length and tag bytes match a layout is exactly that layout, so it can be read
# as a numpy record; anything else (other field order, missing fields) goes through protobuf.


def _offset(dtype: np.dtype, name: str) -> int:
    """Byte offset of field ``name`` in a structured dtype."""
    assert dtype.fields is not None
    return int(dtype.fields[name][1])


@dataclass(frozen=True, eq=False)
class _Layout:
    """A message whose fields are all present once, in a fixed order, each with a one-byte tag.

    Attributes:
        dtype: numpy record of the encoded message (``tag_<name>`` byte, then the value).
        tags: tag byte of each field by ``tag_<name>``.
        tag_offsets, tag_values: (F,) byte offset and value of every tag.
        varint_offsets: byte offsets of the one-byte varint values (bools).
    """

    dtype: np.dtype
    tags: dict[str, int]
    tag_offsets: np.ndarray
    tag_values: np.ndarray
    varint_offsets: np.ndarray


def _layout(fields: tuple[tuple[int, str, str], ...]) -> _Layout:
    """The layout of a message holding ``(number, name, numpy type)`` fields in that order."""
    wire = {"<f8": 1, "<f4": 5, "u1": 0}
    parts: list[tuple[str, str]] = []
    tags: dict[str, int] = {}
    for number, name, kind in fields:
        parts.append((f"tag_{name}", "u1"))
        parts.append((name, kind))
        tags[f"tag_{name}"] = (number << 3) | wire[kind]
    dtype = np.dtype(parts)
    return _Layout(
        dtype=dtype,
        tags=tags,
        tag_offsets=np.array([_offset(dtype, t) for t in tags], np.int64),
        tag_values=np.array(list(tags.values()), np.uint8),
        varint_offsets=np.array(
            [_offset(dtype, name) for _, name, kind in fields if kind == "u1"], np.int64
        ),
    )


_STATE_TYPES = {
    "center_x": "<f8",
    "center_y": "<f8",
    "center_z": "<f8",
    "length": "<f4",
    "width": "<f4",
    "height": "<f4",
    "heading": "<f4",
    "velocity_x": "<f4",
    "velocity_y": "<f4",
    "valid": "u1",
}
_STATE_NUMBERS = {name: number for number, name in enumerate(_STATE_FIELDS, start=2)}
_STATE_FULL_FIELDS = tuple((_STATE_NUMBERS[n], n, _STATE_TYPES[n]) for n in _STATE_FIELDS)
# WOMD stores most invalid states with only center_z and valid set.
_STATE_SHORT_FIELDS = ((4, "center_z", "<f8"), (11, "valid", "u1"))
_POINT_FIELDS = ((1, "x", "<f8"), (2, "y", "<f8"), (3, "z", "<f8"))
# What golfer writes: fields in number order, as protobuf serializes them.
_STATE_FULL = _layout(_STATE_FULL_FIELDS)
_STATE_SHORT = _layout(_STATE_SHORT_FIELDS)
_POINT_FULL = _layout(_POINT_FIELDS)
# What is read fast: number order and its reverse (some WOMD releases write fields backwards).
_STATE_READ = (_STATE_FULL, _layout(_STATE_FULL_FIELDS[::-1]))
_STATE_SHORT_READ = (_STATE_SHORT, _layout(_STATE_SHORT_FIELDS[::-1]))
_POINT_READ = (_POINT_FULL, _layout(_POINT_FIELDS[::-1]))


def _match(
    buf: np.ndarray, lengths: np.ndarray, layouts: Sequence[_Layout]
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Messages of ``buf`` (concatenated, ``lengths`` bytes each) stored exactly in a layout.

    ``layouts`` share one size. Yields, per layout, ``(mask, records)``: (M,) bool which
    messages match it, and their (mask.sum(),) structured records in order.
    """
    size = layouts[0].dtype.itemsize
    candidate = lengths == size
    if candidate.all():
        rows = buf.reshape(-1, size)
    else:
        rows = buf[np.repeat(candidate, lengths)].reshape(-1, size)
    free = np.ones(rows.shape[0], np.bool_)
    for layout in layouts:
        if not free.any():
            yield np.zeros_like(candidate), np.zeros(0, layout.dtype)
            continue
        ok = free & (rows[:, layout.tag_offsets] == layout.tag_values).all(axis=1)
        if layout.varint_offsets.size:
            ok &= (rows[:, layout.varint_offsets] < 0x80).all(axis=1)
        free &= ~ok
        if ok.all():
            matched = rows
        else:
            matched = rows[ok]
        if candidate.all():
            mask = ok
        else:
            mask = candidate.copy()
            mask[candidate] = ok
        yield mask, np.ascontiguousarray(matched).view(layout.dtype).reshape(-1)


def _concat(messages: list[bytes]) -> tuple[np.ndarray, np.ndarray]:
    """(bytes as uint8, (M,) int64 lengths) of a list of encoded messages."""
    lengths = np.fromiter(map(len, messages), np.int64, len(messages))
    return np.frombuffer(b"".join(messages), np.uint8), lengths


def _decode_error(what: str) -> DataError:
    return DataError(f"not a Scenario record (a {what} is corrupt)")


def _decode_states(messages: list[bytes]) -> dict[str, np.ndarray]:
    """Encoded ObjectStates -> one (M,) array per field (zeros where a field is unset)."""
    m = len(messages)
    out = {
        name: np.zeros(m, np.float64 if kind == "<f8" else np.float32)
        for name, kind in _STATE_TYPES.items()
        if name != "valid"
    }
    valid = np.zeros(m, np.bool_)
    buf, lengths = _concat(messages)
    done = np.zeros(m, np.bool_)
    for hit, rec in _match(buf, lengths, _STATE_READ):
        for name in out:
            out[name][hit] = rec[name]
        valid[hit] = rec["valid"] != 0
        done |= hit
    for hit, rec in _match(buf, lengths, _STATE_SHORT_READ):
        out["center_z"][hit] = rec["center_z"]
        valid[hit] = rec["valid"] != 0
        done |= hit
    for i in np.flatnonzero(~done).tolist():
        try:
            state = scenario_pb2.ObjectState.FromString(messages[i])
        except DecodeError:
            raise _decode_error("track state") from None
        for name, value in zip(_STATE_FIELDS, _get_state(state)):
            if name == "valid":
                valid[i] = value
            else:
                out[name][i] = value
    return {**out, "valid": valid}


def _decode_points(messages: list[bytes]) -> np.ndarray:
    """Encoded MapPoints -> (M, 3) float64."""
    xyz = np.zeros((len(messages), 3), np.float64)
    buf, lengths = _concat(messages)
    done = np.zeros(len(messages), np.bool_)
    for hit, rec in _match(buf, lengths, _POINT_READ):
        xyz[hit, 0] = rec["x"]
        xyz[hit, 1] = rec["y"]
        xyz[hit, 2] = rec["z"]
        done |= hit
    for i in np.flatnonzero(~done).tolist():
        try:
            xyz[i] = _get_xyz(map_pb2.MapPoint.FromString(messages[i]))
        except DecodeError:
            raise _decode_error("map point") from None
    return xyz


# --- proto -> Scenario ----------------------------------------------------------------------


def _tracks_from_view(tracks: Sequence[view_pb2.TrackView], num_steps: int) -> Tracks:
    a = len(tracks)
    for i, tr in enumerate(tracks):
        if len(tr.states) != num_steps:
            raise DataError(
                f"track {i} (id {tr.id}) has {len(tr.states)} states, "
                f"but the scenario has {num_steps} timestamps"
            )
    cols = _decode_states([s for tr in tracks for s in tr.states])

    def col(name: str) -> np.ndarray:
        return cols[name].reshape(a, num_steps)

    return Tracks(
        ids=np.array([tr.id for tr in tracks], dtype=np.int64),
        object_types=np.array([tr.object_type for tr in tracks], dtype=np.int8),
        x=col("center_x"),
        y=col("center_y"),
        z=col("center_z"),
        length=col("length"),
        width=col("width"),
        height=col("height"),
        heading=col("heading"),
        velocity_x=col("velocity_x"),
        velocity_y=col("velocity_y"),
        valid=col("valid"),
    )


def _rows(rows: list[tuple[int, ...]], width: int) -> np.ndarray:
    if not rows:
        return np.zeros((0, width), np.int64)
    return np.array(rows, dtype=np.int64).reshape(-1, width)


def _add_neighbors(
    neighbors: Sequence[map_pb2.LaneNeighbor],
    rows: list[tuple[int, ...]],
    boundaries: list[tuple[int, ...]],
    boundary_counts: list[int],
) -> int:
    """Append the rows and boundary segments of one lane's neighbours; returns their count."""
    for nb in neighbors:
        rows.append(_get_neighbor(nb))
        segments = nb.boundaries
        boundaries.extend(map(_get_boundary, segments))
        boundary_counts.append(len(segments))
    return len(neighbors)


@dataclass
class _MapRead:
    """A map being read feature by feature, as Python lists (arrays are built once, at the end).

    ``counts`` has one tuple per feature: its number of points, entry lanes, exit lanes,
    stop-sign lanes, left and right boundary segments, left and right neighbours.
    """

    ids: list[int] = field(default_factory=list)
    kinds: list[int] = field(default_factory=list)
    types: list[int] = field(default_factory=list)
    speed: list[float] = field(default_factory=list)
    interp: list[bool] = field(default_factory=list)
    point_blocks: list[Sequence[bytes]] = field(default_factory=list)
    counts: list[tuple[int, ...]] = field(default_factory=list)
    entry: list[int] = field(default_factory=list)
    exit_: list[int] = field(default_factory=list)
    stop: list[int] = field(default_factory=list)
    lb: list[tuple[int, ...]] = field(default_factory=list)
    rb: list[tuple[int, ...]] = field(default_factory=list)
    ln: list[tuple[int, ...]] = field(default_factory=list)
    rn: list[tuple[int, ...]] = field(default_factory=list)
    # Boundaries of neighbours: those of all left neighbours first, then right (MapFeatures).
    lnb_counts: list[int] = field(default_factory=list)
    lnb: list[tuple[int, ...]] = field(default_factory=list)
    rnb_counts: list[int] = field(default_factory=list)
    rnb: list[tuple[int, ...]] = field(default_factory=list)


def _read_lane(lane: view_pb2.LaneView, m: _MapRead) -> None:
    pts = lane.polyline
    m.point_blocks.append(pts)
    m.types.append(lane.type)
    m.speed.append(lane.speed_limit_mph)
    m.interp.append(lane.interpolating)
    # Each container is fetched once: every access builds a new wrapper object.
    values = lane.entry_lanes
    if n_entry := len(values):
        m.entry.extend(values)
    values = lane.exit_lanes
    if n_exit := len(values):
        m.exit_.extend(values)
    segments = lane.left_boundaries
    if n_lb := len(segments):
        m.lb.extend(map(_get_boundary, segments))
    segments = lane.right_boundaries
    if n_rb := len(segments):
        m.rb.extend(map(_get_boundary, segments))
    n_ln = _add_neighbors(lane.left_neighbors, m.ln, m.lnb, m.lnb_counts)
    n_rn = _add_neighbors(lane.right_neighbors, m.rn, m.rnb, m.rnb_counts)
    m.counts.append((len(pts), n_entry, n_exit, 0, n_lb, n_rb, n_ln, n_rn))


def _read_other(
    feat: view_pb2.MapFeatureView, kind: MapFeatureKind, which: str, m: _MapRead
) -> None:
    """Read a feature that is not a lane: a road line or edge, a stop sign or a polygon."""
    m.speed.append(0.0)
    m.interp.append(False)
    n_stop = 0
    pts: Sequence[bytes]
    if kind == MapFeatureKind.ROAD_LINE or kind == MapFeatureKind.ROAD_EDGE:
        line = feat.road_line if kind == MapFeatureKind.ROAD_LINE else feat.road_edge
        pts = line.polyline
        m.types.append(line.type)
    elif kind == MapFeatureKind.STOP_SIGN:
        sign = feat.stop_sign
        m.types.append(0)
        pts = (sign.position,)
        if sign.lane:
            m.stop.extend(sign.lane)
            n_stop = len(sign.lane)
    else:
        pts = getattr(feat, which).polygon
        m.types.append(0)
    m.point_blocks.append(pts)
    m.counts.append((len(pts), 0, 0, n_stop, 0, 0, 0, 0))


def _map_features(m: _MapRead) -> MapFeatures:
    """The arrays of the map read into ``m``."""
    counts = np.array(m.counts, dtype=np.int64).reshape(-1, 8).T
    points = _decode_points(list(chain.from_iterable(m.point_blocks)))
    return MapFeatures(
        ids=np.array(m.ids, dtype=np.int64),
        kinds=np.array(m.kinds, dtype=np.int8),
        types=np.array(m.types, dtype=np.int8),
        points_xyz=RaggedArray.from_counts(counts[0], points),
        speed_limit_mph=np.array(m.speed, dtype=np.float32),
        interpolating=np.array(m.interp, dtype=np.bool_),
        entry_lane_ids=RaggedArray.from_counts(counts[1], np.array(m.entry, dtype=np.int64)),
        exit_lane_ids=RaggedArray.from_counts(counts[2], np.array(m.exit_, dtype=np.int64)),
        stop_sign_lane_ids=RaggedArray.from_counts(counts[3], np.array(m.stop, dtype=np.int64)),
        left_boundaries=RaggedArray.from_counts(counts[4], _rows(m.lb, 4)),
        right_boundaries=RaggedArray.from_counts(counts[5], _rows(m.rb, 4)),
        left_neighbors=RaggedArray.from_counts(counts[6], _rows(m.ln, 5)),
        right_neighbors=RaggedArray.from_counts(counts[7], _rows(m.rn, 5)),
        neighbor_boundaries=RaggedArray.from_counts(
            m.lnb_counts + m.rnb_counts, _rows(m.lnb + m.rnb, 4)
        ),
    )


def _map_from_view(features: Sequence[view_pb2.MapFeatureView]) -> MapFeatures:
    m = _MapRead()
    for feat in features:
        which = feat.WhichOneof("feature_data")
        if which is None:
            # A feature without data carries nothing golfer can use; WOMD has none.
            continue
        kind = _KIND_OF_FIELD[which]
        m.ids.append(feat.id)
        m.kinds.append(kind)
        if kind == MapFeatureKind.LANE:
            _read_lane(feat.lane, m)
        else:
            _read_other(feat, kind, which, m)
    return _map_features(m)


def _signals_from_proto(steps: Sequence[scenario_pb2.DynamicMapState]) -> TrafficSignals:
    t = len(steps)
    counts = [len(step.lane_states) for step in steps]
    s = max(counts, default=0)
    lane_ids = np.zeros((t, s), np.int64)
    kinds = np.zeros((t, s), np.int8)
    stop_xyz = np.zeros((t, s, 3), np.float64)
    valid = np.arange(s)[None, :] < np.asarray(counts, np.int64).reshape(t, 1)
    if sum(counts):
        flat = [ls for step in steps for ls in step.lane_states]
        ids_states = np.array([_get_lane_state(ls) for ls in flat], dtype=np.int64)
        lane_ids[valid] = ids_states[:, 0]
        kinds[valid] = ids_states[:, 1]
        stop_xyz[valid] = np.array([_get_xyz(ls.stop_point) for ls in flat], dtype=np.float64)
    return TrafficSignals(lane_ids=lane_ids, states=kinds, stop_points_xyz=stop_xyz, valid=valid)


def _scenario_from_view(msg: view_pb2.ScenarioView) -> Scenario:
    timestamps = np.array(msg.timestamps_seconds, dtype=np.float64)
    required = msg.tracks_to_predict
    return Scenario(
        scenario_id=msg.scenario_id,
        timestamps_seconds=timestamps,
        current_time_index=msg.current_time_index,
        sdc_track_index=msg.sdc_track_index,
        tracks=_tracks_from_view(msg.tracks, len(timestamps)),
        tracks_to_predict=np.array([r.track_index for r in required], dtype=np.int64),
        tracks_to_predict_difficulty=np.array([r.difficulty for r in required], dtype=np.int8),
        objects_of_interest=np.array(msg.objects_of_interest, dtype=np.int64),
        map=_map_from_view(msg.map_features),
        signals=_signals_from_proto(msg.dynamic_map_states),
    )


def _parse_view(data: bytes) -> view_pb2.ScenarioView:
    msg = view_pb2.ScenarioView()
    try:
        msg.ParseFromString(data)
    except DecodeError:
        raise DataError("not a Scenario record (its wire format is corrupt)") from None
    return msg


def scenario_from_proto(msg: scenario_pb2.Scenario) -> Scenario:
    """The typed scenario of a ``Scenario`` message.

    Raises:
        DataError: the message is inconsistent (e.g. a track whose state count differs from the
            number of timestamps, a ``tracks_to_predict`` index outside the tracks).
    """
    # Re-reading the bytes through the view is cheaper than touching every state from Python.
    return _checked_scenario(_parse_view(msg.SerializeToString()))


def _checked_scenario(msg: view_pb2.ScenarioView) -> Scenario:
    try:
        scenario = _scenario_from_view(msg)
    except (OverflowError, ValueError, IndexError) as exc:
        if isinstance(exc, DataError):
            raise
        # An enum or id outside its numpy type (e.g. an object type of 300 for int8).
        raise DataError(f"not a Scenario record (a value does not fit its field: {exc})") from None
    return validate_scenario(scenario)


def parse_scenario(data: bytes) -> Scenario:
    """The typed scenario of one serialized ``Scenario`` record, checked for validity.

    Raises:
        DataError: the bytes are not a (consistent) ``Scenario``, or hold values no valid scenario
            has (see :func:`golfer.scenario.scenario_problem`); the caller adds the file and
            record (see :func:`golfer.io.read_scenarios`).
    """
    msg = _parse_view(data)
    if not msg.HasField("scenario_id") and not msg.timestamps_seconds:
        raise DataError("not a Scenario record: no scenario_id and no timestamps")
    return _checked_scenario(msg)


# --- Scenario -> proto ----------------------------------------------------------------------


def _framed(layout: _Layout) -> np.dtype:
    """dtype of one entry of a repeated message field (tag, length, message in ``layout``)."""
    dtype = layout.dtype
    assert dtype.itemsize < 0x80  # the length fits in one varint byte
    return np.dtype([("tag", "u1"), ("len", "u1"), ("m", dtype)])


def _fill(records: np.ndarray, number: int, layout: _Layout) -> None:
    records["tag"] = (number << 3) | 2
    records["len"] = layout.dtype.itemsize
    for name, tag in layout.tags.items():
        records["m"][name] = tag


# Field number of the repeated MapPoint field of each MapFeatureKind (0: stop signs use
# ``position`` instead).
_POINT_FIELD_OF_KIND = np.array([8, 2, 2, 0, 1, 1, 1], np.uint8)


def _encode_points(m: MapFeatures) -> tuple[bytes, int]:
    """All map points as wire bytes of repeated MapPoint entries, and the bytes per point.

    Point ``i`` occupies ``[i * size, (i + 1) * size)``, tagged with its feature's field.
    """
    xyz = m.points_xyz.values
    block = np.empty(xyz.shape[0], dtype=_framed(_POINT_FULL))
    _fill(block, 0, _POINT_FULL)
    fields = _POINT_FIELD_OF_KIND[m.kinds.astype(np.intp)]
    block["tag"] = np.repeat((fields << 3) | 2, m.points_xyz.lengths())
    block["m"]["x"] = xyz[:, 0]
    block["m"]["y"] = xyz[:, 1]
    block["m"]["z"] = xyz[:, 2]
    return block.tobytes(), block.dtype.itemsize


def _short_state_bytes() -> np.ndarray:
    """(61,) bool over the bytes of a framed full state: those a short state keeps.

    A short state holds only center_z and valid (see :data:`_STATE_SHORT`).
    """
    dtype = _framed(_STATE_FULL)
    keep = np.zeros(dtype.itemsize, np.bool_)
    keep[:2] = True  # tag and length
    base = _offset(dtype, "m")
    full = _STATE_FULL.dtype
    for name in ("tag_center_z", "center_z", "tag_valid", "valid"):
        offset = base + _offset(full, name)
        keep[offset : offset + full[name].itemsize] = True
    assert int(keep.sum()) == 2 + _STATE_SHORT.dtype.itemsize
    return keep


_SHORT_KEEP = _short_state_bytes()
_ZERO_WHEN_SHORT = tuple(n for n in _STATE_FIELDS if n not in ("center_z", "valid"))


def _encode_tracks(tracks: Tracks) -> list[bytes]:
    """The wire bytes of each track's repeated ``states`` field.

    An invalid state whose fields other than center_z are all +0.0 is written with only
    center_z and valid, as WOMD writes it; other states carry every field.
    """
    a, t = tracks.valid.shape
    block = np.empty((a, t), dtype=_framed(_STATE_FULL))
    _fill(block, 3, _STATE_FULL)
    m = block["m"]
    m["center_x"] = tracks.x
    m["center_y"] = tracks.y
    m["center_z"] = tracks.z
    for name in ("length", "width", "height", "heading", "velocity_x", "velocity_y"):
        m[name] = getattr(tracks, name)
    m["valid"] = tracks.valid
    short = ~tracks.valid
    for name in _ZERO_WHEN_SHORT:
        short &= m[name].view(np.uint64 if m[name].dtype.itemsize == 8 else np.uint32) == 0
    block["len"][short] = _STATE_SHORT.dtype.itemsize
    raw = block.view(np.uint8).reshape(a, t, block.dtype.itemsize)
    keep = np.ones(raw.shape, np.bool_)
    keep[short] = _SHORT_KEEP
    flat = raw[keep]
    ends = np.cumsum(keep.reshape(a, t * raw.shape[2]).sum(axis=1)).tolist()
    starts = [0, *ends[:-1]]
    return [flat[s:e].tobytes() for s, e in zip(starts, ends)]


def scenario_to_proto(scenario: Scenario) -> scenario_pb2.Scenario:
    """The ``Scenario`` message of a typed scenario (every field golfer models).

    Raises:
        DataError: a value the schema cannot hold (e.g. an object type outside the enum).
    """
    try:
        return _scenario_to_proto(scenario)
    except DataError:
        raise
    except (ValueError, TypeError, OverflowError) as exc:
        raise DataError(f"scenario {scenario.scenario_id}: cannot encode: {exc}") from None


def _scenario_to_proto(scenario: Scenario) -> scenario_pb2.Scenario:
    msg = scenario_pb2.Scenario()
    msg.scenario_id = scenario.scenario_id
    msg.timestamps_seconds.extend(scenario.timestamps_seconds.tolist())
    msg.current_time_index = scenario.current_time_index
    msg.sdc_track_index = scenario.sdc_track_index

    tr = scenario.tracks
    for track_id, object_type, states in zip(
        tr.ids.tolist(), tr.object_types.tolist(), _encode_tracks(tr)
    ):
        msg.tracks.add(id=track_id, object_type=object_type).MergeFromString(states)

    sig = scenario.signals
    counts = sig.valid.sum(axis=1).tolist()
    lanes = sig.lane_ids[sig.valid].tolist()
    states = sig.states[sig.valid].tolist()
    stops = sig.stop_points_xyz[sig.valid].tolist()
    first = 0
    for count in counts:
        dyn = msg.dynamic_map_states.add()
        for k in range(first, first + count):
            x, y, z = stops[k]
            dyn.lane_states.add(lane=lanes[k], state=states[k]).stop_point.MergeFrom(
                map_pb2.MapPoint(x=x, y=y, z=z)
            )
        first += count

    _map_to_proto(scenario.map, msg)

    for index, difficulty in zip(
        scenario.tracks_to_predict.tolist(), scenario.tracks_to_predict_difficulty.tolist()
    ):
        msg.tracks_to_predict.add(track_index=index, difficulty=difficulty)
    msg.objects_of_interest.extend(scenario.objects_of_interest.tolist())
    return msg


def _boundary_kwargs(row: list[int]) -> dict[str, int]:
    return {
        "lane_start_index": row[0],
        "lane_end_index": row[1],
        "boundary_feature_id": row[2],
        "boundary_type": row[3],
    }


@dataclass(frozen=True)
class _ListRows:
    """A ragged array as Python lists: per-row slices in the writing loop are list slices."""

    offsets: list[int]
    values: list[Any]

    @classmethod
    def of(cls, ragged: RaggedArray) -> _ListRows:
        return cls(ragged.offsets.tolist(), ragged.values.tolist())

    def __getitem__(self, row: int) -> list[Any]:
        return self.values[self.offsets[row] : self.offsets[row + 1]]


@dataclass(frozen=True)
class _MapLists:
    """The arrays of a map as Python lists, converted once for the per-feature writing loop."""

    entry: _ListRows
    exit_: _ListRows
    stop: _ListRows
    lb: _ListRows
    rb: _ListRows
    ln: _ListRows
    rn: _ListRows
    nb: _ListRows
    speed: list[float]
    interp: list[bool]
    types: list[int]

    @classmethod
    def of(cls, m: MapFeatures) -> _MapLists:
        return cls(
            entry=_ListRows.of(m.entry_lane_ids),
            exit_=_ListRows.of(m.exit_lane_ids),
            stop=_ListRows.of(m.stop_sign_lane_ids),
            lb=_ListRows.of(m.left_boundaries),
            rb=_ListRows.of(m.right_boundaries),
            ln=_ListRows.of(m.left_neighbors),
            rn=_ListRows.of(m.right_neighbors),
            nb=_ListRows.of(m.neighbor_boundaries),
            speed=m.speed_limit_mph.astype(np.float64).tolist(),
            interp=m.interpolating.tolist(),
            types=m.types.tolist(),
        )


def _add_neighbor_rows(
    target: Any, neighbors: _ListRows, boundaries: _ListRows, f: int, base: int
) -> None:
    """Add lane ``f``'s neighbours; ``base``: the boundaries' row of the side's first neighbour."""
    for j in range(neighbors.offsets[f], neighbors.offsets[f + 1]):
        r = neighbors.values[j]
        n = target.add(
            feature_id=r[0],
            self_start_index=r[1],
            self_end_index=r[2],
            neighbor_start_index=r[3],
            neighbor_end_index=r[4],
        )
        for row in boundaries[base + j]:
            n.boundaries.add(**_boundary_kwargs(row))


def _write_lane(data: Any, f: int, lists: _MapLists, n_left: int) -> None:
    """Fill the LaneCenter message ``data`` with lane ``f`` (protobuf enums take plain ints)."""
    data.speed_limit_mph = lists.speed[f]
    data.type = lists.types[f]
    if lists.interp[f]:  # WOMD leaves the field unset when false
        data.interpolating = True
    data.entry_lanes.extend(lists.entry[f])
    data.exit_lanes.extend(lists.exit_[f])
    for row in lists.lb[f]:
        data.left_boundaries.add(**_boundary_kwargs(row))
    for row in lists.rb[f]:
        data.right_boundaries.add(**_boundary_kwargs(row))
    _add_neighbor_rows(data.left_neighbors, lists.ln, lists.nb, f, 0)
    _add_neighbor_rows(data.right_neighbors, lists.rn, lists.nb, f, n_left)


def _write_stop_sign(
    data: map_pb2.StopSign, feature_id: int, points: np.ndarray, lanes: list[int]
) -> None:
    data.SetInParent()
    if len(points) > 1:
        raise DataError(f"map feature {feature_id}: a stop sign has one position")
    if len(points):
        data.position.x, data.position.y, data.position.z = points[0].tolist()
    data.lane.extend(lanes)


def _map_to_proto(m: MapFeatures, msg: scenario_pb2.Scenario) -> None:
    lists = _MapLists.of(m)
    n_left = len(m.left_neighbors.values)
    points, size = _encode_points(m)
    po = m.points_xyz.offsets.tolist()
    for f, (feature_id, kind) in enumerate(zip(m.ids.tolist(), m.kinds.tolist())):
        feat = msg.map_features.add(id=feature_id)
        data = getattr(feat, _KIND_FIELDS[kind])
        start, end = po[f], po[f + 1]
        if kind == MapFeatureKind.STOP_SIGN:
            _write_stop_sign(data, feature_id, m.points_xyz[f], lists.stop[f])
            continue
        if kind == MapFeatureKind.LANE:
            _write_lane(data, f, lists, n_left)
        elif kind in (MapFeatureKind.ROAD_LINE, MapFeatureKind.ROAD_EDGE):
            data.type = lists.types[f]
        else:
            data.SetInParent()
        if end > start:
            data.MergeFromString(points[start * size : end * size])


def scenario_to_bytes(scenario: Scenario) -> bytes:
    """The serialized ``Scenario`` record of a typed scenario."""
    return scenario_to_proto(scenario).SerializeToString()


__all__ = [
    "parse_scenario",
    "scenario_from_proto",
    "scenario_to_bytes",
    "scenario_to_proto",
]
