"""Waymo Open Motion challenge submissions: writer, reader and validator.

A submission is a ``.tar.gz`` holding one or more binary ``MotionChallengeSubmission`` protos
(``NAME.binproto-00000-of-00003`` ...), each carrying the metadata fields and a share of the
scenarios, so that no single message comes near protobuf's 2 GiB limit (shards are cut at
``max_shard_bytes``, 1 GiB by default, or at ``max_scenarios_per_shard``). Every predicted
object gets at most 6 trajectories, sorted by confidence (highest first), of 16 points at
2 Hz: the world-frame positions at track steps 15, 20, ..., 90 (0.5 s ... 8 s after the current
step). See ``docs/predictions.md`` and section 14 of the metrics spec.

The validator runs before anything is written and refuses (:class:`~golfer.errors.DataError`
naming the scenario and track) when a required target is missing, a scenario has more than 8
objects or duplicates, a value is not finite, or a size is off. The archive is written to a
temporary file next to the destination and renamed into place only when complete.
"""

from __future__ import annotations

import gzip
import io
import logging
import re
import tarfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from golfer.atomic import atomic_open
from golfer.config import check
from golfer.constants import (
    CURRENT_TIME_INDEX,
    MAX_PREDICTION_AGENTS,
    MAX_TRAJECTORIES,
    NUM_SUBMISSION_STEPS,
    SUBMISSION_TRACK_STEPS,
)
from golfer.errors import ConfigError, DataError
from golfer.predictions import Predictions
from golfer.scenario import Scenario

log = logging.getLogger(__name__)

SUBMISSION_FUTURE_INDEX = np.asarray(SUBMISSION_TRACK_STEPS) - CURRENT_TIME_INDEX - 1
"""Indices into the 80 future steps of a prediction of the 16 submitted points (4, 9, ..., 79)."""
DEFAULT_MAX_SHARD_BYTES = 1 << 30
PROTOBUF_MAX_MESSAGE_BYTES = (1 << 31) - 1
_PARAMETER_COUNT = re.compile(r"^\d+(\.\d+)?[KMBT]$")


def _pb() -> Any:
    from golfer.io.protos import motion_submission_pb2

    return motion_submission_pb2


def format_parameter_count(count: int) -> str:
    """A parameter count in the challenge's form: integer + suffix, e.g. 1234567 -> ``"1M"``."""
    check(count >= 0, "num_model_parameters: must be >= 0")
    for suffix, scale in (("T", 10**12), ("B", 10**9), ("M", 10**6)):
        if count >= scale:
            return f"{round(count / scale)}{suffix}"
    return f"{round(count / 10**3)}K"


_PARAMETER_TEXT = re.compile(r"^(\d+(?:\.\d+)?)\s*([kmbt])?$", re.IGNORECASE)


def parse_parameter_count(text: str) -> str:
    """A parameter count as a user writes it, in the challenge's form.

    ``"279k"`` -> ``"279K"``, ``"1.2M"`` -> ``"1.2M"``, ``"278913"`` or ``"278,913"`` ->
    ``"279K"`` (a plain integer is rounded to K/M/B/T as by :func:`format_parameter_count`).
    """
    cleaned = text.strip().replace(",", "").replace("_", "")
    match = _PARAMETER_TEXT.match(cleaned)
    if match is None or (match.group(2) is None and "." in match.group(1)):
        raise ConfigError(
            f"num_model_parameters: expected an integer or a number with suffix K/M/B/T "
            f"(e.g. 278913, 279K, 1.2M), got {text!r}"
        )
    number, suffix = match.groups()
    if suffix is None:
        return format_parameter_count(int(number))
    return f"{number}{suffix.upper()}"


