"""golfer.metrics.motion_metrics against the official op's golden outputs, and bad input."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from golfer_testing.reference_metrics import reference_motion_metrics

from golfer.metrics import CHALLENGE_CONFIG, METRIC_NAMES, motion_metrics
from golfer.metrics.measurements import measure_groups, validate_op_inputs

GOLDEN_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "womd" / "metrics_golden"
CASES = [f"p{i:02d}" for i in range(1, 27)]
OP_ARGS = (
    "prediction_trajectory",
    "prediction_score",
    "ground_truth_trajectory",
    "ground_truth_is_valid",
    "prediction_ground_truth_indices",
    "prediction_ground_truth_indices_mask",
    "object_type",
)
# README tolerances (float64 code).
TOLERANCE = {
    "min_ade": 1e-5,
    "min_fde": 1e-5,
    "miss_rate": 1e-6,
    "overlap_rate": 1e-6,
    "mean_average_precision": 1e-5,
    "soft_mean_average_precision": 1e-5,
}


def load_case(golden_dir: Path, prefix: str) -> dict[str, np.ndarray]:
    (path,) = sorted(golden_dir.glob(f"{prefix}_*.npz"))
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def assert_matches_golden(result: Any, case: dict[str, np.ndarray], ade_tol: float = 1e-5) -> None:
    assert tuple(result.breakdown_names) == tuple(case["breakdown_names"].tolist())
    for name in METRIC_NAMES:
        expected, got = case[name], getattr(result, name)
        assert got.dtype == np.float32
        np.testing.assert_array_equal(got == -1.0, expected == -1.0, err_msg=name)
        tol = ade_tol if name in ("min_ade", "min_fde") else TOLERANCE[name]
        np.testing.assert_allclose(got, expected, rtol=0, atol=tol, err_msg=name)


@pytest.mark.parametrize("prefix", CASES)
def test_golden_case(metrics_golden_dir: Path, prefix: str) -> None:
    case = load_case(metrics_golden_dir, prefix)
    result = motion_metrics(*(case[k] for k in OP_ARGS), config=CHALLENGE_CONFIG)
    assert_matches_golden(result, case)


@pytest.mark.parametrize("prefix", CASES)
def test_golden_diagnostics(metrics_golden_dir: Path, prefix: str) -> None:
    """Per-group type, bucket and match decisions equal the fixture's diagnostic arrays."""
    case = load_case(metrics_golden_dir, prefix)
    m = measure_groups(
        validate_op_inputs(*(case[k] for k in OP_ARGS), CHALLENGE_CONFIG), CHALLENGE_CONFIG
    )
    np.testing.assert_array_equal(m.object_type, case["ref_group_object_type"])
    np.testing.assert_array_equal(m.bucket, case["ref_group_map_bucket"])
    ref = case["ref_matches"]  # (G, 3, K): 1 match, 0 miss, -1 GT invalid, -2 not evaluated
    kc = m.scores.shape[1]
    ours = np.where(m.measured[:, None, :], m.is_match.astype(np.int8), -1).transpose(0, 2, 1)
    np.testing.assert_array_equal(ours, ref[:, :, :kc])
    assert (ref[:, :, kc:] == -2).all()


def test_golden_index_lists_every_case(metrics_golden_dir: Path) -> None:
    index = json.loads((metrics_golden_dir / "index.json").read_text())
    assert [c["name"][:3] for c in index["cases"]] == CASES


@pytest.mark.parametrize("prefix", ["p10", "p15", "p16", "p23", "p24", "p25"])
def test_reference_implementation_matches_golden(metrics_golden_dir: Path, prefix: str) -> None:
    """The per-group reference (bench baseline, cross-check oracle) is itself right."""
    case = load_case(metrics_golden_dir, prefix)
    assert_matches_golden(reference_motion_metrics(*(case[k] for k in OP_ARGS)), case)


# --- bad input -----------------------------------------------------------------------------------
@pytest.fixture
def good(build: SimpleNamespace) -> dict[str, Any]:
    gt, valid = build.straight_agents(3)
    return build.op_inputs(gt, valid, build.gt_predictions(gt), np.full((3, 6), 1 / 6))


