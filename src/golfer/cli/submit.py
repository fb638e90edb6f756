"""``golfer submit``: a Waymo Open Motion challenge submission from a predictions file."""

from __future__ import annotations

import argparse

HELP = "write a challenge submission (.tar.gz of MotionChallengeSubmission protos)"
DESCRIPTION = """\
Turn a predictions file into a submission for the Waymo Open Dataset motion prediction
challenge: MotionChallengeSubmission protos (MOTION_PREDICTION; per object at most 6 trajectories
sorted by confidence, 16 points at 2 Hz = track steps 15, 20, ..., 90), sharded below protobuf's
message size limit and packed into one .tar.gz, ready to upload.

A validator runs first. With --data (the testing split), it refuses when a required (scenario,
track) is missing and drops predictions of other tracks; always, when a value is not finite or a
size is off. The archive is written atomically: never half a submission.

--num-model-parameters takes 279K, 279k, 1.2M or a plain integer (278913 -> 279K); left out,
the parameters of the --checkpoint(s) the predictions came from are counted.

example:
  golfer submit --predictions test_preds.npz --data 'womd/testing/*' --out submission.tar.gz \\
      --account-name me@example.com --method-name golfer --authors 'A. Author' \\
      --affiliation 'My Lab' --checkpoint runs/demo
"""


def _bool(text: str) -> bool:
    value = text.strip().lower()
    if value in ("1", "true", "yes", "y"):
        return True
    if value in ("0", "false", "no", "n"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--predictions", required=True, help="predictions .npz (golfer predict)")
    parser.add_argument("--out", required=True, help="output submission .tar.gz")
    parser.add_argument(
        "--data", metavar="GLOB", help="scenarios whose tracks_to_predict are required"
    )
    parser.add_argument("--account-name", required=True, help="e-mail registered at waymo.com/open")
    parser.add_argument(
        "--method-name", required=True, help="unique method name on the leaderboard"
    )
    parser.add_argument("--authors", action="append", default=[], help="an author (repeatable)")
    parser.add_argument("--affiliation", default="", help="affiliation")
    parser.add_argument("--description", default="", help="method description")
    parser.add_argument("--method-link", default="", help="link to a paper or code")
    for flag, what in (
        ("--uses-lidar-data", "lidar data"),
        ("--uses-camera-data", "camera data"),
        ("--uses-public-model-pretraining", "public pre-trained models"),
    ):
        parser.add_argument(
            flag,
            type=_bool,
            nargs="?",
            const=True,
            default=False,
            metavar="BOOL",
            help=f"the method uses {what} (default false)",
        )
    parser.add_argument(
        "--public-model-name", action="append", default=[], help="a public pre-trained model used"
    )
    parser.add_argument(
        "--num-model-parameters",
        default=None,
        metavar="COUNT",
        help="parameter count: 279K, 279k, 1.2M or a plain integer (rounded to K/M/B/T); "
        "default: counted from --checkpoint",
    )
    parser.add_argument(
        "--checkpoint",
        action="append",
        default=[],
        metavar="CKPT",
        help="checkpoint file or run directory the predictions came from (repeat for an "
        "ensemble: their parameters add up); gives --num-model-parameters",
    )
    parser.add_argument(
        "--max-scenarios-per-shard",
        type=int,
        default=None,
        help="cut shards at this many scenarios",
    )
    parser.add_argument(
        "--max-shard-mb",
        type=float,
        default=1024.0,
        help="cut shards at this size (default 1024 MB)",
    )


def _parameter_count(args: argparse.Namespace) -> str:
    """``--num-model-parameters`` in the challenge's form, else the checkpoints' count."""
    from golfer.challenge.submission import format_parameter_count, parse_parameter_count
    from golfer.errors import ConfigError

    if args.num_model_parameters is not None:
        return parse_parameter_count(args.num_model_parameters)
    if not args.checkpoint:
        raise ConfigError(
            "give --num-model-parameters COUNT (e.g. 279K) or --checkpoint CKPT to count them"
        )
    from golfer.experiment import load_checkpoint
    from golfer.model import count_parameters

    count = 0
    for path in args.checkpoint:
        model = load_checkpoint(path, device="cpu").model
        count += count_parameters(model, trainable_only=False)
    params = format_parameter_count(count)
    print(f"num_model_parameters: {params} ({count:,} in {len(args.checkpoint)} checkpoint(s))")
    return params


def run(args: argparse.Namespace) -> int:
    from golfer.challenge.submission import (
        PROTOBUF_MAX_MESSAGE_BYTES,
        RequiredTargets,
        SubmissionMetadata,
        write_submission,
    )
    from golfer.constants import MAX_TRAJECTORIES
    from golfer.errors import DataError
    from golfer.predictions import Predictions

    params = _parameter_count(args)
    metadata = SubmissionMetadata(
        account_name=args.account_name,
        unique_method_name=args.method_name,
        authors=tuple(args.authors),
        affiliation=args.affiliation,
        description=args.description,
        method_link=args.method_link,
        uses_lidar_data=args.uses_lidar_data,
        uses_camera_data=args.uses_camera_data,
        uses_public_model_pretraining=args.uses_public_model_pretraining,
        num_model_parameters=params,
        public_model_names=tuple(args.public_model_name),
    )
    if args.max_shard_mb <= 0:
        raise DataError("--max-shard-mb must be > 0")
    predictions = Predictions.load(args.predictions)
    required = None
    if args.data:
        from golfer.io import read_scenarios

        required = RequiredTargets.from_scenarios(read_scenarios(args.data))
    summary = write_submission(
        args.out,
        predictions,
        metadata,
        required=required,
        max_shard_bytes=min(int(args.max_shard_mb * 2**20), PROTOBUF_MAX_MESSAGE_BYTES),
        max_scenarios_per_shard=args.max_scenarios_per_shard,
    )
    print(
        f"wrote {summary.path}: {summary.num_scenarios} scenarios, {summary.num_objects} objects, "
        f"{summary.num_shards} shard(s), {summary.bytes_uncompressed / 2**20:.2f} MB uncompressed"
        + ("" if required is not None else " (not checked against data: no --data)")
    )
    if summary.dropped_targets:
        print(
            f"  dropped {summary.dropped_targets} predicted targets that are not tracks_to_predict"
        )
    if summary.truncated_modes:
        print(
            f"  kept the {MAX_TRAJECTORIES} highest-scored trajectories per object "
            f"({summary.truncated_modes} dropped)"
        )
    return 0
