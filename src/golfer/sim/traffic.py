"""Random traffic demand: cars, trucks, buses, cyclists and pedestrians on random trips.

Like SUMO's ``randomTrips.py``, each trip joins two random edges; SUMO routes it at insertion
(``<trip>`` for vehicles, ``<person><walk>`` for pedestrians), so a vehicle approaching a junction
may turn any way its destination asks for: the future at a junction is genuinely uncertain.

Drivers differ: every kind is a SUMO ``vTypeDistribution`` of :data:`DRIVER_PROFILES` variants
drawn per network (speed factor, driver imperfection ``sigma``, headway ``tau``, acceleration,
gap, lane-change assertiveness, impatience), and each vehicle also draws its own speed factor.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from golfer.constants import ObjectType


@dataclass(frozen=True)
class AgentKind:
    """A SUMO vehicle type and its WOMD object type and box size (metres)."""

    name: str
    vclass: str
    object_type: ObjectType
    length_m: float
    width_m: float
    height_m: float
    share: float
    """Share of vehicle trips (pedestrians have their own rate)."""
    extra: str = ""


KINDS = (
    AgentKind("car", "passenger", ObjectType.VEHICLE, 4.6, 1.85, 1.5, 0.82),
    AgentKind("truck", "truck", ObjectType.VEHICLE, 7.5, 2.45, 3.2, 0.07, 'maxSpeed="25"'),
    AgentKind("bus", "bus", ObjectType.VEHICLE, 12.0, 2.55, 3.2, 0.05, 'maxSpeed="20"'),
    AgentKind("bike", "bicycle", ObjectType.CYCLIST, 1.75, 0.65, 1.7, 0.06, 'maxSpeed="6"'),
)
PEDESTRIAN = AgentKind("ped", "pedestrian", ObjectType.PEDESTRIAN, 0.6, 0.6, 1.75, 0.0)
ALL_KINDS = (*KINDS, PEDESTRIAN)
KIND_INDEX = {kind.name: i for i, kind in enumerate(ALL_KINDS)}
DRIVER_PROFILES = 5
"""vType variants per vehicle kind, each with its own driving parameters."""
KERB_STOP_SHARE = 0.12
"""Share of car and truck trips that pull over for a short stop (delivery, drop-off)."""
KERB_STOP_S = (8.0, 40.0)
KERB_STOP_MARGIN_M = 15.0
"""Stops keep this far from either end of their lane (junctions)."""
TYPE_SEPARATOR = "@"
"""A variant's vType id is ``<kind><TYPE_SEPARATOR><n>`` (the kind name is what SUMO reports)."""


def kind_of_type(type_id: str) -> int:
    """Index into :data:`ALL_KINDS` of a SUMO vType id (a kind name or one of its variants)."""
    return KIND_INDEX.get(type_id.split(TYPE_SEPARATOR)[0], 0)


def _driver_profile(kind: AgentKind, rng: np.random.Generator) -> str:
    """SUMO vType attributes of one driver profile of ``kind`` (Krauss car following)."""
    mean_speed = rng.uniform(0.85, 1.15) if kind.vclass != "bicycle" else rng.uniform(0.7, 1.2)
    return (
        f'speedFactor="normc({mean_speed:.3f},0.08,0.5,1.6)" '
        f'sigma="{rng.uniform(0.2, 0.9):.2f}" tau="{rng.uniform(0.6, 1.6):.2f}" '
        f'accel="{rng.uniform(0.7, 1.3) * (2.6 if kind.vclass == "passenger" else 1.3):.2f}" '
        f'decel="{rng.uniform(3.5, 5.0):.2f}" minGap="{rng.uniform(1.5, 3.0):.2f}" '
        f'lcAssertive="{rng.uniform(0.7, 2.5):.2f}" lcSpeedGain="{rng.uniform(2.0, 8.0):.2f}" '
        f'lcKeepRight="{rng.uniform(0.5, 3.0):.2f}" '
        f'lcCooperative="{rng.uniform(0.3, 1.0):.2f}" impatience="{rng.uniform(0.0, 0.8):.2f}"'
    )


def vehicle_types(rng: np.random.Generator) -> list[str]:
    """``<vTypeDistribution>`` elements of every vehicle kind and the pedestrian ``<vType>``."""
    lines = []
    for k in KINDS:
        size = f'length="{k.length_m}" width="{k.width_m}" height="{k.height_m}"'
        lines.append(f'    <vTypeDistribution id="{k.name}">')
        for i in range(DRIVER_PROFILES):
            lines.append(
                f'        <vType id="{k.name}{TYPE_SEPARATOR}{i}" vClass="{k.vclass}" {size} '
                f'{_driver_profile(k, rng)} {k.extra} probability="{rng.uniform(0.5, 1.5):.2f}"/>'
            )
        lines.append("    </vTypeDistribution>")
    p = PEDESTRIAN
    lines.append(
        f'    <vType id="{p.name}" vClass="{p.vclass}" length="{p.length_m}" width="{p.width_m}" '
        f'height="{p.height_m}" speedFactor="normc(1.0,0.15,0.5,1.5)"/>'
    )
    return lines


