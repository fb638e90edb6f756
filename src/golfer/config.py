"""Strict conversion between frozen config dataclasses, plain dicts, YAML and ``key=value``.

All configs of golfer are frozen dataclasses with defaults whose ``__post_init__`` checks values
and cross-field rules (raising :class:`~golfer.errors.ConfigError`). This module is the only place
that turns untrusted mappings into them: unknown keys are errors naming the full dotted key, and
values are checked against the field's annotated type.
"""

from __future__ import annotations

import dataclasses
import difflib
import types
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import yaml

from golfer.constants import SPLITS
from golfer.errors import ConfigError

T = TypeVar("T")


def _type_hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _coerce(value: Any, tp: Any, key: str) -> Any:
    """Check ``value`` against annotation ``tp``, converting lists to tuples and dicts to dataclasses."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{key}: expected a mapping, got {type(value).__name__}")
        return from_dict(tp, value, _prefix=key + ".")
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(value, arg, key)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if errors else f"{key}: bad value {value!r}")
    if origin is typing.Literal:
        allowed = typing.get_args(tp)
        if value not in allowed:
            raise ConfigError(f"{key}: expected one of {list(allowed)}, got {value!r}")
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, Sequence) or isinstance(value, str):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{key}: expected {len(args)} items, got {len(value)}")
        return tuple(_coerce(v, a, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}")
        return value
    if isinstance(tp, type) and issubclass(tp, Path):
        return Path(value)
    if isinstance(tp, type) and not isinstance(value, tp):
        raise ConfigError(f"{key}: expected {tp.__name__}, got {value!r}")
    return value


def from_dict(cls: type[T], data: Mapping[str, Any], *, _prefix: str = "") -> T:
    """Build config dataclass ``cls`` from a (nested) mapping.

    Missing keys take their defaults; unknown keys and values of the wrong type raise
    :class:`ConfigError` naming the dotted key (e.g. ``model.hidden_dim``).
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    hints = _type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        key = str(unknown[0])
        hint = suggest_key(cls, key)
        raise ConfigError(
            f"unknown config key {_prefix}{key}"
            + (f"; did you mean {_prefix}{hint}?" if hint else "")
            + f" (known: {', '.join(sorted(fields))})"
        )
    kwargs = {name: _coerce(value, hints[name], _prefix + name) for name, value in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        if _prefix and not str(exc).startswith(_prefix):
            raise ConfigError(f"{_prefix}{exc}") from None
        raise


def _dotted_keys(cls: type, prefix: str = "") -> list[str]:
    """Every dotted key of config dataclass ``cls``, sections included (``train``, ``train.lr``)."""
    keys: list[str] = []
    hints = _type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        keys.append(prefix + f.name)
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp) and isinstance(tp, type):
            keys.extend(_dotted_keys(tp, prefix + f.name + "."))
    return keys


def suggest_key(cls: type, key: str) -> str | None:
    """The dotted key of ``cls`` that an unknown ``key`` most likely meant, or ``None``.

    A key that exists one section down is named with its section (``max_steps`` ->
    ``train.max_steps``); otherwise the closest spelling (``lrr`` -> ``lr``).
    """
    keys = _dotted_keys(cls)
    nested = [k for k in keys if k.rsplit(".", 1)[-1] == key and "." in k]
    if len(nested) == 1:
        return nested[0]
    if nested:
        return " or ".join(nested)
    close = difflib.get_close_matches(key, keys, n=1, cutoff=0.6)
    if close:
        return close[0]
    leaves = {k.rsplit(".", 1)[-1]: k for k in keys if "." in k}
    close = difflib.get_close_matches(key, list(leaves), n=1, cutoff=0.75)
    return leaves[close[0]] if close else None


