"""One long SUMO run in-process (libsumo), recorded as flat per-step rows.

Legend: S recorded steps, R rows (one per object per step), O objects, L signal links.
Many scenario windows are later cut from one recording (:mod:`golfer.sim.windows`), so SUMO
starts once per network rather than once per scenario.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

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


def signal_states(state_strings: list[str], road: RoadMap) -> np.ndarray:
    """(L,) int8 SignalState of every link of ``road`` from each light's SUMO state string.

    ``state_strings`` holds one string per ``road.tls_ids``; a link whose index lies beyond its
    light's string is ``UNKNOWN``.
    """
    lengths = np.array([len(text) for text in state_strings], dtype=np.int64)
    codes = np.frombuffer("".join(state_strings).encode("ascii"), dtype=np.uint8)
    starts = np.cumsum(lengths) - lengths
    tls, index = road.link_tls, road.link_index
    ok = tls < len(lengths)
    ok[ok] = index[ok] < lengths[tls[ok]]
    out = np.full(len(tls), SignalState.UNKNOWN, dtype=np.int8)
    out[ok] = _SIGNAL_LUT[codes[starts[tls[ok]] + index[ok]]]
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


def _record(lib: ModuleType, road: RoadMap, *, warmup_s: float, record_s: float) -> Recording:
    veh, per, sim, tl = lib.vehicle, lib.person, lib.simulation, lib.trafficlight
    var_pos, var_angle = lib.VAR_POSITION, lib.VAR_ANGLE
    var_speed, var_lane = lib.VAR_SPEED, lib.VAR_LANE_ID
    veh_vars = [var_pos, var_angle, var_speed, var_lane]
    per_vars = [var_pos, var_angle, var_speed]
    lane_ids, lane_edge = road.lane_ids, road.lane_edge
    object_index: dict[str, int] = {}
    kinds: list[int] = []
    half_length: list[float] = []
    warm_steps = round(warmup_s / STEP_S)
    rec_steps = round(record_s / STEP_S)
    rows_obj: list[int] = []
    rows_xy: list[tuple[float, float]] = []
    rows_angle: list[float] = []
    rows_speed: list[float] = []
    rows_lane: list[int] = []
    rows_edge: list[int] = []
    step_offsets = [0]
    signals = np.zeros((rec_steps, len(road.link_tls)), dtype=np.int8)
    last_states: list[str] | None = None
    last_signal = np.zeros(len(road.link_tls), dtype=np.int8)

    def register(sumo_id: str, type_id: str) -> None:
        kind = kind_of_type(type_id)
        object_index[sumo_id] = len(kinds)
        kinds.append(kind)
        half_length.append(ALL_KINDS[kind].length_m / 2.0 if kind != KIND_INDEX["ped"] else 0.0)

    for step in range(warm_steps + rec_steps):
        sim.step()
        for vid in sim.getDepartedIDList():
            veh.subscribe(vid, veh_vars)
            register(vid, veh.getTypeID(vid))
        for pid in sim.getDepartedPersonIDList():
            per.subscribe(pid, per_vars)
            register(pid, "ped")
        if step < warm_steps:
            continue
        # TraCI hands results over per object; one comprehension per field keeps the Python
        # work per row small, and the geometry is done on whole arrays below.
        for results, on_lanes in (
            (veh.getAllSubscriptionResults(), True),
            (per.getAllSubscriptionResults(), False),
        ):
            values = results.values()
            rows_obj.extend([object_index[i] for i in results])
            rows_xy.extend([r[var_pos] for r in values])
            rows_angle.extend([r[var_angle] for r in values])
            rows_speed.extend([r[var_speed] for r in values])
            if on_lanes:
                lanes = [r[var_lane] for r in values]
                rows_lane.extend([lane_ids.get(lane, -1) for lane in lanes])
                rows_edge.extend([lane_edge.get(lane, -1) for lane in lanes])
            else:
                rows_lane.extend([-1] * len(results))
                rows_edge.extend([-1] * len(results))
        step_offsets.append(len(rows_obj))
        if road.tls_ids:
            states = [tl.getRedYellowGreenState(t) for t in road.tls_ids]
            if states != last_states:
                last_signal = signal_states(states, road)
                last_states = states
            signals[step - warm_steps] = last_signal
    obj = np.array(rows_obj, dtype=np.int64)
    # SUMO: position is the front bumper (pedestrians: their centre, half length 0), angle is
    # degrees clockwise from north.
    rad = np.radians(90.0 - np.array(rows_angle, dtype=np.float64))
    cos, sin = np.cos(rad), np.sin(rad)
    back = np.array(half_length, dtype=np.float64)[obj]
    xy = np.array(rows_xy, dtype=np.float64).reshape(-1, 2)
    return Recording(
        step_offsets=np.array(step_offsets, dtype=np.int64),
        obj=obj,
        x=xy[:, 0] - back * cos,
        y=xy[:, 1] - back * sin,
        heading=np.arctan2(sin, cos).astype(np.float32),
        speed=np.array(rows_speed, dtype=np.float32),
        lane=np.array(rows_lane, dtype=np.int64),
        edge=np.array(rows_edge, dtype=np.int64),
        kind=np.array(kinds, dtype=np.int64),
        signals=signals,
    )
