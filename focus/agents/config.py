"""Agent hyperparameters (SPEC sections 3-6) as typed config, from `config/agents/`.

Resolution order: `base.yaml` <- `<agent>.yaml` <- `<preset>.yaml` (`paper`, `medium` or `small`) <-
overrides. The paper's values are the defaults in `base.yaml`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from focus.config import CONFIG_DIR, build, merge, read_yaml
from focus.errors import ConfigError

AGENTS_DIR = CONFIG_DIR / "agents"
AGENT_NAMES = ("focus", "dreamer", "p2e", "apt")
CONTROL = "random"  # explore stage only: uniform random actions, no config, no updates
PRESETS = ("paper", "medium", "small")


@dataclass(frozen=True)
class MLPConfig:
    layers: int
    units: int


@dataclass(frozen=True)
class EncoderConfig:
    cnn_depth: int
    cnn_kernels: tuple[int, ...]
    mlp: MLPConfig
    depth_range: tuple[float, float]  # metres; clipped, then scaled to [-0.5, 0.5]
    object_positions: bool


@dataclass(frozen=True)
class RSSMConfig:
    deter: int
    hidden: int
    stoch: int
    classes: int


@dataclass(frozen=True)
class DecoderConfig:
    cnn_depth: int
    cnn_kernels: tuple[int, ...]


@dataclass(frozen=True)
class ObjectModelConfig:
    extractor: MLPConfig
    latent: int
    decoder_depth: int


@dataclass(frozen=True)
class LossScales:
    kl_rep: float
    kl_dyn: float
    free_nats: float
    image: float
    proprio: float
    reward: float
    mask: float
    object_recon: float


@dataclass(frozen=True)
class OptimConfig:
    lr: float
    eps: float
    clip: float
    weight_decay: float


@dataclass(frozen=True)
class ActorCriticConfig:
    actor: MLPConfig
    critic: MLPConfig
    min_std: float
    max_std: float
    entropy_task: float
    entropy_expl: float
    horizon: int
    discount: float
    lambda_: float
    target_every: int
    reward_norm_momentum: float
    actor_opt: OptimConfig
    critic_opt: OptimConfig


@dataclass(frozen=True)
class ExplorationConfig:
    kind: Literal["none", "pbe_objects", "pbe_deter", "ensemble"]
    k: int
    ensemble: int
    chunk_mb: int  # memory budget of one distance chunk in the k-NN entropy


@dataclass(frozen=True)
class AgentConfig:
    name: str
    world_model: Literal["dreamer", "focus"]
    device: str  # auto | cpu | cuda | cuda:N
    precision: Literal["auto", "fp32", "bf16"]  # auto: bf16 on CUDA, fp32 on CPU
    compile: bool
    batch_size: int
    batch_length: int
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
    data = read_yaml(AGENTS_DIR / "base.yaml")
    for layer in (read_yaml(AGENTS_DIR / f"{name}.yaml"), read_yaml(AGENTS_DIR / f"{preset}.yaml")):
        data = merge(data, layer)
    data = merge(data, overrides or {})
    config = build(AgentConfig, _lambda_key(data))
    if config.name != name:
        raise ConfigError(f"config/agents/{name}.yaml must set name: {name}")
    return config
