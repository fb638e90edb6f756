"""ModelConfig: every hyperparameter of the Golfer network, with named presets.

One frozen dataclass is the single source of truth for the architecture, the output heads and the
masked goal conditioning; checkpoints store it (via :func:`golfer.config.to_dict`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

from golfer.config import check
from golfer.constants import NUM_FUTURE_STEPS
from golfer.errors import ConfigError

MixKind = Literal["max", "mean", "attention"]
MatchKind = Literal["concat", "product", "matmul"]
NormKind = Literal["layer", "batch"]
ActivationKind = Literal["relu", "gelu", "silu"]
GoalMaskUnit = Literal["state", "sample"]
AnchorKind = Literal["none", "constant_velocity"]
LikelihoodKind = Literal["gaussian", "laplace"]
AssignmentKind = Literal["ade", "fde"]


@dataclass(frozen=True)
class ModelConfig:
    """Architecture of :class:`~golfer.model.golfer.GolferModel`.

    Attributes:
        hidden_dim: width D of every token and latent.
        num_heads: heads of every MnM block (D must divide into them).
        mlp_ratio: hidden width of the MLPs inside the blocks, as a multiple of D.
        agent_layers: stacked feature-extractor blocks over an agent's history tokens.
        road_layers: stacked feature-extractor blocks over a polyline's point tokens.
        interaction_layers: stacked ego-interaction blocks (pl2a and a2a each).
        mix: Mix of the feature extractors' blocks, and of the interaction's unless
            ``interaction_mix`` is set; ``"attention"`` (with both matches ``"matmul"``) turns
            the network into the attention baseline.
        interaction_mix: Mix of the ego-interaction blocks (``None``: ``mix``); with ``mix``
            this puts attention in the extractors only or in the interaction only.
        extractor_match: Match of the feature extractors (the paper: concat with the context).
        interaction_match: Match of the ego interaction (the paper: element-wise product with f_E).
        norm: Norm of every block (BatchNorm counts valid tokens only).
        match_normalized: Match reads the normalised tokens and context (pre-norm style) instead
            of the raw ones the paper's equations use (``S = Match(C, X) + X``); the pooling
            blocks only (attention always reads ``Norm(X)``, as a pre-norm transformer does).
        activation: activation of every MLP.
        num_modes: K decoder branches (trajectories per target).
        num_future_steps: T predicted steps (80 at 10 Hz).
        decoder_hidden_dim: hidden width of each decoder branch.
        position_scale_m: agent and road point positions are divided by this before the first
            layer (1: raw metres; about the scene radius / 3 brings them to order 1).
        velocity_scale_mps: agent velocities are divided by this before the first layer.
        step_unit_m: the decoder regresses per-step displacements in units of this many metres
            and the means are their running sum, so unit-size outputs of a fresh network already
            span a typical 8 s motion and a constant output is a constant velocity.
        trajectory_anchor: ``"constant_velocity"``: the means are offsets from the target's
            constant-velocity extrapolation (a fresh network predicts the baseline); ``"none"``:
            the decoder's displacements alone.
        anchor_velocity_steps: the constant-velocity anchor moves at the mean of the target's
            velocities over its last this many valid history steps (1: the current velocity;
            more average out measurement noise, at a lag on accelerating agents).
        initial_scale_m: the decoder's scale biases start where the standard deviations are
            about this (None: the default initialisation, about 0.74 m).
        likelihood: the per-step distribution of each mode, and so the NLL of the loss.
            ``"gaussian"``: bivariate Gaussians (scales are standard deviations, with a
            correlation). ``"laplace"``: independent Laplace distributions along x and y (scales
            are the Laplace scales b, the correlation is 0): the NLL grows linearly, not
            quadratically, with the error, so one sample far from every mode cannot dominate a
            batch's loss late in training, when the scales are small.
        mode_assignment: which mode the loss trains on each sample (winner takes all):
            ``"ade"``, the smallest mean distance over the supervised steps; ``"fde"``, the
            smallest distance at the last supervised step (modes then spread over endpoints,
            which is what the miss rate and mAP count).
        min_scale_m, max_scale_m: bounds of the scales.
        max_correlation: |rho| bound of the Gaussian correlation.
        goal_enabled: masked goal conditioning in training (off: always fully masked).
        goal_mask_unit: how the paper's "85% mask ... at most one unmasked state" is read.
            ``"state"``: every valid future state is masked with probability
            ``goal_mask_ratio``, then at most ``goal_max_visible`` of the unmasked ones stay
            visible (with ~70 valid steps practically every sample shows a state, so training
            almost never sees the fully masked case of inference). ``"sample"``: a sample is
            fully masked with probability ``goal_mask_ratio`` (the prediction task itself),
            otherwise ``goal_max_visible`` valid states chosen uniformly stay visible. The
            default, chosen by the quality benchmark (docs/quality.md).
        goal_mask_ratio: probability that a valid future state (``"state"``) or a whole sample
            (``"sample"``) is masked.
        goal_max_visible: cap on unmasked future states per sample.
        goal_join_agents_prob: probability that the goal joins the agent set (else the road set).
    """

    hidden_dim: int = 128
    num_heads: int = 4
    mlp_ratio: int = 2
    agent_layers: int = 3
    road_layers: int = 3
    interaction_layers: int = 2
    mix: MixKind = "max"
    interaction_mix: MixKind | None = None
    extractor_match: MatchKind = "concat"
    interaction_match: MatchKind = "product"
    norm: NormKind = "layer"
    match_normalized: bool = False
    activation: ActivationKind = "relu"
    num_modes: int = 6
    num_future_steps: int = NUM_FUTURE_STEPS
    decoder_hidden_dim: int = 256
    position_scale_m: float = 1.0
    velocity_scale_mps: float = 1.0
    step_unit_m: float = 0.5
    trajectory_anchor: AnchorKind = "none"
    anchor_velocity_steps: int = 1
    initial_scale_m: float | None = None
    likelihood: LikelihoodKind = "gaussian"
    mode_assignment: AssignmentKind = "ade"
    min_scale_m: float = 0.05
    max_scale_m: float = 200.0
    max_correlation: float = 0.99
    goal_enabled: bool = True
    goal_mask_unit: GoalMaskUnit = "sample"
    goal_mask_ratio: float = 0.85
    goal_max_visible: int = 1
    goal_join_agents_prob: float = 0.5

    def __post_init__(self) -> None:
        self._check_architecture()
        self._check_decoder()
        self._check_goal_conditioning()

    def _check_architecture(self) -> None:
        check(self.hidden_dim > 0, f"model.hidden_dim must be positive, got {self.hidden_dim}")
        check(self.num_heads > 0, f"model.num_heads must be positive, got {self.num_heads}")
        check(
            self.hidden_dim % self.num_heads == 0,
            f"model.hidden_dim ({self.hidden_dim}) must be divisible by model.num_heads ({self.num_heads})",
        )
        check(self.mlp_ratio > 0, f"model.mlp_ratio must be positive, got {self.mlp_ratio}")
        for name in ("agent_layers", "road_layers", "interaction_layers"):
            value = getattr(self, name)
            check(value >= 1, f"model.{name} must be at least 1, got {value}")
        for name in ("mix", "interaction_mix"):
            mix = getattr(self, name)
            check(
                mix in ("max", "mean", "attention") or (name != "mix" and mix is None),
                f"model.{name}: unknown {mix!r}",
            )
        check(self.norm in ("layer", "batch"), f"model.norm: unknown {self.norm!r}")
        check(
            self.activation in ("relu", "gelu", "silu"),
            f"model.activation: unknown {self.activation!r}",
        )
        for name, mix_name in (
            ("extractor_match", "mix"),
            ("interaction_match", "interaction_mix" if self.interaction_mix else "mix"),
        ):
            match, mix = getattr(self, name), getattr(self, mix_name)
            check(match in ("concat", "product", "matmul"), f"model.{name}: unknown {match!r}")
            # Attention is one operator: its Mix (softmax(QK^T)) only makes sense with its Match
            # (the matmul with the values), and the matmul has no pooled context to work on.
            check(
                (mix == "attention") == (match == "matmul"),
                f"model.{name}={match!r} does not fit model.{mix_name}={mix!r} "
                "(mix 'attention' goes with match 'matmul', and only with it)",
            )

    def _check_decoder(self) -> None:
        check(self.num_modes >= 1, f"model.num_modes must be at least 1, got {self.num_modes}")
        check(
            self.num_future_steps >= 1,
            f"model.num_future_steps must be at least 1, got {self.num_future_steps}",
        )
        check(
            self.decoder_hidden_dim > 0,
            f"model.decoder_hidden_dim must be positive, got {self.decoder_hidden_dim}",
        )
        check(
            self.position_scale_m > 0 and self.velocity_scale_mps > 0,
            "model.position_scale_m and model.velocity_scale_mps must be positive",
        )
        check(
            self.trajectory_anchor in ("none", "constant_velocity"),
            f"model.trajectory_anchor: unknown {self.trajectory_anchor!r}",
        )
        check(
            self.likelihood in ("gaussian", "laplace"),
            f"model.likelihood: unknown {self.likelihood!r} (known: gaussian, laplace)",
        )
        check(
            self.mode_assignment in ("ade", "fde"),
            f"model.mode_assignment: unknown {self.mode_assignment!r} (known: ade, fde)",
        )
        check(
            self.anchor_velocity_steps >= 1,
            f"model.anchor_velocity_steps must be at least 1, got {self.anchor_velocity_steps}",
        )
        check(self.step_unit_m > 0, f"model.step_unit_m must be positive, got {self.step_unit_m}")
        check(
            0.0 < self.min_scale_m < self.max_scale_m,
            f"model: need 0 < min_scale_m < max_scale_m, got {self.min_scale_m}, {self.max_scale_m}",
        )
        check(
            self.initial_scale_m is None
            or self.min_scale_m < self.initial_scale_m < self.max_scale_m,
            "model.initial_scale_m must lie between min_scale_m and max_scale_m",
        )
        check(
            0.0 < self.max_correlation < 1.0,
            f"model.max_correlation must lie in (0, 1), got {self.max_correlation}",
        )

    def _check_goal_conditioning(self) -> None:
        check(
            self.goal_mask_unit in ("state", "sample"),
            f"model.goal_mask_unit: unknown {self.goal_mask_unit!r} (known: state, sample)",
        )
        check(
            0.0 <= self.goal_mask_ratio <= 1.0,
            f"model.goal_mask_ratio must lie in [0, 1], got {self.goal_mask_ratio}",
        )
        check(
            0 <= self.goal_max_visible <= self.num_future_steps,
            f"model.goal_max_visible must lie in [0, num_future_steps], got {self.goal_max_visible}",
        )
        check(
            0.0 <= self.goal_join_agents_prob <= 1.0,
            f"model.goal_join_agents_prob must lie in [0, 1], got {self.goal_join_agents_prob}",
        )

    @property
    def mix_of_interaction(self) -> MixKind:
        """The Mix of the ego-interaction blocks."""
        return self.mix if self.interaction_mix is None else self.interaction_mix

    @property
    def is_attention(self) -> bool:
        """True for the attention baseline (Mix = attention everywhere)."""
        return self.mix == "attention" and self.mix_of_interaction == "attention"


_SMALL: dict[str, Any] = {
    "hidden_dim": 32,
    "num_heads": 2,
    "agent_layers": 2,
    "road_layers": 2,
    "interaction_layers": 1,
    "decoder_hidden_dim": 64,
}
_ATTENTION: dict[str, Any] = {
    "mix": "attention",
    "extractor_match": "matmul",
    "interaction_match": "matmul",
}

PRESETS: dict[str, ModelConfig] = {
    "small": ModelConfig(**_SMALL),
    "base": ModelConfig(),
    "small_attention": ModelConfig(**_SMALL, **_ATTENTION),
    "base_attention": ModelConfig(**_ATTENTION),
    "small_attention_extractors": ModelConfig(
        **_SMALL, mix="attention", extractor_match="matmul", interaction_mix="max"
    ),
    "small_attention_interaction": ModelConfig(
        **_SMALL, interaction_mix="attention", interaction_match="matmul"
    ),
}
"""Named configurations: ``small`` trains in minutes on 2 CPU cores (tests, demo), ``base`` is the
real model; ``*_attention`` is the attention baseline at the same width and depth;
``small_attention_extractors`` / ``small_attention_interaction`` have attention in one stage only."""


def model_preset(name: str, **overrides: Any) -> ModelConfig:
    """The preset ``name`` (see :data:`PRESETS`), with optional field overrides."""
    if name not in PRESETS:
        raise ConfigError(f"unknown model preset {name!r} (known: {', '.join(PRESETS)})")
    config = PRESETS[name]
    if overrides:
        unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(ModelConfig)})
        if unknown:
            raise ConfigError(f"unknown model config key {unknown[0]!r}")
        config = dataclasses.replace(config, **overrides)
    return config
