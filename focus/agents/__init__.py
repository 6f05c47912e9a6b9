"""The four agents behind one constructor; the config picks each agent's parts."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from focus.agents.config import AGENT_NAMES, AgentConfig, load_agent_config
from focus.errors import ConfigError

if TYPE_CHECKING:
    from focus.agents.agent import Agent


def make_agent(name: str, obs_space: Any, act_space: Any, cfg: AgentConfig) -> Agent:
    """`name` in focus, dreamer, p2e, apt; `cfg` from `load_agent_config(name, preset)`."""
    from focus.agents.agent import Agent

    if name not in AGENT_NAMES:
        raise ConfigError(f"unknown agent '{name}'; valid agents: {', '.join(AGENT_NAMES)}")
    if cfg.name != name:
        raise ConfigError(f"config is for agent '{cfg.name}', not '{name}'")
    return Agent(obs_space, act_space, cfg)


__all__ = ["AgentConfig", "load_agent_config", "make_agent"]
