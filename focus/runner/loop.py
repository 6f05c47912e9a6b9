"""The interaction loop of the explore, adapt and dense stages.

A run directory is the unit of work, written by one process at a time and fingerprinted by
the resolved config and the training code (`focus.runner.rundir`). The same command on the
same directory resumes from its last checkpoint (taken at episode ends) and reuses a finished
run; another config or code moves the old contents aside and starts afresh. Frames are the
unit of every budget. The explore stage also runs the `random` control: the same loop with
uniform actions, no replay and no updates.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
import yaml

from focus import provenance
from focus.agents import load_agent_config, make_agent
from focus.agents.agent import Agent
from focus.agents.config import CONTROL
from focus.agents.control import RandomControl, uniform_action
from focus.agents.world_model import BATCH_KEYS, OBS_KEYS
from focus.config import to_dict
from focus.data import Replay
from focus.envs import make_env
from focus.envs.base import ObjectCentricEnv
from focus.envs.config import EnvConfig, load_env_config
from focus.envs.metrics import EpisodeMetrics
from focus.errors import ConfigError, FocusError, TrainingDivergedError
from focus.runner import checkpoint
from focus.runner.config import RunConfig, load_run_config
from focus.runner.logging import CsvLog, Progress, Scalars
from focus.runner.rundir import (
    FINGERPRINT,
    SUMMARY,
    RunDirectory,
    atomic_write,
    code_digest,
    config_digest,
    read_json,
)

Stage = Literal["explore", "adapt", "dense"]
ACTING_MODE = {"explore": "explore", "adapt": "task", "dense": "task"}


@dataclass
class RunSpec:
    stage: Stage
    env: str
    agent: str
    seed: int
    run_dir: Path
    profile: str
    task: str | None = None  # sparse task whose reward trains the task head (explore/adapt)
    source: Path | None = None  # adapt: the exploration run directory
    run_overrides: dict[str, Any] = field(default_factory=dict)
    agent_overrides: dict[str, Any] = field(default_factory=dict)


@dataclass
class Counters:
    frames: int = 0
    episodes: int = 0
    updates: int = 0
    evals: int = 0
    train_rows: int = 0
    credit: int = 0  # frames toward the next update
    next_eval: int = 0
    next_checkpoint: int = 0


def _reward_key(task: str) -> str:
    return f"reward_{task}"


@dataclass
class _Session:
    """What one invocation of a run works with."""

    env: ObjectCentricEnv
    agent: Agent | RandomControl
    replay: Replay | None  # None for the control, which never learns
    logs: dict[str, CsvLog]
    scalars: Scalars
    rng: np.random.Generator
    task: str | None
    random_phase: bool  # explore and dense start with `seed_frames` of random actions
    counters: Counters = field(default_factory=Counters)
    train_sums: dict[str, float] = field(default_factory=dict)
    train_count: int = 0


class Run:
    def __init__(self, spec: RunSpec) -> None:
        self.spec = spec
        self.cfg: RunConfig = load_run_config(spec.profile, spec.run_overrides)
        self.learns = spec.agent != CONTROL
        if not self.learns and (spec.stage != "explore" or spec.agent_overrides):
            raise ConfigError(
                f"the {CONTROL} control runs only in the explore stage and has no agent config"
            )
        self.agent_cfg = (
            load_agent_config(spec.agent, self.cfg.agent_preset, spec.agent_overrides)
            if self.learns
            else None
        )
        self.env_cfg: EnvConfig = load_env_config(spec.env, self.cfg.env_overrides)
        self.task = None if spec.stage == "dense" else (spec.task or next(iter(self.env_cfg.tasks)))
        if self.task is not None and self.task not in self.env_cfg.tasks:
            raise FocusError(
                f"env {spec.env} has tasks {list(self.env_cfg.tasks)}, not '{self.task}'"
            )
        self.dir = Path(spec.run_dir)
        self.budget = getattr(self.cfg, spec.stage).frames
        if spec.stage == "adapt" and spec.source is None:
            raise FocusError("focus adapt needs --from RUN_DIR, the exploration run to continue")
        self.source_fingerprint = self._check_source() if spec.stage == "adapt" else None

    # Setup -------------------------------------------------------------------------------
    def _check_source(self) -> dict[str, str] | None:
        """Adapt's source: a finished exploration run of the same env, agent and agent config;
        returns its fingerprint (None for a run made before fingerprints)."""
        spec, source = self.spec, Path(self.spec.source)
        summary = read_json(source / SUMMARY)
        if summary is None:
            raise FocusError(f"{source} is not a finished exploration run (no summary.json)")
        made = (summary.get("stage"), summary.get("env"), summary.get("agent"))
        if made != ("explore", spec.env, spec.agent):
            raise FocusError(
                f"{source} is the {made[0]} run of {made[2]} on {made[1]}; adapting {spec.agent} "
                f"on {spec.env} needs an explore run of {spec.agent} on {spec.env}"
            )
        try:
            source_config = yaml.safe_load((source / "config.yaml").read_text())
        except (OSError, yaml.YAMLError):
            source_config = None
        if (source_config or {}).get("agent_config") != to_dict(self.agent_cfg):
            raise FocusError(
                f"{source} was explored with another {spec.agent} configuration "
                f"(preset or overrides) than this adapt run's"
            )
        return read_json(source / FINGERPRINT)

    def _identity(self) -> dict[str, Any]:
        """Which run this is: written into both config.yaml and summary.json."""
        spec = self.spec
        return {
            "stage": spec.stage,
            "env": spec.env,
            "agent": spec.agent,
            "seed": spec.seed,
            "task": self.task,
            "profile": spec.profile,
        }

    def resolved_config(self) -> dict[str, Any]:
        """Everything that decides this run's results, the training code aside."""
        spec = self.spec
        return {
            **self._identity(),
            "source": str(spec.source) if spec.source else None,
            "source_fingerprint": self.source_fingerprint,
            "run": to_dict(self.cfg),
            "agent_config": to_dict(self.agent_cfg) if self.learns else None,
            "env_config": to_dict(self.env_cfg),
        }

    def fingerprint(self) -> dict[str, str]:
        return {"config": config_digest(self.resolved_config()), "code": code_digest()}

    # Main loop ---------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        with RunDirectory(self.dir) as run_dir:
            if run_dir.claim(self.fingerprint()) == "finished":
                return run_dir.summary()
            text = yaml.safe_dump(self.resolved_config(), sort_keys=False)
            atomic_write(self.dir / "config.yaml", text)
            env = make_env(self.spec.env, **self.cfg.env_overrides)
            try:
                summary = self._run(env)
            finally:
                env.close()
            run_dir.write_summary(summary)
            return summary

    def _run(self, env: ObjectCentricEnv) -> dict[str, Any]:
        spec, task = self.spec, self.task
        torch.manual_seed(spec.seed)
        rng = np.random.default_rng(spec.seed)
        if self.learns:
            agent = make_agent(spec.agent, env.observation_space, env.action_space, self.agent_cfg)
            replay = Replay(
                self.dir / "replay",
                self.cfg.replay_capacity,
                extra_keys=tuple(_reward_key(t) for t in env.tasks),
            )
        else:
            agent, replay = RandomControl(env.action_space, rng), None
        session = _Session(
            env=env,
            agent=agent,
            replay=replay,
            logs={n: CsvLog(self.dir / f"{n}.csv") for n in ("episodes", "eval", "train")},
            scalars=Scalars(self.dir / "tb"),
            rng=rng,
            task=task,
            random_phase=spec.stage != "adapt",
        )
        self.s = session
        self._restore()
        counters = session.counters
        label = f"{spec.stage} {spec.env} {spec.agent} seed{spec.seed}"
        progress = Progress(label, self.budget, counters.frames)
        began = time.monotonic()
        try:
            while counters.frames < self.budget:
                row = self._episode()
                session.logs["episodes"].write(row)
                session.scalars.write("episode", row, counters.frames)
                if counters.frames >= counters.next_eval:
                    self._evaluate()
                self._maybe_checkpoint()
                progress.update(counters.frames, row["return"])
            if counters.next_eval - self.cfg.eval_every < counters.frames:
                self._evaluate()  # the final policy
        finally:
            progress.close()
            session.scalars.close()
            if session.replay is not None:
                session.replay.close()
        return self._summary(env, counters, time.monotonic() - began)

    def _reward(self, env_reward: float, info: dict[str, Any]) -> float:
        """The stage's reward: the shaped env reward (dense) or the sparse task's."""
        task = self.s.task
        return float(env_reward) if task is None else float(info["sparse"][task])

    def _record(
        self,
        obs: dict[str, np.ndarray],
        action: np.ndarray,
        reward: float,
        sparse: dict[str, float],
        first: bool,
        last: bool,
    ) -> None:
        if self.s.replay is None:
            return
        record: dict[str, Any] = {k: obs[k] for k in OBS_KEYS}
        record.update(action=action, reward=reward, is_first=first, is_last=last)
        record.update({_reward_key(name): value for name, value in sparse.items()})
        self.s.replay.add(record)

    def _episode(self) -> dict[str, Any]:
        s, cfg = self.s, self.cfg
        env, counters = s.env, s.counters
        obs, info = env.reset(seed=int(s.rng.integers(2**31 - 1)))
        metrics = EpisodeMetrics(env.tasks, env.movable)
        metrics.reset(info)
        zero = np.zeros(env.action_space.shape, np.float32)
        self._record(obs, zero, 0.0, dict.fromkeys(env.tasks, 0.0), first=True, last=False)
        state = None
        episode_return = 0.0
        done = False
        while not done:
            if s.random_phase and counters.frames < cfg.seed_frames:
                action = uniform_action(env.action_space, s.rng)
            else:
                action, state = s.agent.policy(obs, state, ACTING_MODE[self.spec.stage])
            obs, env_reward, terminated, truncated, info = env.step(action)
            reward = self._reward(env_reward, info)
            episode_return += reward
            metrics.step(info)
            done = terminated or truncated
            self._record(obs, action, reward, info["sparse"], first=False, last=done)
            counters.frames += env.config.action_repeat
            if not s.random_phase or counters.frames >= cfg.seed_frames:
                counters.credit += env.config.action_repeat
            self._train_due()
        counters.episodes += 1
        row = {"episode": counters.episodes, "frame": counters.frames, "return": episode_return}
        row.update(metrics.row())
        return row

    def _train_due(self) -> None:
        """Runs the updates the frames since the last one call for (one per `train_every`)."""
        s, cfg = self.s, self.cfg
        counters = s.counters
        if not self.learns:
            return
        while counters.credit >= cfg.train_every:
            counters.credit -= cfg.train_every
            values = self._update()
            if values is None:
                return
            counters.updates += 1
            for key, value in values.items():
                s.train_sums[key] = s.train_sums.get(key, 0.0) + value
            s.train_count += 1
            if s.train_count >= cfg.log_every:
                row = {"frame": counters.frames, "updates": counters.updates}
                row.update({k: v / s.train_count for k, v in s.train_sums.items()})
                s.logs["train"].write(row)
                s.scalars.write("train", row, counters.frames)
                counters.train_rows += 1
                s.train_sums, s.train_count = {}, 0

    def _update(self) -> dict[str, float] | None:
        s = self.s
        try:
            batch = s.replay.sample(self.agent_cfg.batch_size, self.agent_cfg.batch_length, s.rng)
        except ValueError:
            return None  # no complete episode long enough yet
        if s.task is not None:
            batch["reward"] = batch[_reward_key(s.task)]
        batch = {k: batch[k] for k in BATCH_KEYS}
        bad = [k for k, v in batch.items() if v.dtype.kind == "f" and not np.isfinite(v).all()]
        if bad:
            raise TrainingDivergedError(
                f"non-finite {', '.join(bad)} in a batch sampled from {self.dir / 'replay'} "
                f"at update {s.agent.updates}: an episode was recorded with bad values"
            )
        values = s.agent.update(batch)
        bad = [k for k, v in values.items() if not math.isfinite(v)]
        if bad:
            raise TrainingDivergedError(
                f"non-finite {', '.join(bad)} at update {s.agent.updates}; the last good state "
                f"is {self.dir / 'checkpoints' / checkpoint.LAST} (rerun resumes from it)"
            )
        return values

    def _evaluate(self) -> None:
        s = self.s
        env, counters = s.env, s.counters
        returns, rows = [], []
        for _ in range(self.cfg.eval_episodes):
            obs, info = env.reset(seed=int(s.rng.integers(2**31 - 1)))
            metrics = EpisodeMetrics(env.tasks, env.movable)
            metrics.reset(info)
            state, total, done = None, 0.0, False
            while not done:
                action, state = s.agent.policy(obs, state, "eval")
                obs, env_reward, terminated, truncated, info = env.step(action)
                total += self._reward(env_reward, info)
                metrics.step(info)
                done = terminated or truncated
            returns.append(total)
            rows.append(metrics.row())
        row = {"frame": counters.frames, "return": float(np.mean(returns))}
        row["return_std"] = float(np.std(returns))
        for key in rows[0]:
            row[key] = float(np.mean([r[key] for r in rows]))
        s.logs["eval"].write(row)
        s.scalars.write("eval", row, counters.frames)
        counters.evals += 1
        counters.next_eval += self.cfg.eval_every

    # Checkpoints -------------------------------------------------------------------------
    def _maybe_checkpoint(self) -> None:
        s = self.s
        counters = s.counters
        folder = self.dir / "checkpoints"
        reached = [
            m
            for m in self.cfg.milestones
            if m <= counters.frames and not checkpoint.milestone_path(folder, m).exists()
        ]
        due = counters.frames >= counters.next_checkpoint or counters.frames >= self.budget
        if not (due or reached):
            return
        while counters.next_checkpoint <= counters.frames:
            counters.next_checkpoint += self.cfg.checkpoint_every
        state = {
            "agent": s.agent.state_dict(),
            "counters": vars(counters).copy(),
            "numpy_rng": s.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "replay_last_id": None if s.replay is None else s.replay.last_id,
        }
        checkpoint.save(folder, state, milestone=reached[-1] if reached else None)

    def _restore(self) -> None:
        """Resumes from the newest checkpoint, dropping what came after it; else starts."""
        s = self.s
        folder = self.dir / "checkpoints"
        found = checkpoint.newest(folder)
        if found is not None:
            path, state = found
            s.agent.load_state_dict(state["agent"])
            s.counters = Counters(**state["counters"])
            for m in self.cfg.milestones:  # a milestone whose copy a crash cut short
                if m <= s.counters.frames and not checkpoint.milestone_path(folder, m).exists():
                    checkpoint.keep_milestone(path, m)
            s.rng.bit_generator.state = state["numpy_rng"]
            torch.set_rng_state(state["torch_rng"])
            if s.replay is not None:
                s.replay.truncate(state["replay_last_id"])
            s.logs["episodes"].truncate(s.counters.episodes)
            s.logs["eval"].truncate(s.counters.evals)
            s.logs["train"].truncate(s.counters.train_rows)
            return
        for log in s.logs.values():
            log.truncate(0)
        if s.replay is not None:
            s.replay.truncate(-1)
        s.counters = Counters(
            next_eval=self.cfg.eval_every, next_checkpoint=self.cfg.checkpoint_every
        )
        if self.spec.stage == "adapt":
            self._start_from_exploration()

    def _start_from_exploration(self) -> None:
        source = Path(self.spec.source)
        state = checkpoint.load_latest(source / "checkpoints")
        if state is None:
            raise FocusError(f"{source} has no checkpoint to adapt from")
        self.s.agent.load_state_dict(state["agent"])
        if self.cfg.keep_replay:
            self.s.replay.link_from(source / "replay")

    def _summary(self, env, counters: Counters, wall: float) -> dict[str, Any]:
        with (self.dir / "episodes.csv").open(newline="") as f:
            episodes = list(csv.DictReader(f))
        found = {
            t: int(sum(float(r[f"sparse_found_{t}"]) > 0 for r in episodes)) for t in env.tasks
        }
        return {
            **self._identity(),
            "frames": counters.frames,
            "episodes": counters.episodes,
            "updates": counters.updates,
            "evaluations": counters.evals,
            "sparse_found_episodes": found,
            "wall_seconds_last_session": wall,
            "code": provenance.code(),
        }


def run_stage(spec: RunSpec) -> dict[str, Any]:
    return Run(spec).run()
