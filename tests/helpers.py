"""Shared helpers: run a policy for one episode and collect the metrics row."""

from __future__ import annotations

from typing import Any

import numpy as np

from focus.envs.base import ObjectCentricEnv
from focus.envs.metrics import EpisodeMetrics


def run_episode(
    env: ObjectCentricEnv, policy: Any, seed: int = 0, steps: int | None = None
) -> tuple[dict[str, float], list[dict[str, Any]], list[dict[str, np.ndarray]]]:
    """Returns (metrics row, infos, observations) of one episode, reset included."""
    obs, info = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset()
    metrics = EpisodeMetrics(env.tasks, env.movable)
    metrics.reset(info)
    infos, observations = [info], [obs]
    for _ in range(steps or env.config.episode_steps):
        obs, _, _, truncated, info = env.step(policy(info))
        metrics.step(info)
        infos.append(info)
        observations.append(obs)
        if truncated:
            break
    return metrics.row(), infos, observations
