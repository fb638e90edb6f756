"""``golfer predict``: predictions of scenario files from checkpoints, their ensemble, or the baseline."""

from __future__ import annotations

import argparse
import time

from golfer.cli.options import add_device_argument

HELP = "predict trajectories with trained checkpoints (ensemble of several) or a baseline"
DESCRIPTION = """\
Predict the tracks_to_predict of every scenario in DATA and write a predictions file (.npz,
world frame, 10 Hz, K trajectories and scores per target; see docs/predictions.md).

This is golfer.Predictor on the command line (see the README): features are built on the fly
with each checkpoint's own feature config. With several
--checkpoint, all modes of all models are clustered per target by weighted k-means (weights =
mode probabilities) into --num-modes modes: the paper's ensemble. --baseline constant-velocity
writes the classic baseline in the same format instead (no checkpoint needed).

A corrupt record or an invalid scenario stops the command, naming file and record (with
--skip-corrupt, that record alone is skipped and named). A checkpoint whose outputs are not
finite is an error, never replaced by the baseline.

examples:
  golfer predict --checkpoint runs/a --data 'sim/validation/*.tfrecord' --out preds.npz
  golfer predict --checkpoint runs/a --checkpoint runs/b --data val.tfrecord --out ens.npz
  golfer predict --baseline constant-velocity --data val.tfrecord --out cv.npz
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--checkpoint",
        action="append",
        default=[],
        metavar="CKPT",
        help="checkpoint file or run directory (best.pt, else last.pt); repeat for an ensemble",
    )
    parser.add_argument("--data", required=True, metavar="GLOB", help="scenario TFRecord file(s)")
    parser.add_argument("--out", required=True, metavar="PREDICTIONS", help="output .npz")
    parser.add_argument(
        "--ensemble",
        choices=("kmeans",),
        default="kmeans",
        help="how several checkpoints are combined (default: kmeans, the paper's)",
    )
    parser.add_argument(
        "--num-modes", type=int, default=6, help="modes of the ensemble output (default 6)"
    )
    parser.add_argument(
        "--baseline",
        choices=("constant-velocity",),
        default=None,
        help="predict with a baseline instead of checkpoints",
    )
    parser.add_argument(
        "--speed-factor",
        type=float,
        action="append",
        default=None,
        metavar="F",
        help="constant-velocity: one mode per factor (repeatable; default one mode, factor 1)",
    )
    parser.add_argument("--batch-size", type=int, default=64, help="targets per forward pass")
    add_device_argument(parser, "the models run")
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (default: a bar on a terminal, else a line every 10 s)",
    )
    parser.add_argument(
        "--skip-corrupt",
        action="store_true",
        help="skip corrupt records and invalid scenarios (each named) instead of stopping",
    )
    parser.add_argument(
        "--no-fill-missing",
        action="store_true",
        help="fail instead of predicting targets the features skip with constant velocity",
    )


def run(args: argparse.Namespace) -> int:
    from golfer.errors import DataError

    t0 = time.perf_counter()
    if args.baseline and args.checkpoint:
        raise DataError("give either --checkpoint or --baseline, not both")
    if not args.baseline and not args.checkpoint:
        raise DataError("give --checkpoint CKPT (repeatable) or --baseline constant-velocity")
    if args.batch_size < 1:
        raise DataError("--batch-size must be >= 1")
    if args.speed_factor and not args.baseline:
        raise DataError("--speed-factor needs --baseline constant-velocity")
    from golfer.predict.predictor import Predictor

    if args.baseline:
        predictor = Predictor.constant_velocity(args.speed_factor or (1.0,))
    else:
        predictor = Predictor.from_runs(
            args.checkpoint,
            num_modes=args.num_modes,
            device=args.device,
            batch_size=args.batch_size,
            fill_missing=not args.no_fill_missing,
        )
    result = predictor.run(args.data, progress=not args.no_progress, skip_corrupt=args.skip_corrupt)
    what = predictor.describe()
    p = result.predictions
    p.save(args.out)
    n_scen = len(set(p.scenario_ids.tolist()))
    print(
        f"wrote {args.out}: {p.num_targets} targets of {n_scen} scenarios, {p.num_modes} modes "
        f"({what}) in {time.perf_counter() - t0:.1f} s"
    )
    if result.num_filled:
        print(
            f"  {result.num_filled} targets skipped by the features were filled with constant velocity"
        )
    if result.corrupt_records:
        print(f"  skipped {len(result.corrupt_records)} corrupt record(s) (--skip-corrupt):")
        for line in result.corrupt_records[:10]:
            print(f"    {line}")
    return 0
