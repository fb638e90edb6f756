from __future__ import annotations

import pytest

from golfer.config import from_dict, to_dict
from golfer.errors import ConfigError
from golfer.model import PRESETS, GolferModel, ModelConfig, count_parameters, model_preset


def test_defaults_are_the_paper_settings() -> None:
    config = ModelConfig()
    assert config.mix == "max"
    assert config.extractor_match == "concat"
    assert config.interaction_match == "product"
    assert config.num_modes == 6
    assert config.num_future_steps == 80
    assert config.goal_mask_ratio == 0.85
    assert config.goal_max_visible == 1


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"hidden_dim": 30, "num_heads": 4}, "divisible"),
        ({"mix": "attention"}, "matmul"),
        ({"extractor_match": "matmul"}, "does not fit"),
        ({"min_scale_m": 0.0}, "min_scale_m"),
        ({"max_correlation": 1.0}, "max_correlation"),
        ({"goal_mask_ratio": 1.5}, "goal_mask_ratio"),
        ({"goal_max_visible": 81}, "goal_max_visible"),
        ({"agent_layers": 0}, "agent_layers"),
        ({"interaction_mix": "attention"}, "interaction_mix"),
        ({"interaction_mix": "softmax"}, "interaction_mix"),
    ],
)
def test_cross_field_checks(overrides: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        ModelConfig(**overrides)  # type: ignore[arg-type]


def test_presets_round_trip_and_unknown_names() -> None:
    for name, config in PRESETS.items():
        assert model_preset(name) == config
        assert from_dict(ModelConfig, to_dict(config)) == config
    with pytest.raises(ConfigError, match="unknown model preset"):
        model_preset("huge")
    with pytest.raises(ConfigError, match="unknown model config key"):
        model_preset("small", width=3)
    assert model_preset("small", num_modes=12).num_modes == 12


def test_attention_baseline_has_equal_width_and_depth() -> None:
    for size in ("small", "base"):
        pool, attention = PRESETS[size], PRESETS[f"{size}_attention"]
        assert attention.is_attention and not pool.is_attention
        for field in (
            "hidden_dim",
            "num_heads",
            "agent_layers",
            "road_layers",
            "interaction_layers",
        ):
            assert getattr(pool, field) == getattr(attention, field)


def test_attention_in_one_stage_only() -> None:
    from golfer.model.mnm import MultiHeadAttention

    def attention_in(module: object) -> bool:
        return any(isinstance(m, MultiHeadAttention) for m in module.modules())  # type: ignore[attr-defined]

    for name, extractors, interaction in (
        ("small", False, False),
        ("small_attention", True, True),
        ("small_attention_extractors", True, False),
        ("small_attention_interaction", False, True),
    ):
        encoder = GolferModel(model_preset(name)).encoder
        assert attention_in(encoder.agent_encoder) == extractors, name
        assert attention_in(encoder.road_encoder) == extractors, name
        assert attention_in(encoder.pl2a) == interaction, name
        assert attention_in(encoder.a2a) == interaction, name
        assert model_preset(name).is_attention == (extractors and interaction), name


def test_parameter_counts_grow_with_the_preset() -> None:
    small = count_parameters(GolferModel(model_preset("small")))
    base = count_parameters(GolferModel(model_preset("base")))
    assert 0 < small < base