def _with(args: dict[str, Any], **changes: Any) -> dict[str, Any]:
    out = dict(args)
    out.update(changes)
    return out


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda a: {"prediction_trajectory": a["prediction_trajectory"][..., :15, :]},
            "prediction_trajectory: expected shape",
        ),
        (
            lambda a: {"prediction_trajectory": a["prediction_trajectory"][0]},
            "prediction_trajectory: expected shape",
        ),
        (
            lambda a: {"prediction_trajectory": a["prediction_trajectory"].astype(np.int32)},
            "prediction_trajectory: expected a floating dtype",
        ),
        (
            lambda a: {"prediction_score": a["prediction_score"][..., :5]},
            "prediction_score: expected shape",
        ),
        (
            lambda a: {"ground_truth_trajectory": a["ground_truth_trajectory"][:, :, :90]},
            "ground_truth_trajectory: expected shape",
        ),
        (
            lambda a: {"ground_truth_is_valid": a["ground_truth_is_valid"].astype(np.int8)},
            "ground_truth_is_valid: expected dtype bool",
        ),
        (
            lambda a: {"ground_truth_is_valid": a["ground_truth_is_valid"][:, :2]},
            "ground_truth_is_valid: expected shape",
        ),
        (
            lambda a: {
                "prediction_ground_truth_indices": a["prediction_ground_truth_indices"].astype(
                    np.float32
                )
            },
            "prediction_ground_truth_indices: expected an integer dtype",
        ),
        (
            lambda a: {
                "prediction_ground_truth_indices_mask": a["prediction_ground_truth_indices_mask"][
                    :, :, :0
                ]
            },
            "prediction_ground_truth_indices_mask: expected shape",
        ),
        (lambda a: {"object_type": a["object_type"][:, :2]}, "object_type: expected shape"),
        (lambda a: {"object_type": a["object_type"] + 7}, "object_type: expected Track.ObjectType"),
        (
            lambda a: {"prediction_ground_truth_indices": a["prediction_ground_truth_indices"] + 5},
            r"prediction_ground_truth_indices: masked-in indices must lie in \[0, 3\)",
        ),
        (
            lambda a: {"prediction_ground_truth_indices": a["prediction_ground_truth_indices"] - 1},
            "prediction_ground_truth_indices: masked-in",
        ),
        (lambda a: {"prediction_trajectory": a["prediction_trajectory"][:, :0]}, "empty batch"),
        (lambda a: {"prediction_trajectory": a["prediction_trajectory"][:0]}, "empty batch"),
        (lambda a: {"prediction_trajectory": a["prediction_trajectory"][:, :, :0]}, "empty batch"),
        (
            lambda a: {"ground_truth_trajectory": a["ground_truth_trajectory"][:, :0]},
            "no ground-truth agents",
        ),
        (lambda a: {"prediction_score": "high"}, "prediction_score: expected"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(
    good: dict[str, Any], change: Any, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        motion_metrics(**_with(good, **change(good)))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_predictions_are_rejected(good: dict[str, Any], bad: float) -> None:
    pred = good["prediction_trajectory"].copy()
    pred[0, 1, 2, 0, 7, 1] = bad
    with pytest.raises(ValueError, match="prediction_trajectory: expected finite"):
        motion_metrics(**_with(good, prediction_trajectory=pred))
    score = good["prediction_score"].copy()
    score[0, 0, 0] = bad
    with pytest.raises(ValueError, match="prediction_score: expected finite"):
        motion_metrics(**_with(good, prediction_score=score))


def test_index_of_all_invalid_agent_is_rejected(good: dict[str, Any]) -> None:
    valid = good["ground_truth_is_valid"].copy()
    valid[0, 2] = False
    with pytest.raises(ValueError, match=r"invalid at every step \(batch row 0, agent 2\)"):
        motion_metrics(**_with(good, ground_truth_is_valid=valid))


def test_agent_twice_in_a_group_is_rejected(build: SimpleNamespace) -> None:
    gt, valid = build.straight_agents(2)
    args = build.op_inputs(gt, valid, build.gt_predictions(gt)[:1], np.ones((1, 6)))
    args["prediction_trajectory"] = np.repeat(args["prediction_trajectory"], 2, axis=3)
    args["prediction_ground_truth_indices"] = np.zeros((1, 1, 2), np.int64)
    args["prediction_ground_truth_indices_mask"] = np.ones((1, 1, 2), bool)
    with pytest.raises(ValueError, match="occurs twice"):
        motion_metrics(**args)


def test_more_modes_than_max_predictions_are_accepted(build: SimpleNamespace) -> None:
    """K > 6 is legal (the op uses the first 6 by index); p26 covers the values."""
    gt, valid = build.straight_agents(1)
    pred = build.gt_predictions(gt, k=9)
    result = motion_metrics(**build.op_inputs(gt, valid, pred, np.ones((1, 9))))
    assert result.miss_rate[0] == 0.0


def test_float64_and_torch_like_inputs_are_accepted(good: dict[str, Any]) -> None:
    wide = {k: (v.astype(np.float64) if v.dtype == np.float32 else v) for k, v in good.items()}
    a, b = motion_metrics(**good), motion_metrics(**wide)
    for name in METRIC_NAMES:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