@dataclass(frozen=True)
class SubmissionMetadata:
    """The metadata fields of ``MotionChallengeSubmission`` (all shards carry them)."""

    account_name: str
    unique_method_name: str
    authors: tuple[str, ...] = ()
    affiliation: str = ""
    description: str = ""
    method_link: str = ""
    uses_lidar_data: bool = False
    uses_camera_data: bool = False
    uses_public_model_pretraining: bool = False
    num_model_parameters: str = "0K"
    public_model_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check(
            bool(self.account_name.strip()),
            "account_name: required (the e-mail registered at waymo.com/open)",
        )
        check(bool(self.unique_method_name.strip()), "unique_method_name: required")
        check(
            bool(_PARAMETER_COUNT.match(self.num_model_parameters)),
            f"num_model_parameters: expected a number with suffix K/M/B/T such as '200K', "
            f"got {self.num_model_parameters!r}",
        )


@dataclass(frozen=True)
class RequiredTargets:
    """The (scenario, track) pairs a submission must predict, in scenario order.

    Attributes:
        scenario_ids: (R,) unicode.
        track_ids: (R,) int64.
    """

    scenario_ids: np.ndarray
    track_ids: np.ndarray

    @classmethod
    def from_scenarios(cls, scenarios: Iterable[Scenario]) -> RequiredTargets:
        sids: list[str] = []
        tids: list[np.ndarray] = []
        seen: set[str] = set()
        for s in scenarios:
            if s.scenario_id in seen:
                raise DataError(f"scenario {s.scenario_id} occurs twice in the data")
            seen.add(s.scenario_id)
            ids = s.tracks.ids[s.tracks_to_predict]
            sids.extend([s.scenario_id] * len(ids))
            tids.append(ids.astype(np.int64))
        return cls(
            np.asarray(sids, dtype=str) if sids else np.zeros(0, "<U1"),
            np.concatenate(tids) if tids else np.zeros(0, np.int64),
        )

    def __len__(self) -> int:
        return int(self.track_ids.shape[0])


@dataclass(frozen=True)
class SubmissionSummary:
    """What :func:`write_submission` wrote.

    Attributes:
        dropped_targets: predicted targets left out because they are not required.
        truncated_modes: modes left out beyond the 6 highest-scored, summed over targets.
    """

    path: Path
    num_scenarios: int
    num_objects: int
    num_shards: int
    shard_names: tuple[str, ...]
    bytes_uncompressed: int
    dropped_targets: int = 0
    truncated_modes: int = 0


def _pairs(scenario_ids: np.ndarray, track_ids: np.ndarray) -> set[tuple[str, int]]:
    return set(zip(scenario_ids.tolist(), track_ids.tolist()))


def _name_pairs(pairs: Iterable[tuple[str, int]], limit: int = 10) -> str:
    items = sorted(pairs)
    text = ", ".join(f"(scenario {s}, track {t})" for s, t in items[:limit])
    return text + (f" and {len(items) - limit} more" if len(items) > limit else "")


def _keep_required(predictions: Predictions, required: RequiredTargets) -> tuple[Predictions, int]:
    """The predictions of the required targets (all must be there), and how many were dropped."""
    have = _pairs(predictions.scenario_ids, predictions.track_ids)
    need = _pairs(required.scenario_ids, required.track_ids)
    missing = need - have
    if missing:
        raise DataError(
            f"submission: {len(missing)} required targets have no prediction: "
            f"{_name_pairs(missing)}"
        )
    if not have - need:
        return predictions, 0
    keep = np.array(
        [
            (s, t) in need
            for s, t in zip(predictions.scenario_ids.tolist(), predictions.track_ids.tolist())
        ]
    )
    dropped = int((~keep).sum())
    log.warning(
        "submission: dropping %d predicted targets that are not tracks_to_predict of the data",
        dropped,
    )
    return predictions.select(keep), dropped


