"""Training a session to its frame budget: rounds of episodes on the envs, with acting,
updates, evaluations and checkpoints on schedules counted in frames (`Run` in
`focus.runner.loop` opens the session: envs, agent, replay, logs, restored state).

A round runs one episode on each of up to E envs, in lockstep; episodes have a fixed length,
so a round ends with every env at an episode boundary, and evaluations and checkpoints
happen there (the run config checks that rounds divide their periods, so they land on
them exactly). Frames are counted per agent step over all envs: the seed phase acts
uniformly while fewer than `seed_frames` were collected, and one update is due per
`train_every` frames after it. With `overlap` the updates due run while the envs step the
actions just sent, so the policy is never more than one step behind the data.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from focus.agents.agent import Agent, Mode, PolicyState
from focus.agents.control import RandomControl, uniform_actions
from focus.agents.world_model import BATCH_KEYS, OBS_KEYS
from focus.data import Replay
from focus.envs.driver import Step, run_episodes
from focus.envs.pool import Batch, EnvBatch
from focus.errors import TrainingDivergedError
from focus.runner import checkpoint
from focus.runner.clock import Every
from focus.runner.config import RunConfig
from focus.runner.logging import CsvLog, Progress, Scalars
from focus.runner.timings import Timings


def reward_key(task: str) -> str:
    return f"reward_{task}"


@dataclass
class Counters:
    frames: int = 0
    episodes: int = 0
    updates: int = 0
    evals: int = 0
    train_rows: int = 0
    trained_frames: int = 0  # frames counted toward updates: those after the seed phase


@dataclass
class Clocks:
    train: Every
    eval: Every
    checkpoint: Every

    @classmethod
    def of(cls, cfg: RunConfig) -> Clocks:
        return cls(Every(cfg.train_every), Every(cfg.eval_every), Every(cfg.checkpoint_every))


@dataclass
class Session:
    """What one invocation of a run works with."""

    label: str  # for the progress line
    envs: EnvBatch
    agent: Agent | RandomControl
    replay: Replay | None  # None for the control, which never learns
    logs: dict[str, CsvLog]
    scalars: Scalars
    rng: np.random.Generator
    task: str | None  # the sparse task whose reward is the stage's; None: the env's reward
    mode: Mode  # how the training episodes act
    random_phase: bool  # explore and dense start with `seed_frames` of random actions
    budget: int  # frames
    checkpoints: Path
    overlap: bool
    clocks: Clocks
    counters: Counters = field(default_factory=Counters)
    train_sums: dict[str, float] = field(default_factory=dict)
    train_count: int = 0
    timings: Timings = field(default_factory=Timings)

    def state_dict(self) -> dict[str, Any]:
        return {
            "agent": self.agent.state_dict(),
            "counters": vars(self.counters).copy(),
            "clocks": {name: clock.passed for name, clock in vars(self.clocks).items()},
            "numpy_rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "replay_last_id": None if self.replay is None else self.replay.last_id,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores the agent, counters, clocks and random generators (not the files)."""
        self.agent.load_state_dict(state["agent"])
        self.counters = Counters(**state["counters"])
        for name, passed in state["clocks"].items():
            getattr(self.clocks, name).passed = passed
        self.rng.bit_generator.state = state["numpy_rng"]
        torch.set_rng_state(state["torch_rng"])


def train(s: Session, cfg: RunConfig) -> None:
    """Runs rounds until the budget's frames are collected; the final policy is evaluated."""
    c = s.counters
    config = s.envs.config
    episode_frames = config.episode_steps * config.action_repeat
    progress = Progress(s.label, s.budget, c.frames)
    try:
        while c.frames < s.budget:
            n = min(s.envs.num, math.ceil((s.budget - c.frames) / episode_frames))
            rows = _round(s, cfg, n)
            with s.timings("logging"):
                for row in rows:
                    s.logs["episodes"].write(row)
                    s.scalars.write("episode", row, row["frame"])
            if s.clocks.eval(c.frames) or c.frames >= s.budget:
                _evaluate(s, cfg)
            _maybe_checkpoint(s, cfg)
            with s.timings("logging"):
                progress.update(c.frames, rows[-1]["return"])
    finally:
        progress.close()


def _reward(s: Session, step: Step) -> float:
    """The stage's reward: the shaped env reward (dense) or the sparse task's."""
    if step.first:
        return 0.0
    return float(step.reward) if s.task is None else float(step.info["sparse"][s.task])


def _record(s: Session, step: Step, reward: float) -> None:
    if s.replay is None:
        return
    sparse = dict.fromkeys(s.envs.tasks, 0.0) if step.first else step.info["sparse"]
    record: dict[str, Any] = {k: step.obs[k] for k in OBS_KEYS}
    record.update(action=step.action, reward=reward, is_first=step.first, is_last=step.last)
    record.update({reward_key(name): value for name, value in sparse.items()})
    s.replay.add(record, stream=step.worker)


