"""Strict config conversion: defaults, unknown keys, types, overrides, YAML round trip."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import pytest

from golfer.config import (
    check,
    dump_yaml,
    from_dict,
    load_yaml,
    merge_overrides,
    parse_override,
    resolve_device,
    to_dict,
)
from golfer.errors import ConfigError


@dataclass(frozen=True)
class Inner:
    width: int = 8
    rate: float = 0.5
    mode: Literal["max", "mean"] = "max"

    def __post_init__(self) -> None:
        check(self.width > 0, "width must be positive")


@dataclass(frozen=True)
class Outer:
    name: str = "x"
    inner: Inner = field(default_factory=Inner)
    sizes: tuple[int, ...] = (1, 2)
    path: str | None = None
    pair: tuple[float, int] = (0.5, 1)


def test_defaults_and_nested() -> None:
    cfg = from_dict(Outer, {"inner": {"width": 3}, "sizes": [4, 5, 6]})
    assert cfg == Outer(inner=Inner(width=3), sizes=(4, 5, 6))


def test_unknown_key_names_full_path() -> None:
    with pytest.raises(ConfigError, match=r"inner\.widht"):
        from_dict(Outer, {"inner": {"widht": 3}})


def test_wrong_type_names_key() -> None:
    with pytest.raises(ConfigError, match=r"inner\.width: expected an integer"):
        from_dict(Outer, {"inner": {"width": "big"}})
    with pytest.raises(ConfigError, match=r"inner\.width: expected an integer"):
        from_dict(Outer, {"inner": {"width": True}})
    with pytest.raises(ConfigError, match=r"inner\.mode: expected one of"):
        from_dict(Outer, {"inner": {"mode": "min"}})


def test_post_init_errors_are_prefixed() -> None:
    with pytest.raises(ConfigError, match=r"inner\.width must be positive"):
        from_dict(Outer, {"inner": {"width": 0}})


def test_fixed_length_tuple() -> None:
    assert from_dict(Outer, {"pair": [2, 3]}).pair == (2.0, 3)
    with pytest.raises(ConfigError, match=r"pair\[1\]: expected an integer"):
        from_dict(Outer, {"pair": [2, 3.5]})
    with pytest.raises(ConfigError, match="expected 2 items"):
        from_dict(Outer, {"pair": [1]})


def test_int_accepted_for_float_and_optional() -> None:
    cfg = from_dict(Outer, {"inner": {"rate": 1}, "path": None})
    assert cfg.inner.rate == 1.0 and isinstance(cfg.inner.rate, float)
    assert from_dict(Outer, {"path": "a"}).path == "a"


def test_overrides_parse_yaml_values() -> None:
    assert parse_override("a.b=3") == (["a", "b"], 3)
    assert parse_override("a=[1, 2]") == (["a"], [1, 2])
    data = merge_overrides({"inner": {"width": 2}}, ["inner.width=7", "name=y"])
    assert from_dict(Outer, data) == Outer(name="y", inner=Inner(width=7))
    with pytest.raises(ConfigError, match="key=value"):
        parse_override("novalue")


def test_yaml_round_trip(tmp_path: Path) -> None:
    cfg = Outer(name="z", inner=Inner(width=5, mode="mean"), sizes=(9,))
    path = tmp_path / "c.yaml"
    path.write_text(dump_yaml(cfg))
    assert from_dict(Outer, load_yaml(path)) == cfg
    assert to_dict(cfg)["sizes"] == [9]


def test_load_yaml_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_yaml(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_yaml(bad)


def test_unknown_key_suggests_the_key_meant() -> None:
    # A key of a section given at the top level names its section (issue 15, point 8).
    with pytest.raises(ConfigError, match=r"unknown config key width; did you mean inner\.width\?"):
        from_dict(Outer, {"width": 3})
    # A misspelling names the closest key, with its full path.
    with pytest.raises(ConfigError, match=r"inner\.widht; did you mean inner\.width\?"):
        from_dict(Outer, {"inner": {"widht": 3}})
    with pytest.raises(ConfigError) as info:
        from_dict(Outer, {"zzz": 3})
    assert "did you mean" not in str(info.value)


def test_resolve_device() -> None:
    import torch

    assert resolve_device("cpu") == "cpu"
    assert resolve_device("auto") == ("cuda" if torch.cuda.is_available() else "cpu")
    with pytest.raises(ConfigError, match="expected auto, cpu or cuda, got 'tpu'"):
        resolve_device("tpu")
    if not torch.cuda.is_available():
        for device in ("cuda", "cuda:1"):
            with pytest.raises(ConfigError, match="no CUDA device"):
                resolve_device(device)