def _check_submittable(predictions: Predictions) -> None:
    """:class:`DataError` unless there are targets, at most 8 per scenario, finite submitted
    values and int32 track ids."""
    if predictions.num_targets == 0:
        raise DataError("submission: no predictions to submit")
    _, counts = np.unique(predictions.scenario_ids, return_counts=True)
    if counts.max() > MAX_PREDICTION_AGENTS:
        too_many = np.unique(predictions.scenario_ids)[counts > MAX_PREDICTION_AGENTS]
        raise DataError(
            f"submission: scenarios {too_many[:5].tolist()} have more than "
            f"{MAX_PREDICTION_AGENTS} predicted objects (the challenge allows {MAX_PREDICTION_AGENTS})"
        )
    points = predictions.trajectories_xy[:, :, SUBMISSION_FUTURE_INDEX]
    bad = ~(np.isfinite(points).all(axis=(1, 2, 3)) & np.isfinite(predictions.scores).all(axis=1))
    if bad.any():
        i = np.flatnonzero(bad)
        raise DataError(
            "submission: values are not finite for "
            f"{_name_pairs(zip(predictions.scenario_ids[i].tolist(), predictions.track_ids[i].tolist()))}"
        )
    ids = predictions.track_ids
    if (ids < np.iinfo(np.int32).min).any() or (ids > np.iinfo(np.int32).max).any():
        raise DataError("submission: track ids must fit the proto's int32 object_id")


def prepare_predictions(
    predictions: Predictions,
    required: RequiredTargets | None = None,
    *,
    max_trajectories: int = MAX_TRAJECTORIES,
) -> tuple[Predictions, int, int]:
    """Validate predictions for a submission and cut them to what is submitted.

    Keeps only required targets (where ``required`` is given), the ``max_trajectories``
    highest-scored modes sorted by score, and the 16 submitted steps are checked for finite
    values (the full 80 stay in the returned object).

    Returns:
        (predictions ready to submit, number of dropped targets, number of dropped modes).

    Raises:
        DataError: a required target is missing, nothing is left to submit, a scenario has more
            than 8 targets, a value is not finite, or a track id does not fit int32.
    """
    dropped = 0
    if required is not None:
        predictions, dropped = _keep_required(predictions, required)
    _check_submittable(predictions)
    k = predictions.num_modes
    cut = predictions.sorted_by_score(max_trajectories)
    return cut, dropped, (k - cut.num_modes) * predictions.num_targets


def _metadata_message(metadata: SubmissionMetadata) -> Any:
    pb = _pb()
    msg = pb.MotionChallengeSubmission()
    msg.submission_type = pb.MotionChallengeSubmission.MOTION_PREDICTION
    msg.account_name = metadata.account_name
    msg.unique_method_name = metadata.unique_method_name
    msg.authors.extend(metadata.authors)
    msg.affiliation = metadata.affiliation
    msg.description = metadata.description
    msg.method_link = metadata.method_link
    # Set explicitly (also when false): the challenge requires the fields to be present.
    msg.uses_lidar_data = metadata.uses_lidar_data
    msg.uses_camera_data = metadata.uses_camera_data
    msg.uses_public_model_pretraining = metadata.uses_public_model_pretraining
    msg.num_model_parameters = metadata.num_model_parameters
    msg.public_model_names.extend(metadata.public_model_names)
    return msg


def scenario_messages(
    scenario_ids: np.ndarray,
    object_ids: np.ndarray,
    points_xy: np.ndarray,
    confidences: np.ndarray,
) -> list[Any]:
    """``ChallengeScenarioPredictions`` messages, one per distinct scenario, in first-seen order.

    Args:
        scenario_ids: (N,) scenario of each object.
        object_ids: (N,) int track ids.
        points_xy: (N, K, 16, 2) submitted points (track steps 15, 20, ..., 90).
        confidences: (N, K) in the order the trajectories are written.
    """
    pb = _pb()
    n = len(object_ids)
    if points_xy.shape[:1] != (n,) or points_xy.shape[2:] != (NUM_SUBMISSION_STEPS, 2):
        raise DataError(
            f"submission: points must be (N, K, {NUM_SUBMISSION_STEPS}, 2), got {points_xy.shape}"
        )
    pts = points_xy.astype(np.float32)
    xs, ys = pts[..., 0].tolist(), pts[..., 1].tolist()
    conf = confidences.astype(np.float32).tolist()
    sid_list = scenario_ids.tolist()
    oid_list = object_ids.tolist()
    by_scenario: dict[str, Any] = {}
    for i in range(n):
        sid = sid_list[i]
        msg = by_scenario.get(sid)
        if msg is None:
            msg = pb.ChallengeScenarioPredictions(scenario_id=sid)
            msg.single_predictions.SetInParent()
            by_scenario[sid] = msg
        obj = msg.single_predictions.predictions.add(object_id=int(oid_list[i]))
        for x, y, c in zip(xs[i], ys[i], conf[i]):
            st = obj.trajectories.add(confidence=c)
            st.trajectory.center_x.extend(x)
            st.trajectory.center_y.extend(y)
    return list(by_scenario.values())


