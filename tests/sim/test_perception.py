"""Perception model: range, dropouts and noise on hand-made tracks."""

from __future__ import annotations

import numpy as np

from golfer.constants import MAX_SIGNALS_PER_STEP, ObjectType, SignalState
from golfer.sim.perception import (
    DROPOUT_START_FAR,
    FULL_NOISE_SPEED_MPS,
    HEADING_NOISE_RAD,
    MEAN_DROPOUT_STEPS,
    POSITION_NOISE_M,
    POSITION_NOISE_RHO,
    SENSOR_RANGE_M,
    SIGNAL_CLEAR_RANGE_M,
    SIGNAL_HIDDEN_SHARE,
    SIGNAL_LIST_RANGE_M,
    SLOW_HEADING_FADE_MPS,
    SLOW_HEADING_NOISE_RAD,
    STILL_NOISE_SHARE,
    STILL_VELOCITY_NOISE_SHARE,
    VELOCITY_JUMP_SCALE,
    VELOCITY_JUMP_SHARE,
    VELOCITY_NOISE_MPS,
    add_noise,
    observed,
    observed_signals,
)


def test_objects_beyond_range_are_not_observed_and_the_sdc_always_is() -> None:
    t = 91
    # Row 0: SDC; row 1: vehicle at 200 m; row 2: pedestrian at 90 m (range 75 m);
    # row 3: vehicle driving away from 0 to 180 m.
    distance = np.stack([np.zeros(t), np.full(t, 200.0), np.full(t, 90.0), np.linspace(0, 180, t)])
    types = np.array([1, 1, 2, 1], np.int8)
    valid = np.ones((4, t), bool)
    seen = observed(valid, distance, types, 0, np.random.default_rng(0))
    assert seen[0].all()
    assert not seen[1].any() and not seen[2].any()
    assert not seen[3][distance[3] > SENSOR_RANGE_M[ObjectType.VEHICLE]].any()
    assert seen[3, :5].all()  # dropouts are rare right beside the car


def test_dropout_share_at_full_range_matches_the_rates() -> None:
    a, t = 2000, 91
    range_m = SENSOR_RANGE_M[ObjectType.VEHICLE]
    valid = np.ones((a, t), bool)
    distance = np.full((a, t), range_m)
    distance[0] = 0.0
    seen = observed(valid, distance, np.ones(a, np.int8), 0, np.random.default_rng(1))
    # A two-state chain: runs start with p per observed step and last L steps on average, so
    # about p L / (1 + p L) of the steps are dropped (fewer near the start of the window).
    p_l = DROPOUT_START_FAR * MEAN_DROPOUT_STEPS
    dropped = 1.0 - seen[1:].mean()
    assert 0.6 * p_l / (1 + p_l) < dropped < 1.2 * p_l / (1 + p_l)


def test_noise_has_its_sigma_and_spares_exact_rows() -> None:
    a, t = 400, 91
    zeros = np.zeros((a, t))
    moving = np.full((a, t), FULL_NOISE_SPEED_MPS)
    values = {"x": zeros, "y": zeros, "heading": zeros, "velocity_x": moving, "velocity_y": zeros}
    types = np.full(a, ObjectType.PEDESTRIAN, np.int8)
    exact = np.zeros(a, bool)
    exact[0] = True
    noisy = add_noise(values, types, exact, np.random.default_rng(2))
    assert not noisy["x"][0].any() and not noisy["heading"][0].any()
    assert np.all(noisy["velocity_x"][0] == FULL_NOISE_SPEED_MPS)
    sigma = POSITION_NOISE_M[ObjectType.PEDESTRIAN]
    assert abs(noisy["x"][1:].std() / sigma - 1.0) < 0.1
    # The position error drifts: from one step to the next it changes by sqrt(2 (1 - rho)) sigma.
    step = np.diff(noisy["x"][1:], axis=1).std()
    assert abs(step / (sigma * np.sqrt(2 * (1 - POSITION_NOISE_RHO))) - 1.0) < 0.1
    # Velocity noise: sigma, and sigma times the jump scale on the jump share of the steps.
    vel = VELOCITY_NOISE_MPS[ObjectType.PEDESTRIAN]
    share, scale = (
        VELOCITY_JUMP_SHARE[ObjectType.PEDESTRIAN],
        VELOCITY_JUMP_SCALE[ObjectType.PEDESTRIAN],
    )
    error = noisy["velocity_y"][1:]
    expected = vel * np.sqrt(1.0 - share + share * scale**2)
    assert abs(error.std() / expected - 1.0) < 0.1
    # The median is that of the common steps (sigma * 0.674), barely moved by the rare jumps.
    assert abs(np.median(np.abs(error)) / (0.6745 * vel) - 1.0) < 0.05
    assert np.all(np.abs(noisy["heading"]) <= np.pi)


