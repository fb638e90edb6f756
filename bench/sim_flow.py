"""How SUMO's traffic flows in the simulator's networks, at its own demand and at lighter ones.

The simulated vehicles stand too often and the moving ones are slow (docs/data.md). This
measures SUMO's own state, before any scene is cut or any perception applied: the same networks
(those ``golfer simulate`` draws first for the seed) run once per demand scale, the first scale
being the simulator's own (``golfer.sim.runner.VEHICLES_PER_S_PER_KM``) and the others the
baseline it is read against. Per scale, over the vehicles (cars, trucks, buses) of the recording:

- vehicles on the roads at the last recorded step over the first (above 1: the network fills up);
- trips that ended (arrived, or teleported off a jam) during the recording per trip begun during
  it (under 1: the same);
- the share of the vehicle states under 0.5 m/s, the median speed of the others;
- the share of those moving states that crawl behind a leader (under 6 m/s, another vehicle less
  than 10 m ahead and less than 1.8 m to either side of the heading line): a queue moving up.

Each network runs in a process of its own, as ``golfer simulate`` runs its jobs (libsumo keeps
state from one simulation to the next in a process), ``--workers`` at once.

    python bench/sim_flow.py                 # 6 networks, 120 s each, demand x1, x0.5, x0.3
    python bench/sim_flow.py --quick         # 2 networks, 40 s, demand x1, x0.3
    python bench/sim_flow.py --networks 3 --scales 1,0.6 --record-s 60
    python bench/sim_flow.py --pedestrian-scale 0.1 --out OUT.json  # a tenth of the pedestrians

The last line printed is one JSON object with the figures.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from golfer.atomic import atomic_write_text
from golfer.constants import ObjectType
from golfer.sim import runner
from golfer.sim.engine import Recording
from golfer.sim.network import arterial_routes, build_network, draw_spec, read_road_map
from golfer.sim.traffic import ALL_KINDS

# The provenance helper lives beside the tests, not in src/.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from golfer_testing.stamp import stamp

RESULTS = Path(__file__).resolve().parents[1] / "bench" / "results" / "sim_flow.json"
STILL_MPS = 0.5
"""Under this speed a state counts as standing (the first bin of ``golfer stats``' speeds)."""
CRAWL_MAX_MPS = 6.0
LEADER_GAP_M = 10.0
LANE_HALF_WIDTH_M = 1.8
SAMPLE_STRIDE_STEPS = 5
"""Steps between the states the leader search looks at (pairs cost O(vehicles^2) a step)."""
_VEHICLE_KINDS = np.array([k.object_type == ObjectType.VEHICLE for k in ALL_KINDS])


@dataclass(frozen=True)
class Flow:
    """SUMO's vehicles in one recording (see the module docstring for each figure)."""

    vehicles_first: int
    vehicles_last: int
    trips_begun: int
    trips_ended: int
    still_share: float
    moving_median_mps: float
    crawl_share: float


def _crawling(rec: Recording, rows: np.ndarray) -> tuple[int, int]:
    """(crawling, moving) counts among the vehicle ``rows`` (R,) bool of every sampled step."""
    crawl = moving = 0
    for s in range(0, rec.num_steps, SAMPLE_STRIDE_STEPS):
        sel = np.flatnonzero(rows[rec.step_offsets[s] : rec.step_offsets[s + 1]])
        sel += rec.step_offsets[s]
        x, y, speed = rec.x[sel], rec.y[sel], rec.speed[sel]
        heading = rec.heading[sel].astype(np.float64)
        dx, dy = x[None, :] - x[:, None], y[None, :] - y[:, None]
        ahead = dx * np.cos(heading)[:, None] + dy * np.sin(heading)[:, None]
        side = -dx * np.sin(heading)[:, None] + dy * np.cos(heading)[:, None]
        led = ((ahead > 0.5) & (ahead < LEADER_GAP_M) & (np.abs(side) < LANE_HALF_WIDTH_M)).any(1)
        move = speed >= STILL_MPS
        crawl += int((move & (speed < CRAWL_MAX_MPS) & led).sum())
        moving += int(move.sum())
    return crawl, moving


def measure(rec: Recording) -> Flow:
    """The :class:`Flow` of the vehicles of ``rec``."""
    rows = _VEHICLE_KINDS[rec.kind[rec.obj]]
    step = np.repeat(np.arange(rec.num_steps), np.diff(rec.step_offsets))
    objs = np.unique(rec.obj[rows])
    first = np.full(len(rec.kind), rec.num_steps)
    last = np.full(len(rec.kind), -1)
    np.minimum.at(first, rec.obj[rows], step[rows])
    np.maximum.at(last, rec.obj[rows], step[rows])
    speed = rec.speed[rows]
    moving = speed[speed >= STILL_MPS]
    crawl, moving_sampled = _crawling(rec, rows)
    return Flow(
        vehicles_first=int((rows & (step == 0)).sum()),
        vehicles_last=int((rows & (step == rec.num_steps - 1)).sum()),
        trips_begun=int((first[objs] > 0).sum()),
        trips_ended=int((last[objs] < rec.num_steps - 1).sum()),
        still_share=float((speed < STILL_MPS).mean()) if len(speed) else 0.0,
        moving_median_mps=float(np.median(moving)) if len(moving) else 0.0,
        crawl_share=crawl / moving_sampled if moving_sampled else 0.0,
    )


def run_network(
    net_seed: int, scale: float, record_s: float, pedestrian_scale: float = 1.0
) -> Flow:
    """Build network ``net_seed`` as ``golfer simulate`` does, run it at ``scale`` times the
    simulator's vehicle demand and ``pedestrian_scale`` times its pedestrians, and measure the
    recording."""
    with tempfile.TemporaryDirectory(prefix="golfer-bench-flow-") as tmp:
        spec = draw_spec(net_seed)
        net = build_network(spec, Path(tmp))
        with runner.road_simulation(
            net,
            read_road_map(net),
            net_seed,
            record_s,
            vehicle_scale=scale,
            pedestrian_scale=pedestrian_scale,
            through_routes=arterial_routes(spec),
        ) as run:
            rec = run.record(record_s)
    return measure(rec)


def summary(flows: list[Flow]) -> dict[str, float]:
    """Figures over networks: sums of the counts, means of the shares and medians."""
    out: dict[str, float] = {}
    for name in ("vehicles_first", "vehicles_last", "trips_begun", "trips_ended"):
        out[name] = float(sum(getattr(f, name) for f in flows))
    out["fill_ratio"] = out["vehicles_last"] / max(out["vehicles_first"], 1.0)
    out["trips_ended_per_begun"] = out["trips_ended"] / max(out["trips_begun"], 1.0)
    for name in ("still_share", "moving_median_mps", "crawl_share"):
        out[name] = float(np.mean([getattr(f, name) for f in flows]))
    return {k: round(v, 3) for k, v in out.items()}


def _parse() -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="2 networks, 40 s, x1 and x0.3")
    parser.add_argument("--networks", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0, help="golfer simulate's --seed")
    parser.add_argument("--record-s", type=float, default=120.0, help="seconds recorded")
    parser.add_argument(
        "--scales", default="1,0.5,0.3", help="vehicle demand scales; the first is measured"
    )
    parser.add_argument(
        "--pedestrian-scale",
        type=float,
        default=1.0,
        help="pedestrian demand scale, the same at every vehicle scale (default: %(default)s)",
    )
    parser.add_argument(
        "--workers", type=int, default=2, help="networks run at once (default: %(default)s)"
    )
    parser.add_argument("--out", default=str(RESULTS), help="result JSON (default: %(default)s)")
    args = parser.parse_args()
    if args.workers < 1 or args.networks < 1:
        parser.error("--workers and --networks must be at least 1")
    return args


