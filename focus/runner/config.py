"""Run settings per profile (SPEC section 1 for `paper`), from `config/runs/<profile>.yaml`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from focus.agents.config import PRESETS
from focus.config import CONFIG_DIR, build, merge, read_yaml
from focus.errors import ConfigError

RUNS_DIR = CONFIG_DIR / "runs"


@dataclass(frozen=True)
class StageBudget:
    frames: int


@dataclass(frozen=True)
class ProbeConfig:
    """The world-model probe (`focus probe-data`, `focus probe`)."""

    preset: str  # agent size preset of the probed world models
    train_episodes: int  # scripted interaction episodes the models train on
    heldout_episodes: int  # episodes only evaluated on
    episode_steps: int  # agent steps per recorded episode
    action_noise: float  # std of the Gaussian noise added to the scripted actions
    updates: int  # world-model updates per model
    eval_every: int  # updates between evaluations on the held-out episodes
    context: int  # observed frames before an open-loop prediction
    moved_distance: float  # metres from the episode's start pose: a "moved" frame
    moved_angle: float  # radians from the episode's start pose: a "moved" frame


@dataclass(frozen=True)
class RunConfig:
    profile: str
    agent_preset: str
    explore: StageBudget
    adapt: StageBudget
    dense: StageBudget
    seed_frames: int  # uniform random actions first
    train_every: int  # frames between updates
    eval_every: int  # frames between evaluations
    eval_episodes: int
    milestones: tuple[int, ...]  # frames at which a checkpoint is kept for good
    checkpoint_every: int  # frames between rolling checkpoints
    log_every: int  # updates between rows of train.csv
    replay_capacity: int  # agent steps
    keep_replay: bool  # adaptation continues with the exploration replay
    env_overrides: dict[str, Any]  # applied to every env of the profile
    probe: ProbeConfig


def profiles() -> list[str]:
    return sorted(p.stem for p in RUNS_DIR.glob("*.yaml"))


def load_run_config(profile: str, overrides: dict[str, Any] | None = None) -> RunConfig:
    path = RUNS_DIR / f"{profile}.yaml"
    if not path.exists():
        raise ConfigError(f"unknown profile '{profile}'; valid profiles: {', '.join(profiles())}")
    config = build(RunConfig, merge(read_yaml(path), overrides or {}))
    if config.profile != profile:
        raise ConfigError(f"{path}: profile must be '{profile}'")
    _validate_probe(config.probe)
    return config


def _validate_probe(probe: ProbeConfig) -> None:
    def need(cond: bool, message: str) -> None:
        if not cond:
            raise ConfigError(f"probe.{message}")

    for key in ("train_episodes", "heldout_episodes", "updates", "eval_every"):
        need(getattr(probe, key) > 0, f"{key} must be positive")
    need(probe.episode_steps >= 2, "episode_steps must be at least 2")
    need(0 < probe.context < probe.episode_steps, "context must lie in 1..episode_steps-1")
    need(probe.eval_every <= probe.updates, "eval_every must not exceed updates")
    need(0.0 <= probe.action_noise <= 1.0, "action_noise must lie in [0, 1]")
    need(probe.moved_distance > 0 and probe.moved_angle > 0, "moved thresholds must be positive")
    need(probe.preset in PRESETS, f"preset must be one of {', '.join(PRESETS)}")
