"""The four agents behind one constructor."""

from __future__ import annotations

from typing import Any

from focus.agents.agent import Agent
from focus.agents.config import AGENT_NAMES, AgentConfig, load_agent_config


def make_agent(name: str, obs_space: Any, act_space: Any, cfg: AgentConfig) -> Agent:
    """`name` in focus, dreamer, p2e, apt; `cfg` from `load_agent_config(name, preset)`."""
    from focus.agents.apt import APT
    from focus.agents.dreamer import Dreamer
    from focus.agents.focus import Focus
    from focus.agents.plan2explore import Plan2Explore

    classes = {"focus": Focus, "dreamer": Dreamer, "p2e": Plan2Explore, "apt": APT}
    if name not in classes:
        from focus.errors import ConfigError

        raise ConfigError(f"unknown agent '{name}'; valid agents: {', '.join(AGENT_NAMES)}")
    if cfg.name != name:
        from focus.errors import ConfigError

        raise ConfigError(f"config is for agent '{cfg.name}', not '{name}'")
    return classes[name](obs_space, act_space, cfg)


__all__ = ["Agent", "AgentConfig", "load_agent_config", "make_agent"]