def main() -> None:
    args = _parse()
    networks, record_s = (2, 40.0) if args.quick else (args.networks, args.record_s)
    scales = [1.0, 0.3] if args.quick else [float(s) for s in args.scales.split(",")]
    seeds = [runner.network_seed(args.seed, "training", i, 0) for i in range(networks)]
    start = time.perf_counter()
    by_scale: dict[str, dict[str, float]] = {}
    per_network: dict[str, list[dict[str, float]]] = {}
    for scale in scales:
        tasks = [(net_seed, scale, record_s, args.pedestrian_scale) for net_seed in seeds]
        flows = []
        # Each network in a process of its own, as `golfer simulate` runs its jobs: libsumo
        # keeps state from one simulation to the next in a process.
        with runner.job_context().Pool(args.workers, maxtasksperchild=1) as pool:
            for i, flow in enumerate(pool.starmap(run_network, tasks, chunksize=1)):
                print(f"[sim_flow] demand x{scale:g}, network {i + 1}/{networks}: {flow}")
                flows.append(flow)
        by_scale[f"x{scale:g}"] = summary(flows)
        per_network[f"x{scale:g}"] = [asdict(f) for f in flows]
    result = {
        "bench": "sim_flow",
        **stamp("bench/sim_flow.py"),
        "networks": networks,
        "record_s": record_s,
        "vehicles_per_s_per_km": runner.VEHICLES_PER_S_PER_KM,
        "pedestrian_scale": args.pedestrian_scale,
        "by_scale": by_scale,
        "per_network": per_network,
        "seconds": round(time.perf_counter() - start, 1),
    }
    if not args.quick:
        atomic_write_text(Path(args.out), json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: v for k, v in result.items() if k != "per_network"}))


if __name__ == "__main__":
    main()
