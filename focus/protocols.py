"""Protocols: which reading of the paper a run follows, as overlays of named config values.

`text` is the paper's text (the defaults of config/agents/, config/envs.yaml and
config/budgets/, overlaying nothing); `code` is what the authors' public code does
(`docs/fidelity.md`, row by row). A protocol file, `config/protocols/<name>.yaml`, holds three
overlays, each merged strictly (an unknown key is an error) under the budget's or the
command line's own overrides:

- `run`: over the budget's run settings (`focus.runner.config.load_run_config`);
- `agents`: `all` over every agent, then `<agent>` over that one, before the size preset;
  `sizes.<preset>` after that preset (`focus.agents.config.load_agent_config`);
- `envs`: `common`, `robosuite` and `maniskill` over config/envs.yaml's blocks, `envs.<name>`
  over one env (`focus.envs.config.load_env_config`).

Every difference is its own key, so one of them alone is an ablation: `--set` and `--agent-set`
name the same keys.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from focus.config import CONFIG_DIR, read_yaml
from focus.errors import ConfigError

PROTOCOLS_DIR = CONFIG_DIR / "protocols"
DEFAULT_PROTOCOL = "text"
_KEYS = {"protocol", "summary", "run", "agents", "sizes", "envs"}
ENV_BLOCKS = ("common", "robosuite", "maniskill", "envs")


@dataclass(frozen=True)
class Protocol:
    name: str
    summary: str  # one sentence: what this reading is
    run: dict[str, Any] = field(default_factory=dict)
    agents: dict[str, dict[str, Any]] = field(default_factory=dict)
    sizes: dict[str, dict[str, Any]] = field(default_factory=dict)  # per size preset
    envs: dict[str, dict[str, Any]] = field(default_factory=dict)

    def agent_overlays(self, agent: str) -> tuple[dict[str, Any], dict[str, Any]]:
        """The overlays of `agent`, in merge order: every agent's, then its own."""
        return self.agents.get("all", {}), self.agents.get(agent, {})


def protocols() -> list[str]:
    """The protocols of config/protocols/, the default (the paper's text) first."""
    names = sorted(p.stem for p in PROTOCOLS_DIR.glob("*.yaml"))
    return sorted(names, key=lambda name: name != DEFAULT_PROTOCOL)


def load_protocol(name: str = DEFAULT_PROTOCOL) -> Protocol:
    path = PROTOCOLS_DIR / f"{name}.yaml"
    if not path.exists():
        raise ConfigError(f"unknown protocol '{name}'; valid protocols: {', '.join(protocols())}")
    data = read_yaml(path)
    if set(data) != _KEYS:
        raise ConfigError(f"{path}: top-level keys must be exactly {sorted(_KEYS)}")
    if data["protocol"] != name:
        raise ConfigError(f"{path}: protocol must be '{name}'")
    if not isinstance(data["summary"], str) or not data["summary"].strip():
        raise ConfigError(f"{path}: summary must be a sentence")
    for key in ("run", "agents", "sizes", "envs"):
        data[key] = data[key] or {}
        if not isinstance(data[key], dict):
            raise ConfigError(f"{path}: {key} must be a mapping")
    for key in ("agents", "sizes"):
        for name_, overlay in data[key].items():
            if not isinstance(overlay, dict):
                raise ConfigError(f"{path}: {key}.{name_} must be a mapping")
    unknown = set(data["envs"]) - set(ENV_BLOCKS)
    if unknown:
        raise ConfigError(f"{path}: envs keys must be among {list(ENV_BLOCKS)}, got {unknown}")
    return Protocol(
        name=name,
        summary=" ".join(data["summary"].split()),
        run=data["run"],
        agents=data["agents"],
        sizes=data["sizes"],
        envs=data["envs"],
    )