@dataclass(frozen=True)
class _Demand:
    """Where and how many trips start: the arguments of :func:`write_demand`."""

    duration_s: float
    vehicle_edges: tuple[str, ...]
    bike_edges: tuple[str, ...]
    walk_edges: tuple[str, ...]
    vehicles_per_s: float
    pedestrians_per_s: float
    kerb_lanes: tuple[tuple[str, float], ...]


def _kerb_stop(kind: AgentKind, demand: _Demand, rng: np.random.Generator) -> str:
    """The ``<stop>`` element of a trip that pulls over on a kerb lane, or ``""``."""
    if kind.name not in ("car", "truck") or not demand.kerb_lanes:
        return ""
    if rng.random() >= KERB_STOP_SHARE:
        return ""
    lane, length = demand.kerb_lanes[int(rng.integers(len(demand.kerb_lanes)))]
    if length <= 2 * KERB_STOP_MARGIN_M:
        return ""
    end = rng.uniform(KERB_STOP_MARGIN_M, length - KERB_STOP_MARGIN_M)
    return (
        f'<stop lane={quoteattr(lane)} endPos="{end:.1f}" '
        f'duration="{rng.uniform(*KERB_STOP_S):.0f}"/>'
    )


def _vehicle_trips(demand: _Demand, rng: np.random.Generator) -> list[tuple[float, str]]:
    """(departure, ``<trip>`` line) of every vehicle trip, in departure order."""
    rows: list[tuple[float, str]] = []
    n_veh = int(rng.poisson(demand.vehicles_per_s * demand.duration_s))
    shares = np.array([k.share for k in KINDS])
    kinds = rng.choice(len(KINDS), size=n_veh, p=shares / shares.sum())
    departs = np.sort(rng.uniform(0.0, demand.duration_s, size=n_veh))
    for i, (kind_i, depart) in enumerate(zip(kinds, departs)):
        kind = KINDS[int(kind_i)]
        edges = demand.bike_edges if kind.vclass == "bicycle" else demand.vehicle_edges
        if len(edges) < 2:
            continue
        a, b = rng.choice(len(edges), size=2, replace=False)
        stop = _kerb_stop(kind, demand, rng)
        rows.append(
            (
                float(depart),
                f'    <trip id="v{i}" type="{kind.name}" depart="{depart:.1f}" '
                f"from={quoteattr(edges[a])} to={quoteattr(edges[b])} "
                'departLane="best" departSpeed="max" departPos="random"'
                + (f">{stop}</trip>" if stop else "/>"),
            )
        )
    return rows


def _pedestrian_walks(demand: _Demand, rng: np.random.Generator) -> list[tuple[float, str]]:
    """(departure, ``<person>`` element) of every pedestrian, in departure order."""
    edges = demand.walk_edges
    if len(edges) < 2:
        return []
    rows: list[tuple[float, str]] = []
    n_ped = int(rng.poisson(demand.pedestrians_per_s * demand.duration_s))
    departs = np.sort(rng.uniform(0.0, demand.duration_s, size=n_ped))
    for i, depart in enumerate(departs):
        a, b = rng.choice(len(edges), size=2, replace=False)
        rows.append(
            (
                float(depart),
                f'    <person id="p{i}" type="ped" depart="{depart:.1f}" departPos="random">'
                f"<walk from={quoteattr(edges[a])} to={quoteattr(edges[b])}/>"
                "</person>",
            )
        )
    return rows


def write_demand(
    path: Path,
    *,
    seed: int,
    duration_s: float,
    vehicle_edges: tuple[str, ...],
    bike_edges: tuple[str, ...],
    walk_edges: tuple[str, ...],
    vehicles_per_s: float,
    pedestrians_per_s: float,
    kerb_lanes: tuple[tuple[str, float], ...] = (),
) -> int:
    """Write a SUMO route file of random trips departing over ``duration_s``; returns the count.

    A share :data:`KERB_STOP_SHARE` of the car and truck trips make a short stop on one of
    ``kerb_lanes`` (SUMO lane id, length) on the way, blocking that lane meanwhile.
    """
    demand = _Demand(
        duration_s=duration_s,
        vehicle_edges=vehicle_edges,
        bike_edges=bike_edges,
        walk_edges=walk_edges,
        vehicles_per_s=vehicles_per_s,
        pedestrians_per_s=pedestrians_per_s,
        kerb_lanes=kerb_lanes,
    )
    rng = np.random.default_rng([seed, 0x7A1])
    rows = _vehicle_trips(demand, rng) + _pedestrian_walks(demand, rng)
    rows.sort(key=lambda r: r[0])
    types = vehicle_types(np.random.default_rng([seed, 0xD7]))
    text = "\n".join(["<routes>", *types, *(r[1] for r in rows), "</routes>", ""])
    path.write_text(text)
    return len(rows)
