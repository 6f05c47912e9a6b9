"""Env name -> environment. A simulator is imported only when one of its envs is made."""

from __future__ import annotations

from typing import Any

from focus.envs.base import ObjectCentricEnv, SimBackend
from focus.envs.config import EnvConfig, env_names, load_env_config


def _backend(config: EnvConfig) -> SimBackend:
    if config.simulator == "robosuite":
        from focus.envs.robosuite import RobosuiteBackend

        return RobosuiteBackend(config)
    from focus.envs.maniskill import ManiSkillBackend

    return ManiSkillBackend(config)


def make_env(name: str, **overrides: Any) -> ObjectCentricEnv:
    """Builds env `name` (one of `env_names()`); `overrides` replace config values."""
    config = load_env_config(name, overrides)
    return ObjectCentricEnv(config, _backend(config))


__all__ = ["env_names", "make_env"]
