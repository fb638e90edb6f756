"""Checkpoints: atomic writes, loading without arbitrary unpickling, exact resumption.

A checkpoint is one ``torch.save`` file holding only tensors and plain Python values, so that it
loads with ``torch.load(weights_only=True)``: no object of the file can run code on load.

=====================  =========================================================================
key                    content
=====================  =========================================================================
``format``             ``"golfer-checkpoint"``
``version``            :data:`CHECKPOINT_VERSION`
``config``             the full :class:`~golfer.experiment.config.ExperimentConfig` as a plain dict
``step``               optimizer steps done
``model``              model ``state_dict``: the weights predictions use (with
                       ``train.ema_decay`` the exponential moving average of the training weights)
``train_weights``      with ``train.ema_decay`` only: the optimizer's own weights (for resumption)
``optimizer``          optimizer ``state_dict``
``scheduler``          LR scheduler ``state_dict``
``scaler``             fp16 gradient scaler ``state_dict``
``rng``                torch / numpy / python / CUDA generator states as tensors and ints
``metrics``            latest validation summary (``soft_map``, ...) and ``best_soft_map``
``world_size``         processes of the run that wrote it
``data``               data-order position: seed, epoch, batch in epoch, batches per epoch,
                       samples (a check on resume; the position itself follows from ``step``)
``sha256``             content hash of every other entry (:func:`content_digest`), checked on
                       every read: a flipped bit anywhere in a tensor or value is an error
=====================  =========================================================================

Version 1 checkpoints (before the content hash) are still read, with a warning that they cannot
be verified.

The data order needs no generator state: the sampler's permutation is a function of (seed, epoch)
and the position in the epoch follows from ``step``.
"""

from __future__ import annotations

import hashlib
import logging
import pickle
import random
import struct
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from golfer.atomic import atomic_open
from golfer.config import changed_keys, from_dict
from golfer.errors import CheckpointError, ConfigError
from golfer.experiment.config import ExperimentConfig
from golfer.model import GolferModel

CHECKPOINT_FORMAT = "golfer-checkpoint"
CHECKPOINT_VERSION = 2
"""2: with the ``sha256`` content hash; 1 (still read, unverified): without."""
DIGEST_KEY = "sha256"

log = logging.getLogger(__name__)
LAST_NAME = "last.pt"
BEST_NAME = "best.pt"


@dataclass(frozen=True, eq=False)
class LoadedCheckpoint:
    """A model rebuilt from a checkpoint, in eval mode on the requested device.

    Attributes:
        path: the checkpoint file.
        config: the experiment config the model was trained with (its ``features`` section is
            the feature pipeline the model expects).
        model: the model with the checkpoint's weights.
        step: optimizer steps done when it was written.
        metrics: latest validation summary stored with it (may be empty).
        state: the raw checkpoint mapping (optimizer, scheduler, RNG ...), for resumption.
    """

    path: Path
    config: ExperimentConfig
    model: GolferModel
    step: int
    metrics: dict[str, float] = field(default_factory=dict)
    state: dict[str, Any] = field(default_factory=dict, repr=False)


def checkpoint_dir(run_dir: str | Path) -> Path:
    return Path(run_dir) / "checkpoints"


def resolve_checkpoint_path(path: str | Path) -> Path:
    """A checkpoint file, or for a run directory its ``best.pt`` (else ``last.pt``)."""
    p = Path(path)
    if p.is_dir():
        for name in (BEST_NAME, LAST_NAME):
            for candidate in (checkpoint_dir(p) / name, p / name):
                if candidate.is_file():
                    return candidate
        raise CheckpointError(
            f"{p}: no checkpoint in this directory (expected checkpoints/{LAST_NAME})"
        )
    if not p.is_file():
        raise CheckpointError(f"{p}: checkpoint not found")
    return p


# --- RNG states as plain values -------------------------------------------------------------


