"""``golfer simulate``: networks, simulations and windows, in parallel, into sharded TFRecords.

The unit of work is a *network job*: draw and build one network, simulate it once (on into a
spare window only when one is needed), cut up to ``windows_per_network`` scenarios from the
recording (``cars_per_window`` of them from each window of steps, around cars that share no
track) and write them as one shard.
Job ``j`` depends only on ``(seed, split, j)`` and the window options, so the bytes written do
not depend on the number of workers. A job whose simulation gives too few usable scenarios
draws another network (a new attempt), never a short shard.
"""

from __future__ import annotations

import hashlib
import logging
import multiprocessing
import os
import tempfile
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from golfer.config import check_split
from golfer.constants import NUM_STEPS, STEPS_PER_SECOND
from golfer.errors import DataError, GolferError
from golfer.sim import _sumo

if TYPE_CHECKING:
    from golfer.sim.engine import Recording, Simulation
    from golfer.sim.network import NetworkSpec, RoadMap
    from golfer.sim.parking import Lots, StaticObjects
    from golfer.sim.windows import WindowStats

log = logging.getLogger(__name__)

WINDOWS_PER_NETWORK = 10
"""Default scenarios cut from one network's recording: small, so that even a split of a few
hundred scenarios spans dozens of distinct networks."""
WINDOW_STRIDE_STEPS = NUM_STEPS
"""Default steps between the starts of consecutive windows of one recording: one window length
(9.1 s), so windows do not overlap and no agent appears in two scenarios of a shard at the same
time."""
CARS_PER_WINDOW = 2
"""Default scenarios cut from one window of steps, each around its own self-driving car and
sharing no track with the others (their cars drive in other parts of the network): one SUMO
run then serves twice the scenarios without any agent appearing in two of them at once."""
SHARED_WINDOW_MIN_DIAGONAL_M = 600.0
"""Networks whose map spans less (bounding-box diagonal) get one car per window: two scenes of
:data:`golfer.sim.windows.SCENE_RADIUS_M` that share no track rarely fit in them."""
WARMUP_S = 15.0
"""Simulated time before the first window: the trips departing at once at the start
(:data:`golfer.sim.traffic.PREFILL_S`, already spread along their roads) get under way and
queue at the lights."""
SPARE_WINDOWS = 1
"""Extra windows of steps a job may cut when some of its scenarios are unusable: SUMO runs on
into a spare window only then (most jobs never do), and what it records before does not depend
on whether it will."""
MAX_ATTEMPTS = 8
VEHICLES_PER_S_PER_KM = 0.25
"""Vehicle trips per second per km of lane (cars, trucks, buses, bicycles): with fewer parked
cars (:data:`golfer.sim.parking.OCCUPANCY_RANGE`) more of a scene's vehicles are under way."""
PEDESTRIANS_PER_S_PER_KM = 0.2
THROUGH_PER_S = 0.3
"""Vehicles a second driving a corridor's arterial end to end, each way, on top of the random
trips (whose 700 m reach none of its ends from the other): most of a real arterial's traffic
goes straight through, and straight-on traffic passes a junction's green without waiting for a
gap (docs/data.md)."""


class SimulationError(GolferError):
    """The simulation could not produce the requested scenarios."""


