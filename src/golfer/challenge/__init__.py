"""The Waymo Open Motion challenge: submission writer, reader and validator."""

from golfer.challenge.submission import (
    RequiredTargets,
    SubmissionMetadata,
    SubmissionSummary,
    build_submission,
    format_parameter_count,
    prepare_predictions,
    read_submission,
    submission_to_arrays,
    validate_submission,
    write_submission,
)

__all__ = [
    "RequiredTargets",
    "SubmissionMetadata",
    "SubmissionSummary",
    "build_submission",
    "format_parameter_count",
    "prepare_predictions",
    "read_submission",
    "submission_to_arrays",
    "validate_submission",
    "write_submission",
]
