"""Read speed of WOMD Scenario files: read + convert to golfer's Scenario, against a bare parse.

For every round, each file is streamed from disk with ``golfer.io.read_scenarios`` (framing,
both checksums, parse, conversion to numpy arrays); the baseline parses the same record bytes,
already in memory, with the protobuf ``Scenario`` message only, which is the floor of any
protobuf-based reader. One process, so the rates are per core: the headline rates use CPU time
(``time.process_time``), which a loaded, shared machine distorts far less than wall time (a long
task is preempted more often than a short one); wall-clock rates are reported next to them.
Also reports the write speed (``scenario_to_bytes``), which simulators and converters pay, and the
speed of the obvious accessor-based conversion (every state and point read through protobuf
attributes), which golfer's bulk decoding of the wire bytes replaces.

    python bench/read_speed.py [--data GLOB] [--rounds N] [--quick]

The last line of output is one JSON object with the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from operator import attrgetter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DATA = [
    str(REPO.parent / "shared" / "womd" / "motion_data_one_scenario.tfrecord"),
    str(REPO.parent / "shared" / "womd" / "womd_scenario_input.tfrecord"),
]
TARGET_PER_S = 100.0
POLYGON_FIELDS = ("crosswalk", "speed_bump", "driveway")


def _timed(fn: Callable[[], object]) -> tuple[float, float]:
    """(wall seconds, CPU seconds) of one call of ``fn``."""
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w0, time.process_time() - c0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--data", nargs="+", default=DEFAULT_DATA, help="Scenario TFRecord files or globs"
    )
    parser.add_argument("--rounds", type=int, default=40)
    parser.add_argument("--quick", action="store_true", help="few rounds (well under a minute)")
    args = parser.parse_args()
    rounds = 8 if args.quick else args.rounds

    from golfer.io import expand_paths, iter_records, read_scenarios, scenario_to_bytes
    from golfer.io.protos import scenario_pb2

    paths = expand_paths(args.data)
    records = [r for p in paths for r in iter_records(p)]
    scenarios = list(read_scenarios(paths))  # also warms caches and imports

    def read_convert() -> int:
        return sum(1 for _ in read_scenarios(paths))

    def bare_parse() -> int:
        for data in records:
            scenario_pb2.Scenario.FromString(data)
        return len(records)

    state_fields = attrgetter(
        "center_x", "center_y", "center_z", "length", "width", "height", "heading",
        "velocity_x", "velocity_y", "valid",
    )  # fmt: skip
    point_fields = attrgetter("x", "y", "z")

    def accessor_convert() -> int:
        # The obvious conversion: protobuf parse, then every state and map point read through
        # its message accessors (tracks and map points only, so a lower bound of its cost).
        for data in records:
            msg = scenario_pb2.Scenario.FromString(data)
            np.array([state_fields(s) for tr in msg.tracks for s in tr.states], np.float64)
            points = []
            for feature in msg.map_features:
                kind = feature.WhichOneof("feature_data")
                sub = getattr(feature, kind)
                if kind == "stop_sign":
                    points.append(point_fields(sub.position))
                else:
                    polyline = sub.polygon if kind in POLYGON_FIELDS else sub.polyline
                    points.extend(map(point_fields, polyline))
            np.array(points, np.float64)
        return len(records)

    def write() -> int:
        for s in scenarios:
            scenario_to_bytes(s)
        return len(scenarios)

    # Interleave so that both see the same machine load.
    rc_wall, rc_cpu, bp_wall, bp_cpu, w_wall, w_cpu, ac_cpu = (float("inf"),) * 7
    n = len(records)
    for _ in range(rounds):
        w, c = _timed(read_convert)
        rc_wall, rc_cpu = min(rc_wall, w), min(rc_cpu, c)
        w, c = _timed(bare_parse)
        bp_wall, bp_cpu = min(bp_wall, w), min(bp_cpu, c)
        w, c = _timed(write)
        w_wall, w_cpu = min(w_wall, w), min(w_cpu, c)
        _, c = _timed(accessor_convert)
        ac_cpu = min(ac_cpu, c)

    result = {
        "files": [str(p) for p in paths],
        "scenarios": n,
        "rounds": rounds,
        "mean_tracks": sum(s.tracks.num_tracks for s in scenarios) / n,
        "mean_map_points": sum(s.map.points_xyz.values.shape[0] for s in scenarios) / n,
        "mean_record_bytes": sum(map(len, records)) / n,
        "read_convert_scenarios_per_cpu_s": n / rc_cpu,
        "bare_parse_scenarios_per_cpu_s": n / bp_cpu,
        "ratio_read_convert_to_bare_parse": bp_cpu / rc_cpu,
        "write_scenarios_per_cpu_s": n / w_cpu,
        "accessor_convert_scenarios_per_cpu_s": n / ac_cpu,
        "speedup_over_accessor_convert": ac_cpu / rc_cpu,
        "read_convert_scenarios_per_wall_s": n / rc_wall,
        "bare_parse_scenarios_per_wall_s": n / bp_wall,
        "ratio_read_convert_to_bare_parse_wall": bp_wall / rc_wall,
        "write_scenarios_per_wall_s": n / w_wall,
        "load_average_1min": os.getloadavg()[0],
        "cpu_count": os.cpu_count(),
        "target_scenarios_per_s_per_core": TARGET_PER_S,
        "meets_target": n / rc_cpu >= TARGET_PER_S,
    }
    print(
        f"per CPU second: read+convert {n / rc_cpu:.0f}/s, bare parse {n / bp_cpu:.0f}/s "
        f"(ratio {bp_cpu / rc_cpu:.3f}), accessor-based conversion {n / ac_cpu:.0f}/s, "
        f"write {n / w_cpu:.0f}/s",
        file=sys.stderr,
        flush=True,
    )
    print(json.dumps(result))


if __name__ == "__main__":
    main()