@dataclass
class SimulationSummary:
    """What a ``simulate`` run wrote.

    Attributes:
        paths: the shard files written, in order.
        num_scenarios: scenarios written over all shards.
        networks: networks simulated (including retried ones).
        retries: network attempts that were dropped for too few usable windows.
        tracks_by_type: tracks per WOMD object type name over all scenarios.
        targets_by_type: tracks_to_predict per object type name.
        targets: tracks_to_predict over all scenarios.
        targets_turning, targets_changing_lane, targets_stopping: targets whose future turns /
            changes lane / comes to a stop from over 3 m/s.
        junction_types: junctions (3+ roads) per SUMO type over the networks used.
        layouts: networks used per layout (grid, spider, rand).
        seconds: wall time of the run.
    """

    paths: list[Path] = field(default_factory=list)
    num_scenarios: int = 0
    networks: int = 0
    retries: int = 0
    tracks_by_type: Counter[str] = field(default_factory=Counter)
    targets_by_type: Counter[str] = field(default_factory=Counter)
    targets: int = 0
    targets_turning: int = 0
    targets_changing_lane: int = 0
    targets_stopping: int = 0
    junction_types: Counter[str] = field(default_factory=Counter)
    layouts: Counter[str] = field(default_factory=Counter)
    seconds: float = 0.0
    cpu_s: float = 0.0
    """CPU seconds the jobs used (their processes and the SUMO tools they ran)."""

    def add(self, result: _JobResult) -> None:
        self.num_scenarios += result.num_scenarios
        self.cpu_s += result.cpu_s
        self.networks += result.attempts
        self.retries += result.attempts - 1
        self.tracks_by_type.update(result.tracks_by_type)
        self.targets_by_type.update(result.targets_by_type)
        self.targets += result.targets
        self.targets_turning += result.targets_turning
        self.targets_changing_lane += result.targets_changing_lane
        self.targets_stopping += result.targets_stopping
        self.junction_types.update(result.junction_types)
        self.layouts[result.layout] += 1

    def format(self) -> str:
        """A short human-readable report."""
        share = lambda n: f"{100.0 * n / max(self.targets, 1):.0f}%"  # noqa: E731
        kinds = ", ".join(f"{k.lower()} {v}" for k, v in sorted(self.tracks_by_type.items()))
        target_kinds = ", ".join(
            f"{k.lower()} {v}" for k, v in sorted(self.targets_by_type.items())
        )
        junctions = ", ".join(f"{k} {v}" for k, v in sorted(self.junction_types.items()))
        layouts = ", ".join(f"{k} {v}" for k, v in sorted(self.layouts.items()))
        rate = self.num_scenarios / self.seconds if self.seconds > 0 else float("nan")
        return "\n".join(
            [
                f"scenarios: {self.num_scenarios} in {len(self.paths)} shard(s), "
                f"{self.seconds:.1f} s ({rate:.1f} scenarios/s)",
                f"networks: {self.networks} ({layouts}; {self.retries} retried)",
                f"junctions: {junctions}",
                f"agents: {kinds}",
                f"targets: {self.targets} ({target_kinds}); turning {share(self.targets_turning)}, "
                f"changing lane {share(self.targets_changing_lane)}, "
                f"stopping {share(self.targets_stopping)}",
            ]
        )


@dataclass(frozen=True)
class _Job:
    seed: int
    split: str
    index: int
    num_windows: int
    path: Path
    stride_steps: int = WINDOW_STRIDE_STEPS
    cars_per_window: int = CARS_PER_WINDOW


@dataclass
class _JobResult:
    path: Path
    num_scenarios: int
    attempts: int
    layout: str
    junction_types: Counter[str]
    tracks_by_type: Counter[str]
    targets_by_type: Counter[str]
    targets: int = 0
    targets_turning: int = 0
    targets_changing_lane: int = 0
    targets_stopping: int = 0
    cpu_s: float = 0.0

    def add_window(self, stats: WindowStats) -> None:
        """Count one written scenario."""
        self.num_scenarios += 1
        self.tracks_by_type.update(stats.tracks_by_type)
        self.targets_by_type.update(stats.targets_by_type)
        self.targets += stats.targets
        self.targets_turning += stats.targets_turning
        self.targets_changing_lane += stats.targets_changing_lane
        self.targets_stopping += stats.targets_stopping


