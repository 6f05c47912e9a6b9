"""Typed environment settings, read from `config/envs.yaml` and validated strictly."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from focus.config import CONFIG_DIR, merge, read_yaml
from focus.errors import ConfigError, UnknownEnvError

ENVS_FILE = CONFIG_DIR / "envs.yaml"


@dataclass(frozen=True)
class Areas:
    """Placement-area bounds (SPEC section 8), metres from the workspace origin."""

    lo: float
    hi: float
    up_lo: float


@dataclass(frozen=True)
class EnvConfig:
    """Everything an environment needs; one instance per env name, overrides applied."""

    name: str
    simulator: str
    task_id: str
    objects: tuple[str, ...]
    spawn_xy: tuple[tuple[float, float], ...]
    tasks: dict[str, str]
    image_size: int
    action_repeat: int
    episode_steps: int
    seg_background: str
    areas: Areas
    sim: dict[str, Any]


_TOP_KEYS = {"common", "robosuite", "maniskill", "envs"}
_COMMON_KEYS = {"image_size", "action_repeat", "episode_steps", "seg_background"}
_ENV_KEYS = {"simulator", "task_id", "objects", "spawn_xy", "tasks"}
AREA_NAMES = ("up", "far", "close", "left", "right")  # placement areas (SPEC section 8)
_TASK_KINDS = {"push", "lift", "turn"}


def _load_raw(path: Path) -> dict[str, Any]:
    raw = read_yaml(path)
    if set(raw) != _TOP_KEYS:
        raise ConfigError(f"{path}: top-level keys must be exactly {sorted(_TOP_KEYS)}")
    return raw


def env_names(path: Path = ENVS_FILE) -> list[str]:
    """The registered environment names, in config order."""
    return list(_load_raw(path)["envs"])


def load_env_config(name: str, overrides: dict[str, Any] | None = None) -> EnvConfig:
    """The resolved config of env `name`; `overrides` may set any key of the env's block,
    of its simulator's block or of `common` (flat, e.g. ``{"episode_steps": 10}``)."""
    raw = _load_raw(ENVS_FILE)
    if name not in raw["envs"]:
        raise UnknownEnvError(f"unknown env '{name}'; valid envs: {', '.join(raw['envs'])}")
    env = raw["envs"][name]
    simulator = env.get("simulator")
    if simulator not in ("robosuite", "maniskill"):
        raise ConfigError(f"env '{name}': simulator must be robosuite or maniskill")
    flat = {**raw["common"], **raw[simulator], **env}
    flat = merge(flat, overrides or {})
    _validate(name, flat)
    sim = {k: v for k, v in flat.items() if k not in _COMMON_KEYS | _ENV_KEYS | {"areas"}}
    return EnvConfig(
        name=name,
        simulator=simulator,
        task_id=flat["task_id"],
        objects=tuple(flat["objects"]),
        spawn_xy=tuple(tuple(float(c) for c in xy) for xy in flat["spawn_xy"]),
        tasks=dict(flat["tasks"]),
        image_size=int(flat["image_size"]),
        action_repeat=int(flat["action_repeat"]),
        episode_steps=int(flat["episode_steps"]),
        seg_background=flat["seg_background"],
        areas=Areas(**{f.name: float(flat["areas"][f.name]) for f in fields(Areas)}),
        sim=sim,
    )


def _validate(name: str, flat: dict[str, Any]) -> None:
    def need(cond: bool, message: str) -> None:
        if not cond:
            raise ConfigError(f"env '{name}': {message}")

    for key in ("image_size", "action_repeat", "episode_steps"):
        need(isinstance(flat[key], int) and flat[key] > 0, f"{key} must be a positive integer")
    need(flat["seg_background"] == "last", "seg_background must be 'last' (objects 0..N-1)")
    objects = flat["objects"]
    need(isinstance(objects, list) and len(objects) > 0, "objects must be a non-empty list")
    need(len(flat["spawn_xy"]) == len(objects), "spawn_xy needs one [x, y] per object")
    need(set(flat["areas"]) == {"lo", "hi", "up_lo"}, "areas needs exactly lo, hi, up_lo")
    need(flat["areas"]["lo"] < flat["areas"]["hi"], "areas.lo must be below areas.hi")
    for task, area in flat["tasks"].items():
        need(task in _TASK_KINDS, f"task '{task}' is not one of {sorted(_TASK_KINDS)}")
        allowed = {"success"} if task == "turn" else set(AREA_NAMES)
        need(area in allowed, f"task '{task}' area '{area}' is not one of {sorted(allowed)}")
