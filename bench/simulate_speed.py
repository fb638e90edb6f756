"""Speed of ``golfer simulate``: scenarios per second against a naive baseline, same run.

Baseline: one fresh network and SUMO run per scenario (warm-up plus one 9.1 s window), which is
what a straightforward generator does. golfer: one network and one long run per
``golfer simulate``'s default scenarios per network (10: 5 non-overlapping windows of steps,
2 cars in each).
Both use the same workers. Target: 1,000 scenarios in under 2 minutes on 2 cores.

    python bench/simulate_speed.py            # 1,000 scenarios, 20 baseline scenarios
    python bench/simulate_speed.py --quick    # 100 scenarios, 6 baseline scenarios
    python bench/simulate_speed.py --keep DIR # keep the 1,000 scenarios (bench/sim_vs_womd.py)
    python bench/simulate_speed.py --scenarios 100 --baseline-scenarios 4   # a shorter run
    python bench/simulate_speed.py --windows-per-network 50 --window-stride 20 \
        --out bench/results/simulate_speed_overlapping.json     # overlapping windows: faster

The last line printed is one JSON object with the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

from golfer.atomic import atomic_write_text
from golfer.sim import runner, simulate

# The provenance helper lives beside the tests, not in src/.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from golfer_testing.stamp import stamp

RESULTS = Path(__file__).resolve().parents[1] / "bench" / "results" / "simulate_speed.json"


def _own_cpu_s() -> float:
    """CPU seconds (user + system) of this process alone: the jobs run in processes of their
    own (not its children once they end) and report theirs (``cpu_s``)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    return own.ru_utime + own.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer scenarios (< 1 minute)")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(RESULTS), help="result JSON (default: %(default)s)")
    parser.add_argument(
        "--keep", metavar="DIR", help="write golfer's scenarios to DIR and keep them (for stats)"
    )
    parser.add_argument("--scenarios", type=int, default=1000, help="golfer's scenarios")
    parser.add_argument(
        "--baseline-scenarios", type=int, default=20, help="the baseline's scenarios"
    )
    parser.add_argument(
        "--windows-per-network", type=int, help="golfer's option (default: simulate's default)"
    )
    parser.add_argument("--window-stride", type=int, help="golfer's option (steps)")
    parser.add_argument("--cars-per-window", type=int, help="golfer's option")
    args = parser.parse_args()
    n = 100 if args.quick else args.scenarios
    n_base = 6 if args.quick else args.baseline_scenarios
    with tempfile.TemporaryDirectory(prefix="golfer-bench-sim-") as tmp:
        out = Path(tmp)
        start, cpu0 = time.perf_counter(), _own_cpu_s()
        jobs = runner._plan(
            out / "base",
            n_base,
            "training",
            args.seed,
            windows_per_network=1,
            cars_per_window=1,
        )
        (out / "base").mkdir()
        results = list(runner.run_jobs(jobs, args.workers))
        done = sum(r.num_scenarios for r in results)
        base_s = time.perf_counter() - start
        cpu1 = _own_cpu_s()
        base_cpu = cpu1 - cpu0 + sum(r.cpu_s for r in results)
        data = Path(args.keep) if args.keep else out / "golfer"
        summary = simulate(
            data,
            n,
            seed=args.seed,
            workers=args.workers,
            progress=False,
            windows_per_network=args.windows_per_network,
            window_stride_steps=args.window_stride,
            cars_per_window=args.cars_per_window,
        )
        cpu2 = _own_cpu_s()
        sim_cpu = cpu2 - cpu1 + summary.cpu_s
        size = sum(p.stat().st_size for p in summary.paths)
    rate = summary.num_scenarios / summary.seconds
    base_rate = done / base_s
    print(summary.format())
    figures = {
        "bench": "simulate_speed",
        **stamp("bench/simulate_speed.py"),
        "workers": args.workers,
        "cpu_count": os.cpu_count(),
        "scenarios": summary.num_scenarios,
        "seconds": round(summary.seconds, 2),
        "scenarios_per_s": round(rate, 2),
        "projected_s_per_1000": round(1000.0 / rate, 1),
        "target_s_per_1000": 120.0,
        "cpu_s": round(sim_cpu, 1),
        "cpu_s_per_1000": round(sim_cpu * 1000.0 / summary.num_scenarios, 1),
        "idle_machine_s_per_1000": round(
            sim_cpu * 1000.0 / summary.num_scenarios / args.workers, 1
        ),
        "load_average_1min_at_end": round(os.getloadavg()[0], 2),
        "windows_per_network": args.windows_per_network or runner.WINDOWS_PER_NETWORK,
        "window_stride_steps": args.window_stride or runner.WINDOW_STRIDE_STEPS,
        "cars_per_window": args.cars_per_window or runner.CARS_PER_WINDOW,
        "baseline": "fresh network + SUMO run per scenario",
        "baseline_scenarios": done,
        "baseline_seconds": round(base_s, 2),
        "baseline_scenarios_per_s": round(base_rate, 2),
        "baseline_cpu_s_per_scenario": round(base_cpu / done, 2),
        "speedup": round(rate / base_rate, 1),
        "mb_per_scenario": round(size / summary.num_scenarios / 1e6, 3),
        "share_targets_turning": round(summary.targets_turning / max(summary.targets, 1), 3),
        "share_targets_changing_lane": round(
            summary.targets_changing_lane / max(summary.targets, 1), 3
        ),
        "share_targets_stopping": round(summary.targets_stopping / max(summary.targets, 1), 3),
    }
    if not args.quick:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out, json.dumps(figures, indent=1) + "\n")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