def _derive(*parts: object) -> int:
    """A 63-bit seed from a tuple of parts (stable across processes and Python versions)."""
    digest = hashlib.blake2b(repr(parts).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little") >> 1


def scenario_id(seed: int, split: str, job: int, window: int) -> str:
    """The deterministic, unique id of window ``window`` of network job ``job``."""
    return hashlib.blake2b(
        f"golfer-sim:{seed}:{split}:{job}:{window}".encode(), digest_size=8
    ).hexdigest()


def _demand_rates(total_lane_m: float) -> tuple[float, float]:
    """(vehicle, pedestrian) trips per second for a network with this much lane length.

    Tuned with ``golfer stats`` against the real WOMD files (tracks per scenario by type, the
    moving vehicles' speed). Even so the junctions pass fewer vehicles than these random trips
    bring: queues grow through a recording (docs/data.md); a lighter demand flows but leaves
    too few moving vehicles in a scene. The clips keep tiny and large networks in range.
    """
    km = total_lane_m / 1000.0
    return float(np.clip(VEHICLES_PER_S_PER_KM * km, 0.7, 5.0)), float(
        np.clip(PEDESTRIANS_PER_S_PER_KM * km, 0.3, 4.0)
    )


def _lane_length_m(points: np.ndarray, offsets: np.ndarray, lanes: np.ndarray) -> float:
    """Summed length of the features ``lanes`` (F,) bool selects, from CSR ``points`` (N, 3)."""
    seg = np.linalg.norm(np.diff(points[:, :2], axis=0), axis=1)
    owner = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    # A step between two features' points is no segment of either.
    same = owner[1:] == owner[:-1]
    return float(seg[same & lanes[owner[1:]]].sum())


@dataclass(frozen=True, eq=False)
class _Simulated:
    """One network attempt of a job: the drawn network, its map and its running simulation."""

    net_seed: int
    spec: NetworkSpec
    road: RoadMap
    run: Simulation
    attempt: int
    cars_per_window: int
    windows: int
    """Windows of steps the job may cut (window starts ``0, stride, 2 stride, ...``), the
    :data:`SPARE_WINDOWS` included: SUMO runs into a spare window only when it is cut."""
    stride_steps: int

    def recording(self, windows: int) -> Recording:
        """The recording through the first ``windows`` windows of steps."""
        return self.run.record(_record_s(windows, self.stride_steps))


def _record_s(windows: int, stride_steps: int) -> float:
    """Seconds to record for ``windows`` windows of steps ``stride_steps`` apart."""
    return (NUM_STEPS + (windows - 1) * stride_steps) / STEPS_PER_SECOND


def _cars_per_window(job: _Job, road: RoadMap) -> int:
    """``job.cars_per_window``, or 1 on a network too small for scenes that share no track."""
    points = road.map.points_xyz.values[:, :2]
    if len(points) == 0:
        return 1
    diagonal = float(np.hypot(*(points.max(axis=0) - points.min(axis=0))))
    return job.cars_per_window if diagonal >= SHARED_WINDOW_MIN_DIAGONAL_M else 1


def network_seed(seed: int, split: str, job: int, attempt: int) -> int:
    """The seed of network ``attempt`` of network job ``job`` of a run (``bench/sim_flow.py``
    runs the networks a run draws first)."""
    return _derive("network", seed, split, job, attempt)


def demand_per_s(road: RoadMap) -> tuple[float, float]:
    """(vehicle, pedestrian) trips per second the simulator gives ``road``'s network."""
    from golfer.constants import MapFeatureKind

    m = road.map
    lanes = (m.kinds == MapFeatureKind.LANE) & ~m.interpolating
    return _demand_rates(_lane_length_m(m.points_xyz.values, m.points_xyz.offsets, lanes))


@contextmanager
def road_simulation(
    net: Path,
    road: RoadMap,
    net_seed: int,
    record_s: float,
    *,
    vehicle_scale: float = 1.0,
    pedestrian_scale: float = 1.0,
    through_routes: tuple[tuple[str, ...], ...] = (),
) -> Iterator[Simulation]:
    """Write the random demand of network ``net`` (read as ``road``) beside it for
    :data:`WARMUP_S` and ``record_s`` and start SUMO on it, past the warm-up. ``vehicle_scale``
    and ``pedestrian_scale`` scale the trips (1: the simulator's own demand;
    ``bench/sim_flow.py`` tries others); :data:`THROUGH_PER_S` vehicles a second drive each of
    ``through_routes`` (a corridor's, :func:`golfer.sim.network.arterial_routes`)."""
    from golfer.sim.engine import started
    from golfer.sim.traffic import write_demand

    vehicles_per_s, pedestrians_per_s = demand_per_s(road)
    routes = net.parent / "demand.rou.xml"
    write_demand(
        routes,
        seed=net_seed,
        duration_s=WARMUP_S + record_s,
        vehicle_reach=road.vehicle_reach,
        bike_reach=road.bike_reach,
        walk_reach=road.walk_reach,
        vehicles_per_s=vehicles_per_s * vehicle_scale,
        pedestrians_per_s=pedestrians_per_s * pedestrian_scale,
        kerb_lanes=road.kerb_lanes,
        vehicle_lane_m=road.vehicle_lane_m,
        through_routes=through_routes,
        through_per_s=THROUGH_PER_S * vehicle_scale,
    )
    with started(net, routes, road, seed=net_seed, warmup_s=WARMUP_S) as run:
        yield run


def _attempt(job: _Job, attempt: int) -> _JobResult | None:
    """Draw, build and simulate network ``attempt`` of ``job`` and write its shard (None: too
    few usable scenarios; raises if SUMO fails)."""
    from golfer.sim.network import arterial_routes, build_network, draw_spec, read_road_map

    net_seed = network_seed(job.seed, job.split, job.index, attempt)
    spec = draw_spec(net_seed)
    with tempfile.TemporaryDirectory(prefix="golfer-sim-") as tmp:
        net = build_network(spec, Path(tmp))
        road = read_road_map(net)
        cars = _cars_per_window(job, road)
        windows = -(-job.num_windows // cars) + SPARE_WINDOWS
        # The demand is written for every window, so the spare ones see the same traffic
        # whether or not they are run.
        record_s = _record_s(windows, job.stride_steps)
        routes = arterial_routes(spec)
        with road_simulation(net, road, net_seed, record_s, through_routes=routes) as run:
            sim = _Simulated(
                net_seed=net_seed,
                spec=spec,
                road=road,
                run=run,
                attempt=attempt,
                cars_per_window=cars,
                windows=windows,
                stride_steps=job.stride_steps,
            )
            return _write_shard(job, sim)


def _static_objects(road: RoadMap, net_seed: int) -> tuple[StaticObjects, Lots]:
    """Parked cars (kerbs and lots) and standing pedestrians of a network, drawn once, and its
    lots (whose outlines join the map)."""
    from golfer.sim.parking import StaticObjects, park_cars, park_lots, standing_pedestrians

    lots = park_lots(road.map, np.random.default_rng(_derive("lots", net_seed)))
    objects = StaticObjects.concat(
        [
            park_cars(road.parking_lanes, np.random.default_rng(_derive("parked", net_seed))),
            lots.cars,
            standing_pedestrians(
                road.sidewalks, np.random.default_rng(_derive("standing", net_seed))
            ),
        ]
    )
    return objects, lots


def _write_shard(job: _Job, sim: _Simulated) -> _JobResult | None:
    """Cut ``job.num_windows`` scenarios of ``sim`` into the job's shard, up to
    ``sim.cars_per_window`` from each window of steps (the next car of a window must share no
    track with the window's earlier ones; the first unusable one ends the window); None if too
    few were usable (the shard is then not written)."""
    from golfer.io import TFRecordWriter, scenario_to_bytes
    from golfer.sim.windows import cut_window

    result = _JobResult(
        path=job.path,
        num_scenarios=0,
        attempts=sim.attempt + 1,
        layout=sim.spec.layout,
        junction_types=Counter(sim.road.junction_types),
        tracks_by_type=Counter(),
        targets_by_type=Counter(),
    )
    rng = np.random.default_rng(_derive("windows", sim.net_seed))
    parked, lots = _static_objects(sim.road, sim.net_seed)
    road = replace(sim.road, map=lots.on_map(sim.road.map))
    # Windows are written as they are cut (a shard's scenarios never sit in memory together);
    # a short shard is aborted, so the file only ever appears complete.
    rec = sim.recording(sim.windows - SPARE_WINDOWS)
    with TFRecordWriter(job.path) as writer:
        for k in range(sim.windows):
            if result.num_scenarios == job.num_windows:
                break
            if rec.num_steps < k * job.stride_steps + NUM_STEPS:
                rec = sim.recording(k + 1)
            taken = np.zeros(0, dtype=np.int64)
            for _ in range(sim.cars_per_window):
                if result.num_scenarios == job.num_windows:
                    break
                cut = cut_window(
                    rec,
                    road,
                    k * job.stride_steps,
                    rng,
                    scenario_id=scenario_id(job.seed, job.split, job.index, result.num_scenarios),
                    history_only=job.split == "testing",
                    parked=parked,
                    taken=taken,
                )
                if cut is None:
                    break
                scenario, stats = cut
                taken = np.concatenate([taken, scenario.tracks.ids])
                scenario.metadata["network_seed"] = str(sim.net_seed)
                scenario.metadata["network_layout"] = sim.spec.layout
                writer.write(scenario_to_bytes(scenario))
                result.add_window(stats)
        if result.num_scenarios < job.num_windows:
            writer.abort()
            return None
    return result


def job_cpu_s() -> float:
    """CPU seconds of this process and the programs it ran (netgenerate, netconvert)."""
    try:
        import resource
    except ImportError:  # not on Windows: this process only
        return time.process_time()
    own, kids = (
        resource.getrusage(resource.RUSAGE_SELF),
        resource.getrusage(resource.RUSAGE_CHILDREN),
    )
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _run_job(job: _Job) -> _JobResult:
    """Simulate networks for ``job`` until one yields ``job.num_windows`` usable windows."""
    from golfer.sim.engine import SumoError
    from golfer.sim.network import NetworkBuildError

    cpu0 = job_cpu_s()

    last_error: Exception | None = None
    for attempt in range(MAX_ATTEMPTS):
        try:
            result = _attempt(job, attempt)
        except (NetworkBuildError, DataError, SumoError) as exc:
            log.debug("network %d of job %d failed: %s", attempt, job.index, exc)
            last_error = exc
            continue
        if result is not None:
            result.cpu_s = job_cpu_s() - cpu0
            return result
    raise SimulationError(
        f"network job {job.index} of seed {job.seed}: no usable simulation after "
        f"{MAX_ATTEMPTS} networks"
        + (f" (last error: {last_error})" if last_error is not None else "")
    )


def shard_paths(out_dir: Path, split: str, num_shards: int) -> list[Path]:
    """``DIR/<split>.tfrecord-00000-of-000NN`` paths of a run with ``num_shards`` shards."""
    return [out_dir / f"{split}.tfrecord-{i:05d}-of-{num_shards:05d}" for i in range(num_shards)]


def _plan(
    out_dir: Path,
    num_scenarios: int,
    split: str,
    seed: int,
    windows_per_network: int | None = None,
    window_stride_steps: int | None = None,
    cars_per_window: int | None = None,
) -> list[_Job]:
    if windows_per_network is None:
        windows_per_network = WINDOWS_PER_NETWORK
    stride = WINDOW_STRIDE_STEPS if window_stride_steps is None else window_stride_steps
    cars = CARS_PER_WINDOW if cars_per_window is None else cars_per_window
    num_jobs = -(-num_scenarios // windows_per_network)
    paths = shard_paths(out_dir, split, num_jobs)
    return [
        _Job(
            seed=seed,
            split=split,
            index=j,
            num_windows=min(windows_per_network, num_scenarios - j * windows_per_network),
            path=paths[j],
            stride_steps=stride,
            cars_per_window=cars,
        )
        for j in range(num_jobs)
    ]


def _positive(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise DataError(f"{name} must be a positive integer, got {value!r}")


def _check_args(
    out_dir: Path,
    num_scenarios: int,
    split: str,
    workers: int,
    options: tuple[int | None, int | None, int | None],
) -> None:
    """Raise a DataError for bad arguments; ``options``: windows per network, window stride,
    cars per window (None: the default)."""
    _positive("number of scenarios", num_scenarios)
    names = ("windows per network", "window stride (steps)", "cars per window")
    for name, value in zip(names, options):
        if value is not None:
            _positive(name, value)
    check_split(split)
    if workers < 1:
        raise DataError(f"workers must be at least 1, got {workers}")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DataError(f"{out_dir}: cannot create output directory ({exc.strerror})") from exc
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise DataError(f"{out_dir}: output directory is not writable")


PROCESS_PER_JOB = True
"""Run every network job in a process of its own. SUMO keeps state from one simulation to the
next in a process (libsumo), so a job's bytes would depend on the jobs run before it there,
hence on the worker count. Tests that patch the simulator in-process turn it off."""
_PRELOAD = ("golfer.sim.engine", "golfer.sim.network", "golfer.sim.windows", "golfer.io", "libsumo")
"""Imported once by the fork server; a job's process is forked from it, ready to run."""


def job_context() -> multiprocessing.context.BaseContext:
    """Fork from a clean server where the platform has one (cheap), else spawn. Never fork the
    caller: it may hold threads (torch) or a simulation."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(list(_PRELOAD))
        return ctx
    return multiprocessing.get_context("spawn")


def run_jobs(jobs: list[_Job], workers: int) -> Iterator[_JobResult]:
    """Results of ``jobs`` as they finish, each job in a fresh process (:data:`PROCESS_PER_JOB`;
    otherwise in this process, one after another)."""
    if not PROCESS_PER_JOB:
        for job in jobs:
            yield _run_job(job)
        return
    # Processes, not threads: libsumo holds one simulation per process.
    with job_context().Pool(min(workers, len(jobs)), maxtasksperchild=1) as pool:
        yield from pool.imap_unordered(_run_job, jobs)


def _warn_of_other_runs(out: Path, split: str, jobs: list[_Job]) -> None:
    """Warn of shards in ``out`` that this run does not plan (another run's)."""
    planned = {job.path for job in jobs}
    stale = sorted(p for p in out.glob(f"{split}.tfrecord-*-of-*") if p not in planned)
    if stale:
        # Not deleted (they may be wanted), but a glob over DIR would mix the two runs.
        log.warning(
            "%s holds %d %s shard(s) of another run (e.g. %s); globs over it mix both runs",
            out,
            len(stale),
            split,
            stale[0].name,
        )


def _run_into(
    summary: SimulationSummary,
    jobs: list[_Job],
    workers: int,
    out: Path,
    split: str,
    *,
    total: int,
    progress: bool,
) -> None:
    """Run ``jobs`` into ``summary`` with a progress bar over ``total`` scenarios."""
    from golfer.progress import Progress

    bar: Progress[None] = Progress(
        total=total,
        initial=summary.num_scenarios,
        unit="scenario",
        desc="simulate",
        enabled=progress,
    )
    try:
        for result in run_jobs(jobs, workers):
            summary.add(result)
            bar.update(result.num_scenarios)
    except BaseException:
        # Shards are written atomically; drop what interrupted writers left behind.
        for tmp in out.glob(f".{split}.tfrecord-*.tmp"):
            tmp.unlink(missing_ok=True)
        raise
    finally:
        bar.close()


def simulate(
    out_dir: str | Path,
    num_scenarios: int,
    *,
    split: str = "training",
    seed: int = 0,
    workers: int = 1,
    progress: bool = True,
    windows_per_network: int | None = None,
    window_stride_steps: int | None = None,
    cars_per_window: int | None = None,
    keep_existing: bool = False,
) -> SimulationSummary:
    """Simulate ``num_scenarios`` WOMD-format scenarios with SUMO into sharded TFRecords.

    Args:
        out_dir: output folder (created if missing); shards are ``<split>.tfrecord-*-of-*``.
        num_scenarios: scenarios to write (> 0).
        split: ``training``/``validation`` (91 steps) or ``testing`` (11 history steps).
        seed: same seed, split and count give identical files, whatever ``workers`` is.
        workers: processes running SUMO in parallel, each network job in a fresh one
            (:data:`PROCESS_PER_JOB`), forked from a server process on Linux and macOS and
            spawned elsewhere (where a script calling this needs the usual
            ``if __name__ == "__main__":`` guard).
        progress: show progress on stderr (:mod:`golfer.progress`).
        windows_per_network: scenarios cut from one network's simulation (None:
            :data:`WINDOWS_PER_NETWORK`); fewer windows mean more distinct networks per split.
        window_stride_steps: steps between consecutive window starts (None:
            :data:`WINDOW_STRIDE_STEPS`, non-overlapping); below 91 consecutive scenarios share
            agents shifted in time.
        cars_per_window: scenarios of one window of steps, around cars that share no track
            (None: :data:`CARS_PER_WINDOW`; see :data:`SHARED_WINDOW_MIN_DIAGONAL_M`).
        keep_existing: shards already in ``out_dir`` under their planned names are kept and
            not simulated again (shards are written atomically, so one that exists is whole);
            the caller vouches that they come from the same arguments. Their scenarios are
            counted in ``num_scenarios`` but not in the per-type statistics.

    Returns:
        the :class:`SimulationSummary` with the shard paths.

    Raises:
        MissingDependencyError: SUMO is not installed.
        DataError: bad arguments or an unwritable ``out_dir``.
        SimulationError: no usable network could be drawn.
    """
    out = Path(out_dir)
    options = (windows_per_network, window_stride_steps, cars_per_window)
    _check_args(out, num_scenarios, split, workers, options)
    _sumo.require_sumo()
    start = time.perf_counter()
    jobs = _plan(out, num_scenarios, split, seed, *options)
    _warn_of_other_runs(out, split, jobs)
    summary = SimulationSummary(paths=[job.path for job in jobs])
    if keep_existing:
        kept = [job for job in jobs if job.path.is_file()]
        summary.num_scenarios = sum(job.num_windows for job in kept)
        jobs = [job for job in jobs if not job.path.is_file()]
    _run_into(summary, jobs, workers, out, split, total=num_scenarios, progress=progress)
    summary.seconds = time.perf_counter() - start
    return summary
