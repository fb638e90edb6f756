"""One long SUMO run in-process (libsumo), recorded as flat per-step rows.

Legend: S recorded steps, R rows (one per object per step), O objects, L signal links.
Many scenario windows are later cut from one recording (:mod:`golfer.sim.windows`), so SUMO
starts once per network rather than once per scenario.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from golfer.constants import STEP_S, SignalState
from golfer.sim import _sumo
from golfer.sim.network import RoadMap
from golfer.sim.traffic import ALL_KINDS, KIND_INDEX, kind_of_type

# SUMO link-state characters -> WOMD signal states (docs: TraCI "Traffic Lights Value Retrieval").
_SIGNAL_LUT = np.full(256, SignalState.UNKNOWN, dtype=np.int8)
for _char, _state in {
    "r": SignalState.STOP,
    "y": SignalState.CAUTION,
    "Y": SignalState.CAUTION,
    "u": SignalState.CAUTION,
    "g": SignalState.GO,
    "G": SignalState.GO,
    "s": SignalState.FLASHING_STOP,
    "o": SignalState.FLASHING_CAUTION,
    "O": SignalState.UNKNOWN,
}.items():
    _SIGNAL_LUT[ord(_char)] = _state
# Left and U-turn links show arrows: red, yellow and protected green ("G") arrows; a permissive
# green ("g", yield to oncoming traffic) is the round green light.
_ARROW_LUT = _SIGNAL_LUT.copy()
for _char, _state in {
    "r": SignalState.ARROW_STOP,
    "y": SignalState.ARROW_CAUTION,
    "Y": SignalState.ARROW_CAUTION,
    "u": SignalState.ARROW_CAUTION,
    "G": SignalState.ARROW_GO,
}.items():
    _ARROW_LUT[ord(_char)] = _state


def signal_states(state_strings: list[str], road: RoadMap) -> np.ndarray:
    """(L,) int8 SignalState of every link of ``road`` from each light's SUMO state string.

    ``state_strings`` holds one string per ``road.tls_ids``; a link whose index lies beyond its
    light's string is ``UNKNOWN``; links with ``road.link_arrow`` read arrow states.
    """
    lengths = np.array([len(text) for text in state_strings], dtype=np.int64)
    codes = np.frombuffer("".join(state_strings).encode("ascii"), dtype=np.uint8)
    starts = np.cumsum(lengths) - lengths
    tls, index = road.link_tls, road.link_index
    ok = tls < len(lengths)
    ok[ok] = index[ok] < lengths[tls[ok]]
    out = np.full(len(tls), SignalState.UNKNOWN, dtype=np.int8)
    char = codes[starts[tls[ok]] + index[ok]]
    out[ok] = np.where(road.link_arrow[ok], _ARROW_LUT[char], _SIGNAL_LUT[char])
    return out


@dataclass(frozen=True, eq=False)
class Recording:
    """Every object state of a simulation, one row per object per recorded step.

    Attributes:
        step_offsets: (S + 1,) int64 CSR: rows of step ``s`` are ``step_offsets[s]:[s + 1]``.
        obj: (R,) int64 object index.
        x, y: (R,) float64 box centre, metres.
        heading: (R,) float32 radians, counterclockwise from +x.
        speed: (R,) float32 metres per second along the heading.
        lane: (R,) int64 WOMD lane id the object is on (-1: none, e.g. on a sidewalk).
        edge: (R,) int64 SUMO edge index of that lane (-1: none).
        kind: (O,) int64 index into :data:`golfer.sim.traffic.ALL_KINDS`.
        signals: (S, L) int8 SignalState of every link of the road map.
    """

    step_offsets: np.ndarray
    obj: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    lane: np.ndarray
    edge: np.ndarray
    kind: np.ndarray
    signals: np.ndarray

    @property
    def num_steps(self) -> int:
        return int(self.step_offsets.shape[0] - 1)


def simulate_network(
    net_path: Path,
    routes_path: Path,
    road: RoadMap,
    *,
    seed: int,
    warmup_s: float,
    record_s: float,
) -> Recording:
    """Run SUMO on ``net_path`` with ``routes_path`` and record ``record_s`` after ``warmup_s``."""
    ls = _sumo.libsumo()
    ls.start(
        [
            "sumo",
            "-n",
            str(net_path),
            "-r",
            str(routes_path),
            "--step-length",
            f"{STEP_S}",
            "--seed",
            str(seed % 2**31),
            "--lanechange.duration",
            "3",
            "--time-to-teleport",
            "60",
            "--ignore-route-errors",
            "true",
            "--no-step-log",
            "true",
            "--no-warnings",
            "true",
            "--duration-log.disable",
            "true",
        ]
    )
    try:
        return _record(ls, road, warmup_s=warmup_s, record_s=record_s)
    finally:
        ls.close()


@dataclass(eq=False)
class _Rows:
    """The growing per-row lists of a recording and the objects seen so far."""

    road: RoadMap
    object_index: dict[str, int] = field(default_factory=dict)
    kinds: list[int] = field(default_factory=list)
    half_length: list[float] = field(default_factory=list)
    obj: list[int] = field(default_factory=list)
    xy: list[tuple[float, float]] = field(default_factory=list)
    angle: list[float] = field(default_factory=list)
    speed: list[float] = field(default_factory=list)
    lane: list[int] = field(default_factory=list)
    edge: list[int] = field(default_factory=list)
    step_offsets: list[int] = field(default_factory=lambda: [0])

    def register(self, sumo_id: str, type_id: str) -> None:
        """Give a newly departed object its index, kind and half length."""
        kind = kind_of_type(type_id)
        self.object_index[sumo_id] = len(self.kinds)
        self.kinds.append(kind)
        ped = kind == KIND_INDEX["ped"]
        self.half_length.append(0.0 if ped else ALL_KINDS[kind].length_m / 2.0)

    def add(self, results: dict[str, dict[int, Any]], lib: ModuleType, on_lanes: bool) -> None:
        """Append one step's subscription results (vehicles ``on_lanes``, people not)."""
        # TraCI hands results over per object; one comprehension per field keeps the Python
        # work per row small, and the geometry is done on whole arrays in ``recording``.
        pos, angle, speed, lane_var = (
            lib.VAR_POSITION,
            lib.VAR_ANGLE,
            lib.VAR_SPEED,
            lib.VAR_LANE_ID,
        )
        values = results.values()
        self.obj.extend([self.object_index[i] for i in results])
        self.xy.extend([r[pos] for r in values])
        self.angle.extend([r[angle] for r in values])
        self.speed.extend([r[speed] for r in values])
        if on_lanes:
            lane_ids, lane_edge = self.road.lane_ids, self.road.lane_edge
            lanes = [r[lane_var] for r in values]
            self.lane.extend([lane_ids.get(lane, -1) for lane in lanes])
            self.edge.extend([lane_edge.get(lane, -1) for lane in lanes])
        else:
            self.lane.extend([-1] * len(results))
            self.edge.extend([-1] * len(results))

    def recording(self, signals: np.ndarray) -> Recording:
        """The rows as a :class:`Recording` (box centres and WOMD headings)."""
        obj = np.array(self.obj, dtype=np.int64)
        # SUMO: position is the front bumper (pedestrians: their centre, half length 0), angle
        # is degrees clockwise from north.
        rad = np.radians(90.0 - np.array(self.angle, dtype=np.float64))
        cos, sin = np.cos(rad), np.sin(rad)
        back = np.array(self.half_length, dtype=np.float64)[obj]
        xy = np.array(self.xy, dtype=np.float64).reshape(-1, 2)
        return Recording(
            step_offsets=np.array(self.step_offsets, dtype=np.int64),
            obj=obj,
            x=xy[:, 0] - back * cos,
            y=xy[:, 1] - back * sin,
            heading=np.arctan2(sin, cos).astype(np.float32),
            speed=np.array(self.speed, dtype=np.float32),
            lane=np.array(self.lane, dtype=np.int64),
            edge=np.array(self.edge, dtype=np.int64),
            kind=np.array(self.kinds, dtype=np.int64),
            signals=signals,
        )