def capture_rng_state() -> dict[str, Any]:
    """Generator states of torch, numpy, python and CUDA, as tensors / ints (weights_only-safe)."""
    # The legacy global generator is the one third-party code draws from; it is what to restore.
    np_state: dict[str, Any] = np.random.get_state(legacy=False)  # noqa: NPY002
    version, py_state, gauss = random.getstate()
    state: dict[str, Any] = {
        "torch": torch.get_rng_state(),
        "numpy": {
            "keys": torch.from_numpy(np.asarray(np_state["state"]["key"], dtype=np.int64)),
            "pos": int(np_state["state"]["pos"]),
            "has_gauss": int(np_state["has_gauss"]),
            "cached_gaussian": float(np_state["gauss"]),
        },
        "python": {"version": int(version), "state": [int(v) for v in py_state], "gauss": gauss},
    }
    if torch.cuda.is_available():
        state["cuda"] = [s.cpu() for s in torch.cuda.get_rng_state_all()]
    return state


def restore_rng_state(state: dict[str, Any]) -> None:
    """Inverse of :func:`capture_rng_state`."""
    torch.set_rng_state(state["torch"].cpu())
    n = state["numpy"]
    np.random.set_state(  # noqa: NPY002
        (
            "MT19937",
            n["keys"].numpy().astype(np.uint32),
            n["pos"],
            n["has_gauss"],
            n["cached_gaussian"],
        )
    )
    p = state["python"]
    random.setstate((p["version"], tuple(p["state"]), p["gauss"]))
    if (
        "cuda" in state
        and torch.cuda.is_available()
        and len(state["cuda"]) == torch.cuda.device_count()
    ):
        torch.cuda.set_rng_state_all(state["cuda"])


# --- content hash ---------------------------------------------------------------------------


def _feed(h: Any, value: Any) -> None:
    """Hash ``value`` with its type and structure, so that no two different values collide."""
    if isinstance(value, torch.Tensor):
        t = value.detach().cpu().contiguous()
        h.update(f"T{t.dtype}{tuple(t.shape)}".encode())
        if t.numel():
            # A byte view covers every dtype (bool, bfloat16, ...) that numpy may lack.
            h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes())
    elif isinstance(value, dict):
        h.update(b"D%d" % len(value))
        for key in sorted(value, key=repr):
            _feed(h, key)
            _feed(h, value[key])
    elif isinstance(value, (list, tuple)):
        h.update(b"L" if isinstance(value, list) else b"U")
        h.update(b"%d" % len(value))
        for item in value:
            _feed(h, item)
    elif isinstance(value, bool) or value is None:
        h.update(f"B{value}".encode())
    elif isinstance(value, int):
        h.update(f"I{value}".encode())
    elif isinstance(value, float):
        h.update(b"F" + struct.pack("<d", value))
    elif isinstance(value, str):
        data = value.encode("utf-8", "surrogatepass")
        h.update(b"S%d:" % len(data) + data)
    elif isinstance(value, bytes):
        h.update(b"Y%d:" % len(value) + value)
    else:
        h.update(f"O{type(value).__name__}{value!r}".encode())


def content_digest(payload: dict[str, Any]) -> str:
    """SHA-256 of every entry of a checkpoint mapping but the digest itself (hex)."""
    h = hashlib.sha256()
    _feed(h, {k: v for k, v in payload.items() if k != DIGEST_KEY})
    return h.hexdigest()


# --- write / read ---------------------------------------------------------------------------