def _round(s: Session, cfg: RunConfig, n: int) -> list[dict[str, Any]]:
    """One training episode on each of envs 0..n-1; their rows for episodes.csv."""
    c = s.counters
    repeat = s.envs.config.action_repeat
    start_frames = c.frames
    seeds = [int(s.rng.integers(2**31 - 1)) for _ in range(n)]
    returns = [0.0] * n
    state: PolicyState = None

    def act(obs: Batch, infos: list[dict[str, Any]]) -> np.ndarray:
        nonlocal state
        with s.timings("act"):
            if s.random_phase and c.frames < cfg.seed_frames:
                return uniform_actions(s.envs.action_space, s.rng, n)
            actions, state = s.agent.policy(obs, state, s.mode)
            return actions

    def on_step(step: Step) -> None:
        reward = _reward(s, step)
        returns[step.worker] += reward
        with s.timings("replay"):
            _record(s, step, reward)

    def work() -> None:
        for _ in range(n):
            c.frames += repeat
            if not s.random_phase or c.frames >= cfg.seed_frames:
                c.trained_frames += repeat
        _train_due(s, cfg)

    measured = ("act", "replay", "update", "logging")
    before = sum(s.timings.seconds.get(part, 0.0) for part in measured)
    began = time.perf_counter()
    metrics = run_episodes(s.envs, seeds, act, on_step, work, s.overlap)
    inside = sum(s.timings.seconds.get(part, 0.0) for part in measured) - before
    s.timings.add("step", time.perf_counter() - began - inside)  # stepping and waiting on envs
    episode_frames = (c.frames - start_frames) // n
    rows = []
    for i, row in enumerate(metrics):
        c.episodes += 1
        frame = start_frames + (i + 1) * episode_frames  # episodes counted end to end
        rows.append({"episode": c.episodes, "worker": i, "frame": frame, "return": returns[i]})
        rows[-1].update(row)
    return rows


def _train_due(s: Session, cfg: RunConfig) -> None:
    """Runs the updates that the frames counted since the last ones call for."""
    if s.replay is None:
        return
    c = s.counters
    for _ in range(s.clocks.train(c.trained_frames)):
        values = _update(s)
        if values is None:
            return
        c.updates += 1
        for key, value in values.items():
            s.train_sums[key] = s.train_sums.get(key, 0.0) + value
        s.train_count += 1
        if s.train_count >= cfg.log_every:
            with s.timings("logging"):
                row = {"frame": c.frames, "updates": c.updates}
                row.update({k: v / s.train_count for k, v in s.train_sums.items()})
                s.logs["train"].write(row)
                s.scalars.write("train", row, c.frames)
            c.train_rows += 1
            s.train_sums, s.train_count = {}, 0


def _update(s: Session) -> dict[str, float] | None:
    """One update, or None while no stored episode is long enough to sample from."""
    assert s.replay is not None and isinstance(s.agent, Agent)
    with s.timings("update"):
        agent_cfg = s.agent.cfg
        try:
            batch = s.replay.sample(agent_cfg.batch_size, agent_cfg.batch_length, s.rng)
        except ValueError:
            return None
        if s.task is not None:
            batch["reward"] = batch[reward_key(s.task)]
        batch = {k: batch[k] for k in BATCH_KEYS}
        bad = [k for k, v in batch.items() if v.dtype.kind == "f" and not np.isfinite(v).all()]
        if bad:
            raise TrainingDivergedError(
                f"non-finite {', '.join(bad)} in a batch sampled from {s.replay.directory} "
                f"at update {s.agent.updates}: an episode was recorded with bad values"
            )
        values = s.agent.update(batch)
    bad = [k for k, v in values.items() if not math.isfinite(v)]
    if bad:
        raise TrainingDivergedError(
            f"non-finite {', '.join(bad)} at update {s.agent.updates}; the last good state "
            f"is {s.checkpoints / checkpoint.LAST} (rerun resumes from it)"
        )
    return values


def _evaluate(s: Session, cfg: RunConfig) -> None:
    """`eval_episodes` episodes of the task policy's mean action, E at a time."""
    c = s.counters
    returns: list[float] = []
    rows: list[dict[str, float]] = []
    with s.timings("eval"):
        while len(returns) < cfg.eval_episodes:
            n = min(s.envs.num, cfg.eval_episodes - len(returns))
            batch_rows, batch_returns = _eval_episodes(s, n)
            rows += batch_rows
            returns += batch_returns
    row = {"frame": c.frames, "return": float(np.mean(returns))}
    row["return_std"] = float(np.std(returns))
    for key in rows[0]:
        row[key] = float(np.mean([r[key] for r in rows]))
    with s.timings("logging"):
        s.logs["eval"].write(row)
        s.scalars.write("eval", row, c.frames)
    c.evals += 1


def _eval_episodes(s: Session, n: int) -> tuple[list[dict[str, float]], list[float]]:
    """Evaluation episodes on envs 0..n-1: their metrics rows and returns."""
    seeds = [int(s.rng.integers(2**31 - 1)) for _ in range(n)]
    returns = [0.0] * n
    state: PolicyState = None

    def act(obs: Batch, infos: list[dict[str, Any]]) -> np.ndarray:
        nonlocal state
        actions, state = s.agent.policy(obs, state, "eval")
        return actions

    def on_step(step: Step) -> None:
        returns[step.worker] += _reward(s, step)

    return run_episodes(s.envs, seeds, act, on_step), returns


def _maybe_checkpoint(s: Session, cfg: RunConfig) -> None:
    """A rolling checkpoint every `checkpoint_every` frames and at the budget; a kept one
    at each milestone."""
    c = s.counters
    reached = [
        m
        for m in cfg.milestones
        if m <= c.frames and not checkpoint.milestone_path(s.checkpoints, m).exists()
    ]
    due = s.clocks.checkpoint(c.frames) > 0 or c.frames >= s.budget
    if due or reached:
        with s.timings("checkpoint"):
            checkpoint.save(s.checkpoints, s.state_dict(), milestone=max(reached, default=None))
