"""Hand-computed small cases, one per rule of docs/womd-motion-metrics.md (sections 4-10)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from golfer.metrics import MotionMetricsAccumulator, motion_metrics

VEH, PED, CYC, OTHER = 1, 2, 3, 4
S5, S9, S15 = 0, 1, 2  # breakdown columns of the vehicle entries


def single(build: SimpleNamespace, offset_xy: np.ndarray, **agent_kwargs: float):
    """One vehicle group, one mode, predicted at GT + offset (16, 2) or (2,)."""
    gt, valid = build.straight_agents(1, **agent_kwargs)
    pred = build.gt_predictions(gt, k=1) + np.asarray(offset_xy, np.float64)
    return gt, valid, pred


# --- §6 speed scale, frame and thresholds --------------------------------------------------------
@pytest.mark.parametrize(
    ("speed", "lateral", "missed"),
    [
        (0.5, 0.49, False),  # scale 0.5: threshold 0.5 m
        (0.5, 0.51, True),
        (6.2, 0.74, False),  # scale 0.5 + 0.5 * 4.8 / 9.6 = 0.75
        (6.2, 0.76, True),
        (20.0, 0.99, False),  # scale 1
        (20.0, 1.01, True),
    ],
)
def test_speed_scale(build: SimpleNamespace, speed: float, lateral: float, missed: bool) -> None:
    gt, valid, pred = single(build, [0.0, lateral], speed=speed)
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert r.miss_rate[S5] == float(missed)


def test_threshold_is_inclusive(build: SimpleNamespace) -> None:
    gt, valid, pred = single(build, [2.0, 1.0], speed=20.0)  # lon 2.0, lat 1.0 exactly
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert r.miss_rate[S5] == 0.0


def test_errors_are_rotated_into_the_gt_heading_frame(build: SimpleNamespace) -> None:
    # Heading pi/2: a world-x error is lateral (threshold 1 m), a world-y error longitudinal (2 m).
    gt, valid, pred = single(build, [1.5, 0.0], speed=20.0, heading=np.pi / 2)
    assert motion_metrics(**build.op_inputs(gt, valid, pred, [1.0])).miss_rate[S5] == 1.0
    gt, valid, pred = single(build, [0.0, 1.5], speed=20.0, heading=np.pi / 2)
    assert motion_metrics(**build.op_inputs(gt, valid, pred, [1.0])).miss_rate[S5] == 0.0


def test_heading_at_the_measurement_step_is_used_not_the_current(build: SimpleNamespace) -> None:
    gt, valid, pred = single(build, [1.5, 0.0], speed=20.0)  # longitudinal at heading 0: match
    assert motion_metrics(**build.op_inputs(gt, valid, pred, [1.0])).miss_rate[S5] == 0.0
    gt[0, 40, 4] = np.pi / 2  # only the GT heading at track step 40 turns: now lateral
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert r.miss_rate[S5] == 1.0
    assert r.miss_rate[S9] == 0.0


def test_speed_scale_reads_stale_current_velocity(build: SimpleNamespace) -> None:
    gt, valid, pred = single(build, [0.0, 0.8], speed=20.0)
    valid[0, 10] = False  # current state invalid, its velocity (20 m/s, scale 1) is still used
    assert motion_metrics(**build.op_inputs(gt, valid, pred, [1.0])).miss_rate[S5] == 0.0
    gt[0, 10, 5:7] = 0.0  # the stale velocity now says 0 m/s: scale 0.5, threshold 0.5 m
    assert motion_metrics(**build.op_inputs(gt, valid, pred, [1.0])).miss_rate[S5] == 1.0


def test_joint_match_needs_every_agent(build: SimpleNamespace) -> None:
    gt, valid = build.straight_agents(2, speed=20.0)
    pred = build.gt_predictions(gt, k=1)  # (2, 1, 16, 2)
    pred[1, :, :, 1] += 1.5  # second agent misses laterally
    args = build.op_inputs(gt, valid, pred[:1], [1.0])
    args["prediction_trajectory"] = pred.transpose(1, 0, 2, 3)[None, None].astype(np.float32)
    args["prediction_ground_truth_indices"] = np.array([[[0, 1]]])
    args["prediction_ground_truth_indices_mask"] = np.ones((1, 1, 2), bool)
    r = motion_metrics(**args)
    assert r.miss_rate[S5] == 1.0
    np.testing.assert_allclose(r.min_fde[S5], 0.75, atol=1e-6)  # mean over agents of (0, 1.5)


# --- §5 minADE / minFDE and invalid steps ------------------------------------------------------
def test_ade_skips_invalid_steps_and_fde_needs_the_step(build: SimpleNamespace) -> None:
    offsets = np.zeros((16, 2))
    offsets[:, 1] = np.arange(16) * 0.1  # lateral error 0.1 p at prediction step p
    gt, valid, pred = single(build, offsets, speed=20.0)
    valid[0, [20, 30]] = False  # prediction steps 1 and 3
    valid[0, 90] = False  # the 8 s step
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    np.testing.assert_allclose(r.min_ade[S5], np.mean([0.0, 0.2, 0.4, 0.5]), atol=1e-6)
    np.testing.assert_allclose(r.min_fde[S5], 0.5, atol=1e-6)
    # 8 s: ADE over the valid steps 0..14; FDE, miss rate and mAP have no measurement -> 0.0.
    valid_p = [p for p in range(15) if p not in (1, 3)]
    np.testing.assert_allclose(r.min_ade[S15], np.mean(np.array(valid_p) * 0.1), atol=1e-6)
    assert r.min_fde[S15] == 0.0
    assert r.miss_rate[S15] == 0.0
    assert r.mean_average_precision[S15] == 0.0
    assert r.overlap_rate[S15] == 0.0


def test_min_over_modes_and_mean_over_groups(build: SimpleNamespace) -> None:
    gt, valid = build.straight_agents(2, speed=20.0)
    pred = build.gt_predictions(gt, k=2)
    pred[0, 0, :, 1] += 3.0
    pred[0, 1, :, 1] += 1.0  # group 0: best mode 1 m off
    pred[1, :, :, 0] += 2.0  # group 1: both modes 2 m off
    r = motion_metrics(**build.op_inputs(gt, valid, pred, np.ones((2, 2))))
    np.testing.assert_allclose(r.min_ade, [1.5] * 3 + [-1] * 6, atol=1e-6)
    np.testing.assert_allclose(r.min_fde[:3], 1.5, atol=1e-6)


# --- §4 / §10 types, -1 and 0.0 conventions ----------------------------------------------------
def test_absent_types_are_minus_one_and_other_types_do_not_leak(build: SimpleNamespace) -> None:
    gt, valid = build.straight_agents(2)
    pred = build.gt_predictions(gt)
    r = motion_metrics(**build.op_inputs(gt, valid, pred, np.ones((2, 6)), object_type=[OTHER, 0]))
    for name, values in r.arrays().items():
        assert (values == -1.0).all(), name
    r = motion_metrics(
        **build.op_inputs(
            gt, valid, pred, np.tile(np.arange(6, 0, -1), (2, 1)), object_type=[CYC, OTHER]
        )
    )
    assert (r.min_ade[:6] == -1).all()
    assert (r.min_ade[6:] == 0).all()
    assert (r.mean_average_precision[6:] == 1).all()


@pytest.mark.parametrize(
    ("types", "reported"),
    [
        ((VEH, PED), "PEDESTRIAN"),
        ((PED, CYC), "CYCLIST"),
        ((OTHER, VEH), "VEHICLE"),
        ((0, PED), "PEDESTRIAN"),
    ],
)
def test_joint_group_takes_the_highest_priority_type(
    build: SimpleNamespace, types: tuple[int, int], reported: str
) -> None:
    gt, valid = build.straight_agents(2)
    pred = build.gt_predictions(gt, k=1)
    args = build.op_inputs(gt, valid, pred[:1], [1.0], object_type=np.array(types))
    args["prediction_trajectory"] = pred.transpose(1, 0, 2, 3)[None, None].astype(np.float32)
    args["prediction_ground_truth_indices"] = np.array([[[0, 1]]])
    args["prediction_ground_truth_indices_mask"] = np.ones((1, 1, 2), bool)
    r = motion_metrics(**args)
    present = [n for n, v in zip(r.breakdown_names, r.min_ade) if v != -1]
    assert present == [f"TYPE_{reported}_{s}" for s in (5, 9, 15)]


def test_padding_groups_and_slots_are_ignored(build: SimpleNamespace) -> None:
    gt, valid = build.straight_agents(3)
    pred = build.gt_predictions(gt)
    pred[2] += 50.0  # would miss, but its group is padding
    args = build.op_inputs(gt, valid, pred, np.ones((3, 6)))
    args["prediction_ground_truth_indices_mask"][0, 2, 0] = False
    args["prediction_ground_truth_indices"][0, 2, 0] = 99  # out of range, but masked out
    r = motion_metrics(**args)
    assert r.miss_rate[0] == 0.0


# --- §4 / §9 max_predictions by index ------------------------------------------------------------
def test_modes_after_the_sixth_are_ignored_whatever_their_score(build: SimpleNamespace) -> None:
    gt, valid = build.straight_agents(1, speed=20.0)
    pred = build.gt_predictions(gt, k=8)
    pred[0, :6, :, 1] += 30.0  # the first six miss, modes 6 and 7 are perfect
    score = np.array([[0.01] * 6 + [0.5, 0.44]])
    r = motion_metrics(**build.op_inputs(gt, valid, pred, score))
    assert (r.miss_rate[:3] == 1.0).all()
    assert (r.mean_average_precision[:3] == 0.0).all()
    np.testing.assert_allclose(r.min_ade[:3], 30.0, atol=1e-4)


# --- §9 mAP and soft mAP -------------------------------------------------------------------------
def _two_groups(build: SimpleNamespace, hits: np.ndarray, scores: np.ndarray):
    """Groups of straight, equally classified vehicles; hits (M, K) says which modes match."""
    m, k = hits.shape
    gt, valid = build.straight_agents(m, speed=20.0)
    pred = build.gt_predictions(gt, k=k)
    pred[:, :, :, 1] += np.where(hits, 0.0, 10.0)[:, :, None]
    return build.op_inputs(gt, valid, pred, scores)


def test_worked_example_of_the_spec(build: SimpleNamespace) -> None:
    hits = np.array([[True, True, False], [False, True, False]])
    scores = np.array([[0.9, 0.8, 0.5], [0.7, 0.4, 0.0]])  # the 0.0 FP ranks last: no area
    r = motion_metrics(**_two_groups(build, hits, scores))
    np.testing.assert_allclose(r.mean_average_precision[:3], 0.70, atol=1e-6)
    np.testing.assert_allclose(r.soft_mean_average_precision[:3], 0.75, atol=1e-6)


def test_equal_scores_rank_false_positives_first(build: SimpleNamespace) -> None:
    hits = np.array([[True, False, False], [False, False, True]])
    r = motion_metrics(**_two_groups(build, hits, np.full((2, 3), 0.5)))
    np.testing.assert_allclose(r.mean_average_precision[:3], 1 / 3, atol=1e-6)
    r = motion_metrics(**_two_groups(build, hits, np.array([[0.9, 0.1, 0.1], [0.1, 0.1, 0.8]])))
    np.testing.assert_allclose(r.mean_average_precision[:3], 1.0, atol=1e-6)


def test_map_averages_buckets_without_weights(build: SimpleNamespace) -> None:
    # Bucket STRAIGHT (fast) with AP 1, bucket STATIONARY (still) with AP 0: mAP 0.5.
    gt, valid = build.straight_agents(2, speed=np.array([20.0, 0.0]))
    pred = build.gt_predictions(gt, k=2)
    pred[1, :, :, 1] += 10.0  # the stationary agent misses in both modes
    r = motion_metrics(**build.op_inputs(gt, valid, pred, np.array([[0.9, 0.1], [0.9, 0.1]])))
    np.testing.assert_allclose(r.mean_average_precision[:3], 0.5, atol=1e-6)


def test_unclassifiable_groups_add_nothing_to_map(build: SimpleNamespace) -> None:
    hits = np.array([[True, False], [False, False]])
    args = _two_groups(build, hits, np.array([[0.9, 0.1], [0.8, 0.2]]))
    args["ground_truth_is_valid"][0, 1, 10] = False  # group 1 unclassifiable: no current state
    r = motion_metrics(**args)
    np.testing.assert_allclose(r.mean_average_precision[:3], 1.0, atol=1e-6)
    assert (r.miss_rate[:3] == 0.5).all()  # but it still counts for the miss rate


def test_map_pools_samples_across_updates(build: SimpleNamespace) -> None:
    """The worked example split over two updates gives the pooled AP (0.70), not a mean of APs."""
    acc = MotionMetricsAccumulator()
    acc.update(**_two_groups(build, np.array([[True, True, False]]), np.array([[0.9, 0.8, 0.5]])))
    acc.update(**_two_groups(build, np.array([[False, True, False]]), np.array([[0.7, 0.4, 0.0]])))
    np.testing.assert_allclose(acc.result().mean_average_precision[:3], 0.70, atol=1e-6)


# --- §7 overlap ------------------------------------------------------------------------------------
def _pair(build: SimpleNamespace, dy_m: float, *, k: int = 1):
    """Agent 0 driving along +x; agent 1 (not predicted) beside it, dy_m to the left."""
    gt, valid = build.straight_agents(2, speed=10.0)
    gt[1, :, 0] = gt[0, :, 0]
    gt[1, :, 1] = dy_m
    pred = build.gt_predictions(gt[:1], k=k)
    return gt, valid, pred


def test_overlap_positive_area_only(build: SimpleNamespace) -> None:
    for dy, expected in ((1.9, 1.0), (2.0, 0.0), (2.1, 0.0)):  # widths 2 m: 2.0 m is touching
        gt, valid, pred = _pair(build, dy)
        r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
        assert (r.overlap_rate[:3] == expected).all(), dy


def test_overlap_uses_the_top_scored_mode_among_the_first_six(build: SimpleNamespace) -> None:
    gt, valid, pred = _pair(build, 5.0, k=8)
    pred[0, 1, :, 1] += 4.0  # mode 1 drives into agent 1
    for scores, expected in (
        ([0.1, 0.5, 0.4, 0, 0, 0, 0, 0], 1.0),
        ([0.5, 0.1, 0.4, 0, 0, 0, 0.9, 0.9], 0.0),
    ):
        r = motion_metrics(**build.op_inputs(gt, valid, pred, np.array([scores])))
        assert (r.overlap_rate[:3] == expected).all(), scores


def test_overlap_is_cumulative_over_steps(build: SimpleNamespace) -> None:
    gt, valid, pred = _pair(build, 5.0)
    pred[0, 0, 7:, 1] += 4.0  # from prediction step 7 (after 3 s, before 5 s)
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    np.testing.assert_array_equal(r.overlap_rate[:3], [0.0, 1.0, 1.0])


def test_overlap_candidates_must_be_valid_now_and_then(build: SimpleNamespace) -> None:
    gt, valid, pred = _pair(build, 1.0)
    valid[1, 10] = False  # not valid at the current step: never a candidate
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert (r.overlap_rate[:3] == 0.0).all()
    gt, valid, pred = _pair(build, 1.0)
    valid[1, 11:] = False  # valid now, invalid at every compared step
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert (r.overlap_rate[:3] == 0.0).all()


def test_overlap_box_size_comes_from_own_gt_even_invalid(build: SimpleNamespace) -> None:
    gt, valid, pred = _pair(build, 1.9)
    valid[0, 11:] = False
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert (r.overlap_rate[:3] == 1.0).all()  # stale size 4.5 x 2 still used
    gt[0, 11:, 2:4] = 0.0  # Scenario-proto fill values: a 0-size box never overlaps
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert (r.overlap_rate[:3] == 0.0).all()


def test_frozen_prediction_gets_box_heading_zero(build: SimpleNamespace) -> None:
    # Agent 0: a 10 m x 1 m box heading +y; agent 1 sits 3 m to its +x side.
    gt, valid = build.straight_agents(2, speed=0.0, length=10.0, width=1.0)
    gt[0, :, 4] = np.pi / 2
    gt[1, :, 0] = 3.0
    gt[1, :, 2:4] = 1.0
    pred = build.gt_predictions(gt[:1], k=1)  # frozen at the origin: box along +x, reaches 5 m
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert (r.overlap_rate[:3] == 1.0).all()
    pred[0, 0, :, 1] += np.arange(16) * 0.01  # moving along +y: box along +y, no overlap
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert (r.overlap_rate[:3] == 0.0).all()


def test_every_group_is_measured_for_overlap(build: SimpleNamespace) -> None:
    gt, valid, pred = _pair(build, 10.0)
    valid[0, 11:] = False  # nothing else is measurable, overlap still is (0 of 1)
    r = motion_metrics(**build.op_inputs(gt, valid, pred, [1.0]))
    assert (r.overlap_rate[:3] == 0.0).all()
    assert (r.min_ade[:3] == 0.0).all()