def save_checkpoint(path: str | Path, state: dict[str, Any]) -> Path:
    """Write ``state`` (see the module table; ``format``, ``version``, ``sha256`` added) atomically."""
    p = Path(path)
    payload = {"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, **state}
    payload[DIGEST_KEY] = content_digest(payload)
    with atomic_open(p, "wb") as fh:
        torch.save(payload, fh)
    return p


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The raw mapping of a checkpoint file (or run directory), loaded with ``weights_only=True``."""
    p = resolve_checkpoint_path(path)
    try:
        state = torch.load(p, map_location="cpu", weights_only=True)
    except (
        pickle.UnpicklingError,
        RuntimeError,
        EOFError,
        zipfile.BadZipFile,
        ValueError,
        OSError,
        # torch's restricted unpickler trips over damaged opcodes with these, too.
        IndexError,
        KeyError,
        TypeError,
        AttributeError,
        UnicodeDecodeError,
        struct.error,
        MemoryError,
        OverflowError,
    ) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise CheckpointError(
            f"{p}: cannot read checkpoint (corrupted, truncated or not a golfer checkpoint): {reason}"
        ) from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{p}: not a golfer checkpoint")
    version = state.get("version")
    if version == 1:
        log.warning("%s: a version 1 checkpoint has no content hash; its integrity is unchecked", p)
    elif version != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"{p}: checkpoint format version {version}, this golfer reads 1 and {CHECKPOINT_VERSION}"
        )
    else:
        stored = state.get(DIGEST_KEY)
        if not isinstance(stored, str) or stored != content_digest(state):
            raise CheckpointError(
                f"{p}: checkpoint content does not match its sha256 (the file is damaged); "
                "use another checkpoint (e.g. checkpoints/best.pt or an earlier copy)"
            )
    for key in ("config", "step", "model"):
        if key not in state:
            raise CheckpointError(f"{p}: checkpoint lacks {key!r}")
    if not isinstance(state["model"], dict) or not all(
        isinstance(v, torch.Tensor) for v in state["model"].values()
    ):
        raise CheckpointError(f"{p}: checkpoint 'model' is not a mapping of tensors")
    state["path"] = str(p)
    return state


def config_of(state: dict[str, Any]) -> ExperimentConfig:
    """The experiment config stored in a raw checkpoint mapping."""
    try:
        return from_dict(ExperimentConfig, state["config"])
    except ConfigError as exc:
        raise CheckpointError(
            f"{state.get('path', 'checkpoint')}: stored config is invalid: {exc}"
        ) from None


def load_model_weights(model: torch.nn.Module, state: dict[str, Any], key: str = "model") -> None:
    """Load ``state[key]`` strictly; a mismatch is a :class:`CheckpointError` saying what differs.

    ``key`` is ``"model"`` (the weights predictions use) or ``"train_weights"`` (the optimizer's
    weights of a run with a weight average, for resumption).
    """
    where = state.get("path", "checkpoint")
    weights = state[key]
    own = model.state_dict()
    missing = sorted(set(own) - set(weights))
    unexpected = sorted(set(weights) - set(own))
    shapes = [
        f"{k} {tuple(weights[k].shape)} vs {tuple(v.shape)}"
        for k, v in own.items()
        if k in weights and tuple(weights[k].shape) != tuple(v.shape)
    ]
    if missing or unexpected or shapes:
        parts = []
        if missing:
            parts.append(f"missing {len(missing)} tensors (e.g. {missing[0]})")
        if unexpected:
            parts.append(f"{len(unexpected)} unexpected tensors (e.g. {unexpected[0]})")
        if shapes:
            parts.append(f"{len(shapes)} shape mismatches (e.g. {shapes[0]})")
        raise CheckpointError(
            f"{where}: weights do not match the model config ({'; '.join(parts)}); "
            "the checkpoint belongs to another model configuration"
        )
    model.load_state_dict(weights, strict=True)


def load_checkpoint(
    path: str | Path,
    *,
    device: str | torch.device = "cpu",
    expected_config: ExperimentConfig | None = None,
) -> LoadedCheckpoint:
    """Rebuild the model of a checkpoint file (or of a run directory: best, else last).

    Raises:
        CheckpointError: the file is missing, corrupted, of another format version, or its weights
            do not fit its (or ``expected_config``'s) model configuration.
    """
    state = read_checkpoint(path)
    config = config_of(state)
    if expected_config is not None and expected_config.model != config.model:
        keys = ", ".join(changed_keys(expected_config.model, config.model))
        raise CheckpointError(
            f"{state['path']}: checkpoint is from another model config (differs in: {keys})"
        )
    model = GolferModel(config.model)
    load_model_weights(model, state)
    model.to(device).eval()
    metrics = state.get("metrics") or {}
    return LoadedCheckpoint(
        path=Path(state["path"]),
        config=config,
        model=model,
        step=int(state["step"]),
        metrics={k: float(v) for k, v in metrics.items() if isinstance(v, (int, float))},
        state=state,
    )
