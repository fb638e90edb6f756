"""Random traffic demand: cars, trucks, buses, cyclists and pedestrians on random trips.

Like SUMO's ``randomTrips.py``, each trip joins two random edges, here ones a short route joins
(:attr:`golfer.sim.network.RoadMap.vehicle_reach`, ``walk_reach``), vehicle trips as often from
and to an edge as it has lane length (``randomTrips.py --length --lanes``: a wide through road
carries more traffic than a side street, and a bump's few metres of road next to none). SUMO
routes each trip at insertion (``<trip>`` for vehicles, ``<person><walk>`` for pedestrians), so a
vehicle approaching a junction may turn any way its destination asks for: the future at a
junction is genuinely uncertain.

Drivers differ: every kind is a SUMO ``vTypeDistribution`` of :data:`DRIVER_PROFILES` variants
drawn per network (speed factor, driver imperfection ``sigma``, headway ``tau``, acceleration,
gap, lane-change assertiveness, impatience), and each vehicle also draws its own speed factor.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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
    AgentKind("car", "passenger", ObjectType.VEHICLE, 4.6, 1.85, 1.5, 0.85),
    AgentKind("truck", "truck", ObjectType.VEHICLE, 7.5, 2.45, 3.2, 0.07, 'maxSpeed="25"'),
    AgentKind("bus", "bus", ObjectType.VEHICLE, 12.0, 2.55, 3.2, 0.05, 'maxSpeed="20"'),
    AgentKind("bike", "bicycle", ObjectType.CYCLIST, 1.75, 0.65, 1.7, 0.03),
)
"""With 6% of the trips on bicycles the scenes held twice the real files' cyclists."""
BIKE_TOP_SPEED_MPS = (3.0, 6.0)
"""Range of the riders' top speeds (one per driver profile); all riding at 6 m/s, the simulated
cyclists' moving median was 5.25 m/s, the real files' 2.25 m/s (p90 5.25)."""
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
PREFILL_S = 60.0
"""Trips drawn for the minute before the simulation starts depart at its start, at random
places along their first edges: the network starts near its steady density instead of empty."""
TYPE_SEPARATOR = "@"
"""A variant's vType id is ``<kind><TYPE_SEPARATOR><n>`` (the kind name is what SUMO reports)."""


def kind_of_type(type_id: str) -> int:
    """Index into :data:`ALL_KINDS` of a SUMO vType id (a kind name or one of its variants)."""
    return KIND_INDEX.get(type_id.split(TYPE_SEPARATOR)[0], 0)


