"""The one episode driver: every loop over an env's steps (training and evaluation episodes,
the env check, the probe's recorder, the tests) is `run_episodes` with its own callbacks.

`run_episodes` runs one episode on each of n envs of a batch, in lockstep: each step it asks
`act` for the n actions, sends them, and hands every env's transition to `on_step`. Episodes
of one batch end together (an `ObjectCentricEnv` episode always lasts `episode_steps`).
`work`, once per step, runs after `on_step`. Serially both run once the step has returned;
with `overlap` they wait until the next actions are sent and run while the envs step, once a
core is free (`EnvBatch.receive`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from focus.envs.base import ObjectCentricEnv
from focus.envs.metrics import EpisodeMetrics
from focus.envs.pool import Batch, EnvBatch, LocalEnvs


@dataclass(frozen=True)
class Step:
    """One env's transition: the observation and info after `action` (zeros at reset)."""

    worker: int
    obs: dict[str, np.ndarray]
    action: np.ndarray
    reward: float  # the env's reward for `action` (0 at reset)
    info: dict[str, Any]
    first: bool
    last: bool


Act = Callable[[Batch, list[dict[str, Any]]], np.ndarray]  # (obs batch, infos) -> (n, A)
OnStep = Callable[[Step], None]


def _row(obs: Batch, index: int) -> dict[str, np.ndarray]:
    return {key: value[index] for key, value in obs.items()}


def run_episodes(
    envs: EnvBatch,
    seeds: Sequence[int],
    act: Act,
    on_step: OnStep | None = None,
    work: Callable[[], None] | None = None,
    overlap: bool = False,
) -> list[dict[str, float]]:
    """One episode per seed on envs 0..n-1; returns each episode's metrics row."""
    n = len(seeds)
    obs, infos = envs.reset(seeds)
    metrics = [EpisodeMetrics(envs.config, envs.movable) for _ in range(n)]
    zero = np.zeros(envs.action_space.shape, np.float32)
    for i in range(n):
        metrics[i].reset(infos[i])
        if on_step is not None:
            on_step(Step(i, _row(obs, i), zero, 0.0, infos[i], first=True, last=False))

    def record(step: tuple[Batch, np.ndarray, list[float], list[dict[str, Any]], bool]) -> None:
        obs, actions, rewards, infos, done = step
        for i in range(n):
            metrics[i].step(infos[i])
            if on_step is not None:
                on_step(Step(i, _row(obs, i), actions[i], rewards[i], infos[i], False, done))

    def bookkeeping() -> None:
        if received is not None:
            record(received)
        if work is not None:
            work()

    done, received = False, None
    while not done:
        actions = np.asarray(act(obs, infos))
        envs.send(actions)
        obs, rewards, ends, infos = envs.receive(bookkeeping if overlap else None)
        done = all(ends)
        if any(ends) and not done:
            raise ValueError(f"episodes of one batch must end together; ended: {ends}")
        received = (obs, actions, rewards, infos, done)
        if not overlap:
            bookkeeping()
    if overlap:
        record(received)
    return [m.row() for m in metrics]


def run_episode(
    env: ObjectCentricEnv,
    seed: int,
    policy: Callable[[dict[str, np.ndarray], dict[str, Any]], np.ndarray],
    on_step: OnStep | None = None,
) -> dict[str, float]:
    """One episode of one env in this process; `policy(obs, info)` gives its action."""

    def act(obs: Batch, infos: list[dict[str, Any]]) -> np.ndarray:
        return np.asarray(policy(_row(obs, 0), infos[0]))[None]

    return run_episodes(LocalEnvs([env]), [seed], act, on_step)[0]
