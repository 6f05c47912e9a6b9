"""The env data check stage: build an env, run a random and a scripted episode, verify the
observations, and write a card (`card.png`, `card.json`) a person can look at."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from focus import provenance
from focus.envs.base import ObjectCentricEnv
from focus.envs.driver import run_episode
from focus.envs.registry import make_env
from focus.envs.scripted import GraspLift, Push
from focus.errors import EnvCheckError


def _verify(env: ObjectCentricEnv, obs: dict[str, np.ndarray]) -> None:
    for key, space in env.observation_space.spaces.items():
        value = obs[key]
        if value.shape != space.shape or value.dtype != space.dtype:
            raise EnvCheckError(
                f"{env.config.name}: obs['{key}'] is {value.shape} {value.dtype}, "
                f"expected {space.shape} {space.dtype}"
            )
    if not np.all(np.isfinite(obs["depth"])) or not np.all(np.isfinite(obs["proprio"])):
        raise EnvCheckError(f"{env.config.name}: depth or proprio has non-finite values")
    if obs["segmentation"].max() > len(env.object_names):
        raise EnvCheckError(f"{env.config.name}: segmentation has ids above the background id")


def _episode(env: ObjectCentricEnv, policy: Any, seed: int) -> tuple[dict[str, float], float]:
    """One episode of `policy(info)` (uniform actions for None), every observation verified;
    its metrics row and agent steps per second."""
    if hasattr(policy, "reset"):
        policy.reset()

    def act(obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        return env.action_space.sample() if policy is None else policy(info)

    start = time.perf_counter()
    row = run_episode(env, seed, act, lambda step: _verify(env, step.obs))
    return row, env.config.episode_steps / (time.perf_counter() - start)


def scripted_policy(env: ObjectCentricEnv) -> Any:
    """Grasp-and-lift for free objects; for the faucet a sideways sweep through the handle."""
    if env.movable:
        return GraspLift()
    return Push(direction=(0.0, 1.0), goal=0.15)


def _card_png(env: ObjectCentricEnv, obs: dict[str, np.ndarray], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = env.object_names
    panels = 3 + len(names)
    fig, axes = plt.subplots(1, panels, figsize=(2.2 * panels, 2.6))
    axes[0].imshow(obs["rgb"])
    axes[0].set_title("rgb")
    depth = axes[1].imshow(obs["depth"][..., 0], cmap="viridis")
    axes[1].set_title("depth (m)")
    fig.colorbar(depth, ax=axes[1], fraction=0.046)
    axes[2].imshow(obs["segmentation"], cmap="tab10", vmin=0, vmax=9, interpolation="nearest")
    axes[2].set_title(f"segmentation ({len(names)} = bg)")
    for i, name in enumerate(names):
        mask = obs["segmentation"] == i
        overlay = obs["rgb"].copy()
        overlay[~mask] = (overlay[~mask] * 0.25).astype(np.uint8)
        axes[3 + i].imshow(overlay)
        axes[3 + i].set_title(f"{i}: {name} ({int(mask.sum())} px)")
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(env.config.name)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def check_env(name: str, out: Path, seed: int = 0, **overrides: Any) -> dict[str, Any]:
    """Runs the check and writes `out/card.png` and `out/card.json`; returns the card."""
    env = make_env(name, **overrides)  # a bad name or override fails before any write
    try:
        out.mkdir(parents=True, exist_ok=True)
        obs, _ = env.reset(seed=seed)
        _verify(env, obs)
        counts = {n: int((obs["segmentation"] == i).sum()) for i, n in enumerate(env.object_names)}
        invisible = [n for n, c in counts.items() if c == 0]
        if invisible:
            raise EnvCheckError(f"{name}: no pixels at reset for object(s) {invisible}")
        _card_png(env, obs, out / "card.png")
        env.action_space.seed(seed)
        random_row, random_sps = _episode(env, None, seed)
        scripted_row, scripted_sps = _episode(env, scripted_policy(env), seed)
        card = {
            "env": name,
            "simulator": env.config.simulator,
            "objects": env.object_names,
            "tasks": env.tasks,
            "observation_spec": {
                k: {"shape": list(s.shape), "dtype": str(s.dtype)}
                for k, s in env.observation_space.spaces.items()
            },
            "action_spec": {"shape": list(env.action_space.shape), "low": -1.0, "high": 1.0},
            "object_pixels_at_reset": counts,
            "background_pixels_at_reset": int((obs["segmentation"] == len(counts)).sum()),
            "episode_steps": env.config.episode_steps,
            "action_repeat": env.config.action_repeat,
            "agent_steps_per_s": {"random": random_sps, "scripted": scripted_sps},
            "episodes": {"random": random_row, "scripted": scripted_row},
            "versions": env.backend.versions(),
            "code": provenance.code(),
        }
    finally:
        env.close()
    (out / "card.json").write_text(json.dumps(card, indent=2, allow_nan=True))
    return card