def _driver_profile(kind: AgentKind, rng: np.random.Generator) -> str:
    """SUMO vType attributes of one driver profile of ``kind`` (Krauss car following). Driver
    imperfection ``sigma`` stays at most SUMO's default 0.5 and headways at most 1.2 s: the
    simulated vehicles that move are slower than the real files' ones (docs/data.md), and
    dawdling drivers and long gaps lower what a junction lets through."""
    mean_speed = rng.uniform(1.0, 1.3) if kind.vclass != "bicycle" else rng.uniform(0.7, 1.2)
    # A rider's own top speed: the road's limit times the speed factor mostly lies past it.
    top = f'maxSpeed="{rng.uniform(*BIKE_TOP_SPEED_MPS):.2f}" ' if kind.vclass == "bicycle" else ""
    return (
        top + f'speedFactor="normc({mean_speed:.3f},0.08,0.5,1.6)" '
        f'sigma="{rng.uniform(0.1, 0.5):.2f}" tau="{rng.uniform(0.6, 1.2):.2f}" '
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
    vehicle_reach: Mapping[str, tuple[str, ...]]
    bike_reach: Mapping[str, tuple[str, ...]]
    walk_reach: Mapping[str, tuple[str, ...]]
    vehicles_per_s: float
    pedestrians_per_s: float
    kerb_of: Mapping[str, tuple[str, float]]
    """Normal edge id -> (SUMO id, length) of its kerb lane."""
    vehicle_lane_m: Mapping[str, float] | None = None
    """Normal edge id -> the weight of vehicle trips from and to it (None: every edge alike)."""
    through_routes: tuple[tuple[str, ...], ...] = ()
    through_per_s: float = 0.0


def _origins(reach: Mapping[str, tuple[str, ...]]) -> list[str]:
    """The edges of ``reach`` that some trip can end away from, sorted."""
    return [edge for edge, ends in sorted(reach.items()) if ends]


def _kerb_stop(kind: AgentKind, demand: _Demand, last_edge: str, rng: np.random.Generator) -> str:
    """The ``<stop>`` element of a trip that pulls over on the kerb lane of its ``last_edge``,
    or ``""``. A stop off the route would make SUMO join it through edges no route joins; the
    car would then stand at the end of a lane until it teleports, a queue behind it."""
    if kind.name not in ("car", "truck") or rng.random() >= KERB_STOP_SHARE:
        return ""
    if last_edge not in demand.kerb_of:
        return ""
    lane, length = demand.kerb_of[last_edge]
    if length <= 2 * KERB_STOP_MARGIN_M:
        return ""
    end = rng.uniform(KERB_STOP_MARGIN_M, length - KERB_STOP_MARGIN_M)
    return (
        f'<stop lane={quoteattr(lane)} endPos="{end:.1f}" '
        f'duration="{rng.uniform(*KERB_STOP_S):.0f}"/>'
    )


def _departures(rate_per_s: float, duration_s: float, rng: np.random.Generator) -> np.ndarray:
    """Sorted departure times of a Poisson stream over ``duration_s``, with the trips of the
    :data:`PREFILL_S` before it departing at 0 (they would be on their way by then)."""
    n = int(rng.poisson(rate_per_s * (duration_s + PREFILL_S)))
    return np.sort(np.maximum(rng.uniform(-PREFILL_S, duration_s, size=n), 0.0))


def _pick(
    edges: Sequence[str], weight: Mapping[str, float] | None, rng: np.random.Generator
) -> str:
    """One of ``edges``, each as likely as its ``weight`` (None, or all zero: alike)."""
    if weight is not None:
        cumulative = np.cumsum([weight.get(edge, 0.0) for edge in edges])
        if cumulative[-1] > 0.0:
            at = np.searchsorted(cumulative, rng.random() * cumulative[-1], side="right")
            return edges[min(int(at), len(edges) - 1)]
    return edges[int(rng.integers(len(edges)))]


def _trip(
    reach: Mapping[str, tuple[str, ...]],
    starts: list[str],
    rng: np.random.Generator,
    weight: Mapping[str, float] | None = None,
) -> tuple[str, str]:
    """A random (first edge, last edge) of ``reach``, from one of ``starts``, either end as
    likely as its ``weight``."""
    start = _pick(starts, weight, rng)
    return start, _pick(reach[start], weight, rng)


def _vehicle_trips(demand: _Demand, rng: np.random.Generator) -> list[tuple[float, str]]:
    """(departure, ``<trip>`` line) of every vehicle trip, in departure order."""
    rows: list[tuple[float, str]] = []
    departs = _departures(demand.vehicles_per_s, demand.duration_s, rng)
    shares = np.array([k.share for k in KINDS])
    kinds = rng.choice(len(KINDS), size=len(departs), p=shares / shares.sum())
    by_class = {
        False: (demand.vehicle_reach, _origins(demand.vehicle_reach), demand.vehicle_lane_m),
        True: (demand.bike_reach, _origins(demand.bike_reach), None),
    }
    for i, (kind_i, depart) in enumerate(zip(kinds, departs)):
        kind = KINDS[int(kind_i)]
        reach, starts, weight = by_class[kind.vclass == "bicycle"]
        if not starts:
            continue
        start, end = _trip(reach, starts, rng, weight)
        stop = _kerb_stop(kind, demand, end, rng)
        rows.append(
            (
                float(depart),
                f'    <trip id="v{i}" type="{kind.name}" depart="{depart:.1f}" '
                f"from={quoteattr(start)} to={quoteattr(end)} "
                'departLane="best" departSpeed="max" departPos="random"'
                + (f">{stop}</trip>" if stop else "/>"),
            )
        )
    return rows


def _through_trips(demand: _Demand, rng: np.random.Generator) -> list[tuple[float, str]]:
    """(departure, ``<trip>`` line) of the through traffic: ``through_per_s`` cars, trucks and
    buses on each of ``through_routes``, from its first edge to its last; those of the
    :data:`PREFILL_S` before the start depart at 0 from a random place along the route."""
    rows: list[tuple[float, str]] = []
    motor = [k for k in KINDS if k.vclass != "bicycle"]
    shares = np.array([k.share for k in motor])
    for r, route in enumerate(demand.through_routes):
        departs = rng.uniform(
            -PREFILL_S,
            demand.duration_s,
            size=int(rng.poisson(demand.through_per_s * (demand.duration_s + PREFILL_S))),
        )
        kinds = rng.choice(len(motor), size=len(departs), p=shares / shares.sum())
        firsts = rng.integers(len(route) - 1, size=len(departs))
        for i, (drawn, kind_i, first) in enumerate(zip(departs, kinds, firsts, strict=True)):
            start = route[int(first)] if drawn < 0.0 else route[0]
            depart = max(float(drawn), 0.0)
            rows.append(
                (
                    depart,
                    f'    <trip id="a{r}.{i}" type="{motor[int(kind_i)].name}" '
                    f'depart="{depart:.1f}" from={quoteattr(start)} to={quoteattr(route[-1])} '
                    'departLane="best" departSpeed="max" departPos="random"/>',
                )
            )
    return rows


def _pedestrian_walks(demand: _Demand, rng: np.random.Generator) -> list[tuple[float, str]]:
    """(departure, ``<person>`` element) of every pedestrian, in departure order."""
    starts = _origins(demand.walk_reach)
    if not starts:
        return []
    rows: list[tuple[float, str]] = []
    for i, depart in enumerate(_departures(demand.pedestrians_per_s, demand.duration_s, rng)):
        start, end = _trip(demand.walk_reach, starts, rng)
        rows.append(
            (
                float(depart),
                f'    <person id="p{i}" type="ped" depart="{depart:.1f}" departPos="random">'
                f"<walk from={quoteattr(start)} to={quoteattr(end)}/>"
                "</person>",
            )
        )
    return rows


def write_demand(
    path: Path,
    *,
    seed: int,
    duration_s: float,
    vehicle_reach: Mapping[str, tuple[str, ...]],
    bike_reach: Mapping[str, tuple[str, ...]],
    walk_reach: Mapping[str, tuple[str, ...]],
    vehicles_per_s: float,
    pedestrians_per_s: float,
    kerb_lanes: tuple[tuple[str, float], ...] = (),
    vehicle_lane_m: Mapping[str, float] | None = None,
    through_routes: tuple[tuple[str, ...], ...] = (),
    through_per_s: float = 0.0,
) -> int:
    """Write a SUMO route file of random trips departing over ``duration_s``; returns the count.

    A vehicle trip starts on an edge of ``vehicle_reach`` (bicycles: ``bike_reach``) and ends
    on one of the edges reachable from it (:attr:`golfer.sim.network.RoadMap.vehicle_reach`):
    SUMO would insert an unroutable trip anyway and leave it standing at the end of its first
    edge, a queue behind it, until it teleports. Walks join edges of ``walk_reach``. Trips of
    the :data:`PREFILL_S` before the start depart at 0.

    A share :data:`KERB_STOP_SHARE` of the car and truck trips make a short stop on the kerb
    lane of their last edge (``kerb_lanes``: SUMO lane id, length), blocking it meanwhile.
    ``vehicle_lane_m`` weighs the first and last edges of the vehicle trips (None: alike).
    ``through_per_s`` more vehicles a second drive each of ``through_routes`` (edge ids in
    driving order, e.g. :func:`golfer.sim.network.arterial_routes`) end to end, longer than
    any random trip.
    """
    demand = _Demand(
        duration_s=duration_s,
        vehicle_reach=vehicle_reach,
        bike_reach=bike_reach,
        walk_reach=walk_reach,
        vehicles_per_s=vehicles_per_s,
        pedestrians_per_s=pedestrians_per_s,
        kerb_of={lane.rsplit("_", 1)[0]: (lane, length) for lane, length in kerb_lanes},
        vehicle_lane_m=vehicle_lane_m,
        through_routes=through_routes,
        through_per_s=through_per_s,
    )
    rng = np.random.default_rng([seed, 0x7A1])
    rows = _vehicle_trips(demand, rng) + _pedestrian_walks(demand, rng)
    # A stream of its own: the random trips stay those of a network without through traffic.
    rows += _through_trips(demand, np.random.default_rng([seed, 0x7A3]))
    rows.sort(key=lambda r: r[0])
    types = vehicle_types(np.random.default_rng([seed, 0xD7]))
    text = "\n".join(["<routes>", *types, *(r[1] for r in rows), "</routes>", ""])
    path.write_text(text)
    return len(rows)
