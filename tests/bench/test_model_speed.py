"""The model speed benchmark's profile categories (bench/model_speed.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

import model_speed


@pytest.mark.parametrize(
    ("name", "category"),
    [
        ("aten::addmm", "linear"),
        ("aten::mm", "linear"),
        ("aten::bmm", "linear"),
        ("AddmmBackward0", "linear"),
        ("aten::_softmax", "attention_softmax"),
        ("aten::_softmax_backward_data", "attention_softmax"),
        ("aten::native_layer_norm_backward", "norm"),
        ("aten::max", "reductions"),
        ("aten::sum", "reductions"),
        ("aten::masked_fill_", "elementwise"),
        ("aten::where", "elementwise"),
        ("aten::copy_", "elementwise"),
        ("aten::view", "other"),
    ],
)
def test_op_category(name: str, category: str) -> None:
    assert model_speed.op_category(name) == category
