"""What an onboard perception system reports of the simulated truth: range, dropouts, noise.

Legend: A tracks, T steps. WOMD tracks come from the self-driving car's perception: objects
appear and vanish at the edge of its range, drop out for a few steps when occluded, and carry
measurement noise. The self-driving car's own track (localisation) keeps its exact states.
"""

from __future__ import annotations

import numpy as np

from golfer.constants import MAX_SIGNALS_PER_STEP, ObjectType, SignalState
from golfer.geometry import wrap_angle

SENSOR_RANGE_M = {ObjectType.VEHICLE: 80.0, ObjectType.PEDESTRIAN: 75.0, ObjectType.CYCLIST: 75.0}
"""Farthest distance from the self-driving car at which an object of each type is tracked
(the real files of ``../shared/womd`` track every type to 72-80 m)."""
DROPOUT_START_NEAR, DROPOUT_START_FAR = 0.003, 0.03
"""Chance per step that a visible object drops out, right beside the car / at full range."""
MEAN_DROPOUT_STEPS = 25.0
POSITION_NOISE_M = {ObjectType.VEHICLE: 0.03, ObjectType.PEDESTRIAN: 0.05, ObjectType.CYCLIST: 0.04}
"""Position noise of a moving object: a slow random drift (AR(1), :data:`POSITION_NOISE_RHO`
per step), so positions stay smooth from step to step as in the real files."""
POSITION_NOISE_RHO = 0.95
VELOCITY_NOISE_MPS = {
    ObjectType.VEHICLE: 0.30,
    ObjectType.PEDESTRIAN: 0.13,
    ObjectType.CYCLIST: 0.9,
}
"""White velocity noise (per component) of a moving object: real moving tracks jitter from step
to step (fitted by the Wasserstein distance of acceleration and jerk to the real files)."""
VELOCITY_JUMP_SHARE = {ObjectType.VEHICLE: 0.02, ObjectType.PEDESTRIAN: 0.02}
VELOCITY_JUMP_SCALE = {ObjectType.VEHICLE: 10.0, ObjectType.PEDESTRIAN: 14.0}
"""On a share of the steps the velocity noise is this many times larger: the real errors are
heavy-tailed (their acceleration has a kurtosis of 100-300)."""
HEADING_NOISE_RAD = {
    ObjectType.VEHICLE: 0.002,
    ObjectType.PEDESTRIAN: 0.02,
    ObjectType.CYCLIST: 0.01,
}
"""White heading noise of a moving object."""
SLOW_HEADING_NOISE_RAD = {ObjectType.VEHICLE: 0.007}
SLOW_HEADING_FADE_MPS = 10.0
"""Extra heading noise of a slow vehicle, fading linearly from :data:`FULL_NOISE_SPEED_MPS` to
none at this speed: a real track's heading, fitted to its motion, is surer the faster it moves
(in each of the real files, vehicles at 1-8 m/s turn their heading faster than those at
8 m/s and over)."""
FULL_NOISE_SPEED_MPS = 3.0
"""Noise grows linearly with speed up to its full sigma at this speed."""
STILL_NOISE_SHARE = 0.03
"""Share of the full position and heading noise an object at rest keeps."""
STILL_VELOCITY_NOISE_SHARE = {
    ObjectType.VEHICLE: 0.0,
    ObjectType.PEDESTRIAN: 1.0,
    ObjectType.CYCLIST: 0.03,
}
"""Share of the full velocity noise an object at rest keeps: parked and waiting vehicles are
reported exactly still (most real vehicle samples have zero acceleration), while pedestrians
standing jitter as much as walking ones (under 2% of their real samples at rest have zero
acceleration)."""
SIGNAL_LIST_RANGE_M = 80.0
"""A step lists the signal lanes whose stop point lies within this of the self-driving car (in
the real files 97.7% of the listed lanes lie within 60 m of it, none beyond 80 m)."""
SIGNAL_CLEAR_RANGE_M = 20.0
SIGNAL_HIDDEN_SHARE = 0.5
"""Chance that a signal lane whose stop point never comes within :data:`SIGNAL_CLEAR_RANGE_M` of
the car reads UNKNOWN through the whole window: WOMD lists lights near the car, and reports
some of them unknown (occluded), lanes right beside the car hardly ever."""


def _per_type(table: dict[ObjectType, float], object_types: np.ndarray) -> np.ndarray:
    """(A,) float64 value of ``table`` for each track's type (0 for other types)."""
    out = np.zeros(len(object_types))
    for t, value in table.items():
        out[object_types == t] = value
    return out


