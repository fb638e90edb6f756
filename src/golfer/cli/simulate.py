"""``golfer simulate``: WOMD-format scenarios simulated with Eclipse SUMO."""

from __future__ import annotations

import argparse

from golfer.constants import SPLITS
from golfer.sim.runner import (
    CARS_PER_WINDOW,
    SHARED_WINDOW_MIN_DIAGONAL_M,
    WINDOW_STRIDE_STEPS,
    WINDOWS_PER_NETWORK,
)

HELP = "simulate WOMD-format scenario TFRecords with Eclipse SUMO"
DESCRIPTION = """\
Simulate traffic with Eclipse SUMO and write it as WOMD Scenario TFRecords, readable by every
golfer command (and by WOMD's own tools) exactly like the real dataset.

Each network is drawn from the seed (most are a corridor: a three-lane-each-way arterial through
5-8 junctions with side streets, lights at some and stop signs on the side streets at the
others; the rest a grid, spider or random town with 1-3 lanes per direction, several speed
limits, the faster road the major one, traffic lights with arrows for left turns and U-turns, in
most towns one phase per road (protected turns), else opposite roads together, stop signs on the
minor roads of most other junctions, all-way stops; speed bumps on slow roads; sidewalks,
crossings, sometimes bike lanes or kerbside parking lanes; lanes and road lines cut into
WOMD-length pieces) and simulated once (SUMO steps of 0.2 s, the states halfway interpolated)
with cars, trucks, buses, cyclists and pedestrians on random trips of up to 700 m (walks: 300 m)
that a route joins, vehicles as often from and to a road as it has lane length, the trips of the
minute before the start already on their way; every vehicle kind is a mix of driver profiles
(speed factor, imperfection, headway, lane-change assertiveness, impatience; riders their own
top speed); some cars pull over at the kerb near the end of their trip; parked cars line the
parking lanes and stand in lots beside the roads (each row outlined in the map as a road edge),
people stand on the sidewalks.
9.1 s windows (91 steps at 10 Hz, current step 10) are cut from that run, starting every
--window-stride steps; from each window --cars-per-window scenarios, each around its own
self-driving car in another part of the network (no track appears in two of them), with 1-8
targets to predict (the most interesting first: lane changes, turns, stops), and seen as its
perception would see them: tracks start and end at the edge of sensor range (80 m), drop out for
a few steps now and then, and carry heavy-tailed measurement noise (vehicles at rest read
exactly still, standing people jitter as walking ones do; the self-driving car's own track is
exact); a step lists the traffic lights within 80 m (the 16 nearest at most, as WOMD), some of
those not passed close by read unknown (occluded), and a permissive left turn shows the flashing
yellow arrow (arrow caution). A scenario's map holds the features within 90 m of its
self-driving car's path, their lines cut 100 m beyond the box round that path, as WOMD's maps
end. --windows-per-network scenarios come from one network in all.

The defaults (10 scenarios per network, 2 cars per window, stride 91 = one window) keep windows
from overlapping, so no scenario repeats another's agents shifted in time, and a split of N
scenarios spans N/10 distinct networks: a validation split then measures generalisation to new
roads, not to new minutes of the same two networks. A shorter stride or more scenarios per
network simulate faster per scenario but give less diverse data.

Output: DIR/<split>.tfrecord-00000-of-000NN, one shard per network, each written atomically.
The same --seed, --split and --scenarios give identical files for any --workers.

Requires the sim extra: pip install 'golfer[sim]'

example:
  golfer simulate --out data/sim --scenarios 1000 --workers 2
  golfer simulate --out data/sim --scenarios 200 --split validation --seed 1
"""


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument(
        "--scenarios", required=True, type=_positive_int, metavar="N", help="scenarios to write"
    )
    parser.add_argument(
        "--split",
        default="training",
        choices=SPLITS,
        help="training/validation keep 91 steps, testing only the 11 history steps "
        "(default: %(default)s)",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    parser.add_argument(
        "--workers",
        type=_positive_int,
        default=1,
        metavar="W",
        help="parallel SUMO processes (default: %(default)s)",
    )
    parser.add_argument(
        "--windows-per-network",
        type=_positive_int,
        default=None,
        metavar="N",
        help=f"scenarios cut from one simulated network (default: {WINDOWS_PER_NETWORK})",
    )
    parser.add_argument(
        "--cars-per-window",
        type=_positive_int,
        default=None,
        metavar="N",
        help="scenarios cut from one window of steps, around self-driving cars that share no "
        f"track; networks spanning under {SHARED_WINDOW_MIN_DIAGONAL_M:.0f} m get 1 "
        f"(default: {CARS_PER_WINDOW})",
    )
    parser.add_argument(
        "--window-stride",
        type=_positive_int,
        default=None,
        metavar="STEPS",
        help="10 Hz steps between the starts of consecutive windows of one network; below 91 "
        f"the windows overlap (default: {WINDOW_STRIDE_STEPS}, non-overlapping)",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (default: a bar on a terminal, else a line every 10 s)",
    )


def run(args: argparse.Namespace) -> int:
    from golfer.sim import simulate

    summary = simulate(
        args.out,
        args.scenarios,
        split=args.split,
        seed=args.seed,
        workers=args.workers,
        progress=not args.no_progress,
        windows_per_network=args.windows_per_network,
        window_stride_steps=args.window_stride,
        cars_per_window=args.cars_per_window,
    )
    print(summary.format())
    for path in summary.paths:
        print(path)
    return 0
