"""One long SUMO run in-process (libsumo), recorded as flat per-step rows.

Legend: S recorded steps, R rows (one per object per step), O objects, L signal links.
Many scenario windows are later cut from one recording (:mod:`golfer.sim.windows`), so SUMO
starts once per network rather than once per scenario.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from golfer.constants import STEP_S, SignalState
from golfer.errors import GolferError
from golfer.geometry import wrap_angle
from golfer.sim import _sumo
from golfer.sim.network import RoadMap
from golfer.sim.traffic import ALL_KINDS, KIND_INDEX, kind_of_type

SUMO_STEP_S = 2 * STEP_S
"""SUMO's step: twice WOMD's, and the states halfway are interpolated (:func:`midpoints`).
SUMO moves a vehicle at its new speed through a whole step, so the halfway position is exact;
the step costs the same at either length, so this halves the simulation time."""


def _state_table(states: dict[str, SignalState], base: np.ndarray | None = None) -> np.ndarray:
    """(256,) int8 lookup from a SUMO link-state character to its WOMD state."""
    table = np.full(256, SignalState.UNKNOWN, dtype=np.int8) if base is None else base.copy()
    for char, state in states.items():
        table[ord(char)] = state
    return table


# SUMO link-state characters -> WOMD signal states (docs: TraCI "Traffic Lights Value Retrieval").
_SIGNAL_LUT = _state_table(
    {
        "r": SignalState.STOP,
        "y": SignalState.CAUTION,
        "Y": SignalState.CAUTION,
        "u": SignalState.CAUTION,
        "g": SignalState.GO,
        "G": SignalState.GO,
        "s": SignalState.FLASHING_STOP,
        "o": SignalState.FLASHING_CAUTION,
        "O": SignalState.UNKNOWN,
    }
)
# Left and U-turn links show arrows: red, yellow and protected green ("G") arrows; a permissive
# green ("g", yield to oncoming traffic) is the flashing yellow arrow, which WOMD reports as an
# arrow caution (in the real files of ../shared/womd arrow cautions are 5.3% of the lane
# states, round cautions none).
_ARROW_LUT = _state_table(
    {
        "r": SignalState.ARROW_STOP,
        "y": SignalState.ARROW_CAUTION,
        "Y": SignalState.ARROW_CAUTION,
        "u": SignalState.ARROW_CAUTION,
        "g": SignalState.ARROW_CAUTION,
        "G": SignalState.ARROW_GO,
    },
    base=_SIGNAL_LUT,
)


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


class SumoError(GolferError, RuntimeError):
    """libsumo failed while starting or running a simulation (the caller may draw another
    network)."""


def _sumo_args(net_path: Path, routes_path: Path, seed: int) -> list[str]:
    return [
        "sumo",
        "-n",
        str(net_path),
        "-r",
        str(routes_path),
        "--step-length",
        f"{SUMO_STEP_S}",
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


@contextmanager
def started(
    net_path: Path, routes_path: Path, road: RoadMap, *, seed: int, warmup_s: float
) -> Iterator[Simulation]:
    """SUMO on ``net_path`` with ``routes_path``, run through ``warmup_s``; closed on exit."""
    ls = _sumo.libsumo()
    try:
        ls.start(_sumo_args(net_path, routes_path, seed))
    except RuntimeError as exc:  # libsumo's TraCIException
        raise SumoError(f"{net_path}: SUMO did not start ({exc})") from exc
    try:
        yield Simulation.warmed_up(ls, road, warmup_s)
    finally:
        ls.close()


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
    with started(net_path, routes_path, road, seed=seed, warmup_s=warmup_s) as sim:
        return sim.record(record_s)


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
    rows: list[np.ndarray] = field(default_factory=list)
    last_strings: list[str] | None = None
    last_states: np.ndarray | None = None

    def record(self, lib: ModuleType) -> None:
        if not self.road.tls_ids:
            self.rows.append(np.zeros(len(self.road.link_tls), dtype=np.int8))
            return
        strings = [lib.trafficlight.getRedYellowGreenState(t) for t in self.road.tls_ids]
        if strings != self.last_strings or self.last_states is None:
            self.last_states = signal_states(strings, self.road)
            self.last_strings = strings
        self.rows.append(self.last_states)

    def states(self) -> np.ndarray:
        """(S, L) int8 states of the steps recorded so far."""
        empty = np.zeros((0, len(self.road.link_tls)), dtype=np.int8)
        return np.stack(self.rows) if self.rows else empty


def _subscribe(lib: ModuleType, rows: _Rows, vehicles: list[str], people: list[str]) -> None:
    """Subscribe to the states of newly seen ``vehicles`` and ``people`` and register them."""
    veh_vars = [lib.VAR_POSITION, lib.VAR_ANGLE, lib.VAR_SPEED, lib.VAR_LANE_ID]
    per_vars = [lib.VAR_POSITION, lib.VAR_ANGLE, lib.VAR_SPEED]
    for vid in vehicles:
        lib.vehicle.subscribe(vid, veh_vars)
        rows.register(vid, lib.vehicle.getTypeID(vid))
    for pid in people:
        lib.person.subscribe(pid, per_vars)
        rows.register(pid, "ped")


@dataclass(eq=False)
class Simulation:
    """A SUMO run past its warm-up, recorded as far as :meth:`record` was asked: a caller cuts
    windows from what is recorded and runs on only when it needs more (SUMO neither knows nor
    cares where the run will end, so what is recorded does not depend on it)."""

    lib: ModuleType
    road: RoadMap
    rows: _Rows
    signals: _Signals

    @classmethod
    def warmed_up(cls, lib: ModuleType, road: RoadMap, warmup_s: float) -> Simulation:
        """Step ``lib``'s simulation through ``warmup_s`` and subscribe whoever is out there."""
        sim = cls(lib, road, _Rows(road), _Signals(road))
        warm_steps = round(warmup_s / SUMO_STEP_S)
        try:
            for _ in range(warm_steps):
                # Nobody is subscribed during the warm-up (subscriptions cost at every step).
                lib.simulation.step()
            if warm_steps:
                _subscribe(
                    lib, sim.rows, list(lib.vehicle.getIDList()), list(lib.person.getIDList())
                )
        except RuntimeError as exc:  # libsumo's TraCIException
            raise SumoError(f"SUMO failed in the warm-up ({exc})") from exc
        return sim

    @property
    def recorded_steps(self) -> int:
        """SUMO steps recorded so far."""
        return len(self.rows.step_offsets) - 1

    def record(self, record_s: float) -> Recording:
        """The first ``record_s`` after the warm-up at ``STEP_S`` (:func:`midpoints`), stepping
        SUMO on as far as that needs."""
        out_steps = round(record_s / STEP_S)
        try:
            while self.recorded_steps < out_steps // 2 + 1:
                self._step()
        except RuntimeError as exc:  # libsumo's TraCIException
            raise SumoError(f"SUMO failed at {self.recorded_steps} recorded steps ({exc})") from exc
        return truncate(midpoints(self.rows.recording(self.signals.states())), out_steps)

    def _step(self) -> None:
        lib, sim = self.lib, self.lib.simulation
        sim.step()
        _subscribe(lib, self.rows, sim.getDepartedIDList(), sim.getDepartedPersonIDList())
        self.rows.add(lib.vehicle.getAllSubscriptionResults(), lib, on_lanes=True)
        self.rows.add(lib.person.getAllSubscriptionResults(), lib, on_lanes=False)
        self.rows.step_offsets.append(len(self.rows.obj))
        self.signals.record(lib)


