"""Agent hyperparameters (SPEC sections 3-6) as typed config, from `config/agents/`.

Resolution order: `base.yaml` <- `<agent>.yaml` <- `<preset>.yaml` (`paper`, `medium` or `small`) <-
overrides. The paper's values are the defaults in `base.yaml`. What makes an agent is two keys
of its file: `world_model` (the decoder) and `exploration.kind` (the exploration reward).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from focus.config import (
    CONFIG_DIR,
    Bounds,
    NonNegativeFloat,
    NonNegativeInt,
    PositiveFloat,
    PositiveInt,
    UnitFloat,
    build,
    merge,
    read_yaml,
)
from focus.errors import ConfigError

AGENTS_DIR = CONFIG_DIR / "agents"
# The one list of agents (config/agents/<name>.yaml); the CLI, the analysis and the workflow
# (workflow/rules/common.smk) read it from here. Importing this module needs no torch.
AGENT_NAMES = ("focus", "dreamer", "p2e", "apt")
CONTROL = "random"  # explore stage only: uniform random actions, no config, no updates
PRESETS = ("paper", "medium", "small")


@dataclass(frozen=True)
class MLPConfig:
    layers: NonNegativeInt
    units: PositiveInt


@dataclass(frozen=True)
class EncoderConfig:
    cnn_depth: PositiveInt
    cnn_kernels: tuple[PositiveInt, ...]
    mlp: MLPConfig
    depth_range: tuple[float, float]  # metres; clipped, then scaled to [-0.5, 0.5]


@dataclass(frozen=True)
class RSSMConfig:
    deter: PositiveInt
    hidden: PositiveInt
    stoch: PositiveInt
    classes: PositiveInt


@dataclass(frozen=True)
class DecoderConfig:
    cnn_depth: PositiveInt
    cnn_kernels: tuple[PositiveInt, ...]


@dataclass(frozen=True)
class ObjectModelConfig:
    extractor: MLPConfig
    latent: PositiveInt
    decoder_depth: PositiveInt


@dataclass(frozen=True)
class LossScales:
    kl_rep: NonNegativeFloat
    kl_dyn: NonNegativeFloat
    free_nats: NonNegativeFloat
    image: NonNegativeFloat
    proprio: NonNegativeFloat
    reward: NonNegativeFloat
    mask: NonNegativeFloat
    object_recon: NonNegativeFloat


@dataclass(frozen=True)
class OptimConfig:
    lr: PositiveFloat
    eps: PositiveFloat
    clip: PositiveFloat
    weight_decay: NonNegativeFloat


@dataclass(frozen=True)
class ActorCriticConfig:
    actor: MLPConfig
    critic: MLPConfig
    min_std: PositiveFloat
    max_std: PositiveFloat
    entropy_task: NonNegativeFloat
    entropy_expl: NonNegativeFloat
    horizon: PositiveInt
    discount: Annotated[float, Bounds(low=0.0, high=1.0, open_low=True)]
    lambda_: UnitFloat
    target_every: PositiveInt
    reward_norm_momentum: UnitFloat
    actor_opt: OptimConfig
    critic_opt: OptimConfig


@dataclass(frozen=True)
class ExplorationConfig:
    # none: Dreamer's task actor everywhere; pbe_objects: FOCUS (needs world_model: focus);
    # pbe_deter: APT; ensemble: Plan2Explore (focus.agents.exploration)
    kind: Literal["none", "pbe_objects", "pbe_deter", "ensemble"]
    k: PositiveInt
    ensemble: PositiveInt
    chunk_mb: PositiveInt  # memory budget of one distance chunk in the k-NN entropy


@dataclass(frozen=True)
class AgentConfig:
    name: str
    world_model: Literal["dreamer", "focus"]  # the decoder: global image or object model
    device: str  # auto | cpu | cuda | cuda:N
    precision: Literal["auto", "fp32", "bf16"]  # auto: bf16 on CUDA, fp32 on CPU
    compile: bool
    batch_size: PositiveInt
    batch_length: Annotated[int, Bounds(low=2)]
    encoder: EncoderConfig
    rssm: RSSMConfig
    decoder: DecoderConfig
    objects: ObjectModelConfig
    heads: MLPConfig
    reward_grad: bool  # False: the reward head learns on stop-gradient features (FOCUS)
    loss: LossScales
    model_opt: OptimConfig
    ac: ActorCriticConfig
    exploration: ExplorationConfig


def _lambda_key(data: dict[str, Any]) -> dict[str, Any]:
    """YAML says `lambda`; Python needs `lambda_`."""
    ac = dict(data.get("ac", {}))
    if "lambda" in ac:
        ac["lambda_"] = ac.pop("lambda")
    return {**data, "ac": ac}


def agent_config_files(name: str, preset: str) -> tuple[str, ...]:
    """The files of config/agents/ that resolve agent `name` at size `preset`, in merge order
    (the workflow declares them as the agent's inputs)."""
    return ("base.yaml", f"{name}.yaml", f"{preset}.yaml")


def load_agent_config(
    name: str, preset: str = "paper", overrides: dict[str, Any] | None = None
) -> AgentConfig:
    if name not in AGENT_NAMES:
        raise ConfigError(
            f"unknown agent '{name}'; valid agents: {', '.join(AGENT_NAMES)} "
            f"(and `{CONTROL}`, the explore stage's control, which has no config)"
        )
    if preset not in PRESETS:
        raise ConfigError(f"unknown size preset '{preset}'; valid presets: {', '.join(PRESETS)}")
    base, *layers = (read_yaml(AGENTS_DIR / f) for f in agent_config_files(name, preset))
    data = base
    for layer in (*layers, overrides or {}):
        data = merge(data, layer)
    config = build(AgentConfig, _lambda_key(data))
    if config.name != name:
        raise ConfigError(f"config/agents/{name}.yaml must set name: {name}")
    if not re.fullmatch(r"auto|cpu|cuda(:\d+)?", config.device):
        raise ConfigError(
            f"config key 'device' must be auto, cpu, cuda or cuda:N, got {config.device!r}"
        )
    if not config.encoder.depth_range[0] < config.encoder.depth_range[1]:
        raise ConfigError("config key 'encoder.depth_range' must be [low, high] with low < high")
    if config.exploration.kind == "pbe_objects" and config.world_model != "focus":
        raise ConfigError(
            "config key 'exploration.kind' pbe_objects (entropy of object latents) needs "
            f"world_model: focus, got world_model: {config.world_model}"
        )
    if config.ac.min_std > config.ac.max_std:
        raise ConfigError(f"config key 'ac.min_std' ({config.ac.min_std}) exceeds 'ac.max_std'")
    return config
