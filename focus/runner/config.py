"""Run settings per profile (SPEC section 1 for `paper`), from `config/runs/<profile>.yaml`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from focus.config import CONFIG_DIR, build, merge, read_yaml
from focus.errors import ConfigError

RUNS_DIR = CONFIG_DIR / "runs"


@dataclass(frozen=True)
class StageBudget:
    frames: int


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


def profiles() -> list[str]:
    return sorted(p.stem for p in RUNS_DIR.glob("*.yaml"))


def load_run_config(profile: str, overrides: dict[str, Any] | None = None) -> RunConfig:
    path = RUNS_DIR / f"{profile}.yaml"
    if not path.exists():
        raise ConfigError(f"unknown profile '{profile}'; valid profiles: {', '.join(profiles())}")
    config = build(RunConfig, merge(read_yaml(path), overrides or {}))
    if config.profile != profile:
        raise ConfigError(f"{path}: profile must be '{profile}'")
    return config