def to_dict(config: Any) -> dict[str, Any]:
    """Plain nested dict (tuples become lists) of a config dataclass, for YAML, JSON and checkpoints."""

    def plain(value: Any) -> Any:
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if isinstance(value, (tuple, list)):
            return [plain(v) for v in value]
        if isinstance(value, Path):
            return str(value)
        return value

    result = plain(config)
    assert isinstance(result, dict)
    return result


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``"a.b=value"`` into ``(["a", "b"], value)``; the value is parsed as YAML."""
    if "=" not in text:
        raise ConfigError(f"override {text!r} is not of the form key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError(f"override {text!r} has an empty key")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        raise ConfigError(f"override {key}: cannot parse value {raw!r}: {exc}") from None
    return key.split("."), value


def merge_overrides(data: dict[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """Apply ``key=value`` overrides to a nested dict (a copy); keys are checked by :func:`from_dict`."""
    result: dict[str, Any] = _deep_copy(data)
    for text in overrides:
        path, value = parse_override(text)
        node = result
        for part in path[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ConfigError(f"override {text!r}: {part} is not a section")
            node = child
        node[path[-1]] = value
    return result


def _deep_copy(data: Mapping[str, Any]) -> dict[str, Any]:
    return {k: _deep_copy(v) if isinstance(v, Mapping) else v for k, v in data.items()}


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping. An empty file is an error: it would silently mean the defaults."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read config: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{p}: not a YAML text file (byte {exc.start} is not UTF-8 text)"
        ) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{p}: invalid YAML: {exc}") from None
    if data is None:
        raise ConfigError(
            f"{p}: the config file is empty (no settings); write a mapping, or leave the option "
            "out to use the defaults"
        )
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: top level must be a mapping")
    return data


def dump_yaml(config: Any) -> str:
    """YAML text of a config dataclass, loadable back with :func:`load_yaml` + :func:`from_dict`."""
    return yaml.safe_dump(to_dict(config), sort_keys=False)


def config_differences(a: Any, b: Any, prefix: str = "") -> dict[str, tuple[Any, Any]]:
    """Dotted key -> (value in ``a``, value in ``b``) for each field that differs between two
    config dataclasses of one type, nested ones field by field."""
    out: dict[str, tuple[Any, Any]] = {}
    for f in dataclasses.fields(a):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if dataclasses.is_dataclass(va) and dataclasses.is_dataclass(vb):
            out.update(config_differences(va, vb, f"{prefix}{f.name}."))
        elif va != vb:
            out[f"{prefix}{f.name}"] = (va, vb)
    return out


def describe_differences(a: Any, b: Any) -> list[str]:
    """``"key: value in a != value in b"`` for each of :func:`config_differences`."""
    return [f"{key}: {va!r} != {vb!r}" for key, (va, vb) in config_differences(a, b).items()]


def changed_keys(a: Any, b: Any, prefix: str = "") -> list[str]:
    """The dotted keys of :func:`config_differences`."""
    return list(config_differences(a, b, prefix))


def check_split(split: str) -> str:
    """``split`` if it names a dataset split (:data:`~golfer.constants.SPLITS`), else ConfigError."""
    check(split in SPLITS, f"split must be one of {', '.join(SPLITS)}, got {split!r}")
    return split


DEVICES = ("auto", "cpu", "cuda")
"""What ``--device`` accepts: ``auto`` is CUDA where a CUDA device is available, else the CPU."""


def resolve_device(device: str) -> str:
    """The torch device that ``device`` (one of :data:`DEVICES`, or ``cuda:N``) names here.

    Raises:
        ConfigError: an unknown device, or CUDA where none is available.
    """
    cuda = device == "cuda" or device.startswith("cuda:")
    check(cuda or device in DEVICES, f"device: expected auto, cpu or cuda, got {device!r}")
    if device == "cpu":
        return device
    import torch  # deferred: the rest of the config helpers need no torch

    available = torch.cuda.is_available()
    check(available or not cuda, f"device {device}: no CUDA device is available")
    if device == "auto":
        return "cuda" if available else "cpu"
    return device


def check(condition: bool, message: str) -> None:
    """Raise :class:`ConfigError` with ``message`` unless ``condition`` holds (for ``__post_init__``)."""
    if not condition:
        raise ConfigError(message)