def test_vehicles_at_rest_read_still_and_people_at_rest_jitter() -> None:
    a, t = 400, 91
    zeros = np.zeros((a, t))
    values = {k: zeros for k in ("x", "y", "heading", "velocity_x", "velocity_y")}
    types = np.full(a, ObjectType.VEHICLE, np.int8)
    types[a // 2 :] = ObjectType.PEDESTRIAN
    noisy = add_noise(values, types, np.zeros(a, bool), np.random.default_rng(3))
    assert STILL_VELOCITY_NOISE_SHARE[ObjectType.VEHICLE] == 0.0
    assert not noisy["velocity_x"][: a // 2].any()
    # Pedestrians keep the full velocity noise at rest (the median ignores the rare jumps).
    ped = np.median(np.abs(noisy["velocity_x"][a // 2 :]))
    assert abs(ped / (0.6745 * VELOCITY_NOISE_MPS[ObjectType.PEDESTRIAN]) - 1.0) < 0.05
    # Positions keep a small share of their noise (parked cars barely move).
    pos = POSITION_NOISE_M[ObjectType.VEHICLE] * STILL_NOISE_SHARE
    assert abs(noisy["x"][: a // 2].std() / pos - 1.0) < 0.1


def test_slow_vehicles_have_noisier_headings() -> None:
    a, t = 300, 91
    zeros = np.zeros((a, t))
    # Rows 0-99 at full-noise speed, 100-199 halfway to the fade speed, 200-299 past it.
    mid = (FULL_NOISE_SPEED_MPS + SLOW_HEADING_FADE_MPS) / 2
    speed = np.repeat([FULL_NOISE_SPEED_MPS, mid, SLOW_HEADING_FADE_MPS + 2.0], 100)[:, None]
    values = {"x": zeros, "y": zeros, "heading": zeros, "velocity_y": zeros}
    values["velocity_x"] = np.broadcast_to(speed, (a, t))
    types = np.full(a, ObjectType.VEHICLE, np.int8)
    noisy = add_noise(values, types, np.zeros(a, bool), np.random.default_rng(4))
    base, slow = HEADING_NOISE_RAD[ObjectType.VEHICLE], SLOW_HEADING_NOISE_RAD[ObjectType.VEHICLE]
    for rows, sigma in ((slice(0, 100), base + slow), (slice(100, 200), base + slow / 2)):
        assert abs(noisy["heading"][rows].std() / sigma - 1.0) < 0.05
    assert abs(noisy["heading"][200:].std() / base - 1.0) < 0.05


def test_signals_are_listed_near_the_car_and_hidden_per_lane() -> None:
    # Lane 0 passes beside the car; lanes 1.. stay between the clear and the list range, then
    # drop out of the list when the car drives away from them.
    n = 4000
    states = np.full((3, n + 1), SignalState.GO, np.int8)
    stops = np.zeros((n + 1, 2))
    stops[1:, 0] = -(SIGNAL_CLEAR_RANGE_M + 10.0)
    sdc = np.array([[0.0, 0.0], [0.0, 0.0], [SIGNAL_LIST_RANGE_M, 0.0]])
    seen, listed = observed_signals(states, stops, sdc, np.random.default_rng(0))
    assert listed[:, 0].tolist() == [True, True, True]
    # Lane 0 and the 15 first of the equally far others fill a step's slots.
    assert listed[:2, 1:MAX_SIGNALS_PER_STEP].all() and not listed[:, MAX_SIGNALS_PER_STEP:].any()
    assert not listed[2, 1:].any()
    assert (seen[:, 0] == SignalState.GO).all()
    hidden = seen[0, 1:] == SignalState.UNKNOWN
    # One draw per lane: a hidden lane reads UNKNOWN at every step, the others their state.
    assert (seen[:, 1:] == seen[0, 1:]).all()
    assert abs(hidden.mean() - SIGNAL_HIDDEN_SHARE) < 0.03


def test_a_step_lists_the_nearest_signals_when_more_are_in_range() -> None:
    # Lane k's stop point lies k + 1 m east of the car, listed in reverse order.
    far_first = np.arange(MAX_SIGNALS_PER_STEP + 4, 0, -1, dtype=np.float64)
    stops = np.stack([far_first, np.zeros_like(far_first)], axis=1)
    states = np.full((1, len(stops)), SignalState.STOP, np.int8)
    _, listed = observed_signals(states, stops, np.zeros((1, 2)), np.random.default_rng(0))
    assert listed[0].tolist() == [False] * 4 + [True] * MAX_SIGNALS_PER_STEP