@dataclass(eq=False)
class _Signals:
    """Signal states per recorded step; SUMO's state strings are converted only on change."""

    road: RoadMap
    states: np.ndarray
    last_strings: list[str] | None = None
    last_states: np.ndarray | None = None

    def record(self, lib: ModuleType, row: int) -> None:
        if not self.road.tls_ids:
            return
        strings = [lib.trafficlight.getRedYellowGreenState(t) for t in self.road.tls_ids]
        if strings != self.last_strings or self.last_states is None:
            self.last_states = signal_states(strings, self.road)
            self.last_strings = strings
        self.states[row] = self.last_states


def _record(lib: ModuleType, road: RoadMap, *, warmup_s: float, record_s: float) -> Recording:
    """Step SUMO through ``warmup_s`` then ``record_s``, recording every object and light."""
    veh, per, sim = lib.vehicle, lib.person, lib.simulation
    veh_vars = [lib.VAR_POSITION, lib.VAR_ANGLE, lib.VAR_SPEED, lib.VAR_LANE_ID]
    per_vars = [lib.VAR_POSITION, lib.VAR_ANGLE, lib.VAR_SPEED]
    warm_steps = round(warmup_s / STEP_S)
    rec_steps = round(record_s / STEP_S)
    rows = _Rows(road)
    signals = _Signals(road, np.zeros((rec_steps, len(road.link_tls)), dtype=np.int8))
    for step in range(warm_steps + rec_steps):
        sim.step()
        for vid in sim.getDepartedIDList():
            veh.subscribe(vid, veh_vars)
            rows.register(vid, veh.getTypeID(vid))
        for pid in sim.getDepartedPersonIDList():
            per.subscribe(pid, per_vars)
            rows.register(pid, "ped")
        if step < warm_steps:
            continue
        rows.add(veh.getAllSubscriptionResults(), lib, on_lanes=True)
        rows.add(per.getAllSubscriptionResults(), lib, on_lanes=False)
        rows.step_offsets.append(len(rows.obj))
        signals.record(lib, step - warm_steps)
    return rows.recording(signals.states)