def build_submission(
    predictions: Predictions,
    metadata: SubmissionMetadata,
    *,
    max_shard_bytes: int = DEFAULT_MAX_SHARD_BYTES,
    max_scenarios_per_shard: int | None = None,
) -> list[Any]:
    """``MotionChallengeSubmission`` shards of already prepared predictions (see
    :func:`prepare_predictions`), each under ``max_shard_bytes`` serialized."""
    check(0 < max_shard_bytes <= PROTOBUF_MAX_MESSAGE_BYTES, "max_shard_bytes: in (0, 2 GiB)")
    check(
        max_scenarios_per_shard is None or max_scenarios_per_shard > 0,
        "max_scenarios_per_shard: must be > 0",
    )
    head = _metadata_message(metadata)
    head_bytes = head.ByteSize()
    scenarios = scenario_messages(
        predictions.scenario_ids,
        predictions.track_ids,
        predictions.trajectories_xy[:, :, SUBMISSION_FUTURE_INDEX],
        predictions.scores,
    )
    shards: list[Any] = []
    current: list[Any] = []
    size = head_bytes
    for sc in scenarios:
        # 1 tag byte + up to 5 length bytes frame each repeated message field.
        sc_bytes = sc.ByteSize() + 6
        if head_bytes + sc_bytes > max_shard_bytes:
            raise DataError(f"submission: scenario {sc.scenario_id} alone exceeds max_shard_bytes")
        full = max_scenarios_per_shard is not None and len(current) >= max_scenarios_per_shard
        if current and (size + sc_bytes > max_shard_bytes or full):
            shards.append(current)
            current, size = [], head_bytes
        current.append(sc)
        size += sc_bytes
    if current:
        shards.append(current)
    out = []
    for group in shards:
        msg = _metadata_message(metadata)
        msg.scenario_predictions.extend(group)
        out.append(msg)
    return out


def validate_submission(messages: Sequence[Any], required: RequiredTargets | None = None) -> None:
    """Check parsed ``MotionChallengeSubmission`` shards as the challenge server would.

    Raises:
        DataError: naming the shard, scenario and object that is wrong.
    """
    pb = _pb()
    if not messages:
        raise DataError("submission: no shards")
    seen: set[tuple[str, int]] = set()
    scenarios: set[str] = set()
    for k, msg in enumerate(messages):
        where = f"shard {k}"
        _check_metadata(msg, where, pb)
        for sp in msg.scenario_predictions:
            sid = sp.scenario_id
            if sid in scenarios:
                raise DataError(f"{where}: scenario {sid} occurs twice")
            scenarios.add(sid)
            if sp.WhichOneof("prediction_set") != "single_predictions":
                raise DataError(f"{where}, scenario {sid}: expected single_predictions")
            objs = sp.single_predictions.predictions
            if not 1 <= len(objs) <= MAX_PREDICTION_AGENTS:
                raise DataError(
                    f"{where}, scenario {sid}: {len(objs)} objects (1..{MAX_PREDICTION_AGENTS} allowed)"
                )
            for obj in objs:
                key = (sid, int(obj.object_id))
                if key in seen:
                    raise DataError(f"{where}, scenario {sid}: object {obj.object_id} occurs twice")
                seen.add(key)
                _check_object(obj, f"{where}, scenario {sid}, object {obj.object_id}")
    if required is not None:
        _check_required(seen, required)