def midpoints(rec: Recording) -> Recording:
    """``rec`` at twice its rate: S steps become 2S - 1.

    Between steps s and s + 1 come the objects present at both, halfway: box centre and speed
    averaged, heading turned half the shorter way round; lane, edge and signals of step s.
    """
    s = rec.num_steps
    if s < 2:
        return rec
    step = np.repeat(np.arange(s, dtype=np.int64), np.diff(rec.step_offsets))
    num_objects = int(rec.obj.max()) + 1 if len(rec.obj) else 1
    key = step * num_objects + rec.obj
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    # Each row's own object at the next step, if there.
    at = np.minimum(np.searchsorted(sorted_key, key + num_objects), len(key) - 1)
    has_next = sorted_key[at] == key + num_objects
    a, b = np.nonzero(has_next)[0], order[at[has_next]]
    out_step = np.concatenate([2 * step, 2 * step[a] + 1])
    rows = np.argsort(out_step, kind="stable")

    def both(values: np.ndarray, mid: np.ndarray) -> np.ndarray:
        return np.concatenate([values, mid.astype(values.dtype)])[rows]

    heading = rec.heading.astype(np.float64)
    return Recording(
        step_offsets=np.concatenate(
            [[0], np.cumsum(np.bincount(out_step, minlength=2 * s - 1))]
        ).astype(np.int64),
        obj=both(rec.obj, rec.obj[a]),
        x=both(rec.x, (rec.x[a] + rec.x[b]) / 2.0),
        y=both(rec.y, (rec.y[a] + rec.y[b]) / 2.0),
        heading=both(rec.heading, wrap_angle(heading[a] + wrap_angle(heading[b] - heading[a]) / 2)),
        speed=both(rec.speed, (rec.speed[a] + rec.speed[b]) / 2.0),
        lane=both(rec.lane, rec.lane[a]),
        edge=both(rec.edge, rec.edge[a]),
        kind=rec.kind,
        signals=np.repeat(rec.signals, 2, axis=0)[: 2 * s - 1],
    )


def truncate(rec: Recording, num_steps: int) -> Recording:
    """The first ``num_steps`` steps of ``rec`` (all of it if shorter)."""
    if num_steps >= rec.num_steps:
        return rec
    end = int(rec.step_offsets[num_steps])
    return Recording(
        step_offsets=rec.step_offsets[: num_steps + 1],
        obj=rec.obj[:end],
        x=rec.x[:end],
        y=rec.y[:end],
        heading=rec.heading[:end],
        speed=rec.speed[:end],
        lane=rec.lane[:end],
        edge=rec.edge[:end],
        kind=rec.kind,
        signals=rec.signals[:num_steps],
    )