def observed(
    valid: np.ndarray,
    distance_m: np.ndarray,
    object_types: np.ndarray,
    sdc: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """(A, T) bool: states the perception reports, within range and outside dropouts.

    Args:
        valid: (A, T) bool simulated states.
        distance_m: (A, T) float64 distance to the self-driving car.
        object_types: (A,) int8 ObjectType.
        sdc: row of the self-driving car (always observed where valid).
    """
    range_m = _per_type(SENSOR_RANGE_M, object_types)[:, None]
    seen = valid & (distance_m <= range_m)
    a, t = valid.shape
    p = DROPOUT_START_NEAR + (DROPOUT_START_FAR - DROPOUT_START_NEAR) * np.clip(
        distance_m / np.where(range_m > 0, range_m, 1.0), 0.0, 1.0
    )
    rows, starts = np.nonzero(seen & (rng.random((a, t)) < p))
    ends = np.minimum(starts + rng.geometric(1.0 / MEAN_DROPOUT_STEPS, len(starts)), t)
    # A difference array marks every step of every dropout run at once.
    marks = np.zeros((a, t + 1), dtype=np.int64)
    np.add.at(marks, (rows, starts), 1)
    np.add.at(marks, (rows, ends), -1)
    out = seen & (np.cumsum(marks[:, :t], axis=1) == 0)
    out[sdc] = valid[sdc]
    return out


def _drift(shape: tuple[int, int], rho: float, rng: np.random.Generator) -> np.ndarray:
    """(A, T) unit-variance AR(1) noise along the steps, correlation ``rho`` per step."""
    white = rng.standard_normal(shape)
    out = np.empty(shape)
    out[:, 0] = white[:, 0]
    innovation = np.sqrt(1.0 - rho * rho)
    for step in range(1, shape[1]):
        out[:, step] = rho * out[:, step - 1] + innovation * white[:, step]
    return out


def _speed_ramp(speed: np.ndarray, still_share: np.ndarray) -> np.ndarray:
    """(A, T) share of the full noise at each speed: ``still_share`` (A, 1) at rest, rising
    linearly to 1 at :data:`FULL_NOISE_SPEED_MPS`."""
    return still_share + (1.0 - still_share) * np.clip(speed / FULL_NOISE_SPEED_MPS, 0.0, 1.0)


def add_noise(
    values: dict[str, np.ndarray],
    object_types: np.ndarray,
    exact: np.ndarray,
    rng: np.random.Generator,
) -> dict[str, np.ndarray]:
    """``values`` (``x``, ``y``, ``heading``, ``velocity_x``, ``velocity_y``, each (A, T)) with
    measurement noise by object type, scaled by speed (:func:`_speed_ramp`); rows where (A,)
    ``exact`` is true stay exact."""
    shape = values["x"].shape
    speed = np.hypot(values["velocity_x"], values["velocity_y"])
    noisy = ~exact[:, None]

    def per_type(table: dict[ObjectType, float]) -> np.ndarray:
        return _per_type(table, object_types)[:, None]

    pose_scale = _speed_ramp(speed, np.full((len(speed), 1), STILL_NOISE_SHARE)) * noisy
    jumps = rng.random(shape) < per_type(VELOCITY_JUMP_SHARE)
    vel = (
        per_type(VELOCITY_NOISE_MPS)
        * _speed_ramp(speed, per_type(STILL_VELOCITY_NOISE_SHARE))
        * np.where(jumps, per_type(VELOCITY_JUMP_SCALE), 1.0)
        * noisy
    )
    slow = np.clip(
        (SLOW_HEADING_FADE_MPS - speed) / (SLOW_HEADING_FADE_MPS - FULL_NOISE_SPEED_MPS), 0.0, 1.0
    )
    yaw = (per_type(HEADING_NOISE_RAD) + per_type(SLOW_HEADING_NOISE_RAD) * slow) * pose_scale
    pos = per_type(POSITION_NOISE_M) * pose_scale
    return {
        "x": values["x"] + pos * _drift(shape, POSITION_NOISE_RHO, rng),
        "y": values["y"] + pos * _drift(shape, POSITION_NOISE_RHO, rng),
        "heading": wrap_angle(values["heading"] + yaw * rng.standard_normal(shape)),
        "velocity_x": values["velocity_x"] + vel * rng.standard_normal(shape),
        "velocity_y": values["velocity_y"] + vel * rng.standard_normal(shape),
    }


def observed_signals(
    states: np.ndarray, stop_xy: np.ndarray, sdc_xy: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The signals as seen from the car: (T, L) int8 states and (T, L) bool listed.

    A step lists the lanes within :data:`SIGNAL_LIST_RANGE_M`; a lane hidden (one draw per
    lane, :data:`SIGNAL_HIDDEN_SHARE`) reads UNKNOWN at every step.

    Args:
        states: (T, L) int8 SignalState of every link.
        stop_xy: (L, 2) stop point of every link.
        sdc_xy: (T, 2) position of the self-driving car.
    """
    distance_m = np.hypot(*(stop_xy[None, :, :] - sdc_xy[:, None, :]).transpose(2, 0, 1))
    far = distance_m.min(axis=0, initial=np.inf) > SIGNAL_CLEAR_RANGE_M
    hidden = far & (rng.random(len(stop_xy)) < SIGNAL_HIDDEN_SHARE)
    seen = np.where(hidden[None, :], np.int8(SignalState.UNKNOWN), states).astype(np.int8)
    rank = np.argsort(np.argsort(distance_m, axis=1, kind="stable"), axis=1, kind="stable")
    return seen, (distance_m <= SIGNAL_LIST_RANGE_M) & (rank < MAX_SIGNALS_PER_STEP)