def _check_metadata(msg: Any, where: str, pb: Any) -> None:
    if msg.submission_type != pb.MotionChallengeSubmission.MOTION_PREDICTION:
        raise DataError(f"{where}: submission_type must be MOTION_PREDICTION")
    for name in (
        "uses_lidar_data",
        "uses_camera_data",
        "uses_public_model_pretraining",
        "num_model_parameters",
    ):
        if not msg.HasField(name):
            raise DataError(f"{where}: required field {name} is not set")
    if not msg.account_name or not msg.unique_method_name:
        raise DataError(f"{where}: account_name and unique_method_name are required")


def _check_object(obj: Any, where: str) -> None:
    """One object's trajectories: 1..6, sorted by finite confidence, 16 finite points each."""
    trajs = obj.trajectories
    if not 1 <= len(trajs) <= MAX_TRAJECTORIES:
        raise DataError(f"{where}: {len(trajs)} trajectories (1..{MAX_TRAJECTORIES} allowed)")
    conf = np.array([t.confidence for t in trajs], np.float64)
    if not np.isfinite(conf).all():
        raise DataError(f"{where}: confidence not finite")
    if (np.diff(conf) > 0).any():
        raise DataError(f"{where}: trajectories not sorted by confidence")
    for t in trajs:
        tr = t.trajectory
        if len(tr.center_x) != NUM_SUBMISSION_STEPS or len(tr.center_y) != NUM_SUBMISSION_STEPS:
            raise DataError(
                f"{where}: trajectory has {len(tr.center_x)}/{len(tr.center_y)} points, "
                f"expected {NUM_SUBMISSION_STEPS}"
            )
        if not (np.isfinite(tr.center_x).all() and np.isfinite(tr.center_y).all()):
            raise DataError(f"{where}: value not finite")


def _check_required(seen: set[tuple[str, int]], required: RequiredTargets) -> None:
    need = _pairs(required.scenario_ids, required.track_ids)
    missing = need - seen
    if missing:
        raise DataError(
            f"submission: {len(missing)} required targets missing: {_name_pairs(missing)}"
        )
    extra = seen - need
    if extra:
        raise DataError(
            f"submission: {len(extra)} objects are not tracks_to_predict: {_name_pairs(extra)}"
        )


def shard_names(stem: str, count: int) -> list[str]:
    """File names of ``count`` shards: ``STEM.binproto-00000-of-0000N``."""
    return [f"{stem}.binproto-{i:05d}-of-{count:05d}" for i in range(count)]


def _write_tar_gz(path: Path, members: Sequence[tuple[str, bytes]]) -> None:
    with atomic_open(path, "wb") as fh:
        # mtime 0 everywhere: the same submission gives the same bytes.
        with gzip.GzipFile(filename="", mode="wb", fileobj=fh, mtime=0) as gz:
            with tarfile.open(fileobj=gz, mode="w", format=tarfile.USTAR_FORMAT) as tar:
                for name, data in members:
                    info = tarfile.TarInfo(name)
                    info.size = len(data)
                    info.mode = 0o644
                    tar.addfile(info, io.BytesIO(data))


def write_submission(
    path: str | Path,
    predictions: Predictions,
    metadata: SubmissionMetadata,
    *,
    required: RequiredTargets | None = None,
    max_shard_bytes: int = DEFAULT_MAX_SHARD_BYTES,
    max_scenarios_per_shard: int | None = None,
) -> SubmissionSummary:
    """Validate, build, check by parsing back, and write a submission ``.tar.gz`` atomically."""
    p = Path(path)
    if not p.name.endswith(".tar.gz"):
        raise DataError(f"{p}: a submission file must end in .tar.gz")
    prepared, dropped, truncated = prepare_predictions(predictions, required)
    shards = build_submission(
        prepared,
        metadata,
        max_shard_bytes=max_shard_bytes,
        max_scenarios_per_shard=max_scenarios_per_shard,
    )
    blobs = [s.SerializeToString(deterministic=True) for s in shards]
    validate_submission([parse_shard(b) for b in blobs], required)
    names = shard_names(p.name[: -len(".tar.gz")], len(blobs))
    _write_tar_gz(p, list(zip(names, blobs)))
    return SubmissionSummary(
        path=p,
        num_scenarios=sum(len(s.scenario_predictions) for s in shards),
        num_objects=prepared.num_targets,
        num_shards=len(blobs),
        shard_names=tuple(names),
        bytes_uncompressed=sum(len(b) for b in blobs),
        dropped_targets=dropped,
        truncated_modes=truncated,
    )


def parse_shard(data: bytes, where: str = "shard") -> Any:
    """A ``MotionChallengeSubmission`` from its serialized bytes."""
    msg = _pb().MotionChallengeSubmission()
    try:
        msg.ParseFromString(data)
    except Exception as exc:  # google.protobuf.message.DecodeError
        raise DataError(f"{where}: not a MotionChallengeSubmission ({exc})") from None
    return msg


def read_submission(path: str | Path) -> list[Any]:
    """The shards of a submission ``.tar.gz`` (in name order) or of a single ``.binproto``."""
    p = Path(path)
    if not p.is_file():
        raise DataError(f"{p}: submission file not found")
    if not p.name.endswith((".tar.gz", ".tgz")):
        return [parse_shard(p.read_bytes(), str(p))]
    try:
        with tarfile.open(p, mode="r:gz") as tar:
            members = sorted((m for m in tar.getmembers() if m.isfile()), key=lambda m: m.name)
            out = []
            for m in members:
                fh = tar.extractfile(m)
                assert fh is not None
                out.append(parse_shard(fh.read(), f"{p}: {m.name}"))
    except (tarfile.TarError, OSError, EOFError) as exc:
        raise DataError(f"{p}: not a readable .tar.gz ({exc})") from None
    if not out:
        raise DataError(f"{p}: the archive holds no shards")
    return out


def submission_to_arrays(messages: Sequence[Any]) -> dict[str, np.ndarray]:
    """The objects of parsed shards as arrays (for tests and inspection).

    Returns:
        ``scenario_ids`` (N,), ``object_ids`` (N,) int64, ``points_xy`` (N, K, 16, 2) float32 and
        ``confidences`` (N, K) float32, K the largest trajectory count (padded with NaN).
    """
    sids: list[str] = []
    oids: list[int] = []
    pts: list[list[tuple[Sequence[float], Sequence[float]]]] = []
    confs: list[list[float]] = []
    for msg in messages:
        for sp in msg.scenario_predictions:
            for obj in sp.single_predictions.predictions:
                sids.append(sp.scenario_id)
                oids.append(int(obj.object_id))
                pts.append(
                    [(t.trajectory.center_x, t.trajectory.center_y) for t in obj.trajectories]
                )
                confs.append([t.confidence for t in obj.trajectories])
    n = len(oids)
    k = max((len(c) for c in confs), default=0)
    points = np.full((n, k, NUM_SUBMISSION_STEPS, 2), np.nan, np.float32)
    conf = np.full((n, k), np.nan, np.float32)
    for i in range(n):
        for j, (x, y) in enumerate(pts[i]):
            points[i, j, : len(x), 0] = x[:NUM_SUBMISSION_STEPS]
            points[i, j, : len(y), 1] = y[:NUM_SUBMISSION_STEPS]
        conf[i, : len(confs[i])] = confs[i]
    return {
        "scenario_ids": np.asarray(sids, dtype=str),
        "object_ids": np.asarray(oids, np.int64),
        "points_xy": points,
        "confidences": conf,
    }
