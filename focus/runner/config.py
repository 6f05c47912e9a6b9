"""A budget's run settings (SPEC section 1 for `paper`), from `config/budgets/<budget>.yaml`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any

from focus.agents.config import PRESETS
from focus.config import (
    CONFIG_DIR,
    Bounds,
    NonNegativeInt,
    PositiveFloat,
    PositiveInt,
    UnitFloat,
    build,
    merge,
    read_yaml,
)
from focus.errors import ConfigError

if TYPE_CHECKING:  # importing focus.envs would import the simulators' gymnasium: the
    # orchestrator's environment (Snakemake imports this module) has none
    from focus.envs.config import EnvConfig

BUDGETS_DIR = CONFIG_DIR / "budgets"
PROBE_MODELS = ("focus", "dreamer")  # the agents whose world models the probe trains


@dataclass(frozen=True)
class StageFrames:
    frames: PositiveInt


@dataclass(frozen=True)
class EnvsConfig:
    """How many envs a run steps, and where (`focus.envs.pool`)."""

    # Envs stepped in lockstep, one worker process each (a round is `num` episodes).
    num: Annotated[int, Bounds(low=1, high=256)]
    # The learner and checkpoint writes run on threads beside the loop; num 1 without
    # overlap: the serial loop, no worker.
    overlap: bool
    # Workers of the evaluations' own, on which they run beside training (overlap only; up
    # to eval_episodes are used); 0: evaluations run on the training envs, between rounds.
    eval_workers: Annotated[int, Bounds(low=0, high=256)]


@dataclass(frozen=True)
class ProbeConfig:
    """The world-model probe (`focus probe-data`, `focus probe`)."""

    preset: str  # agent size preset of the probed world models
    train_episodes: PositiveInt  # scripted interaction episodes the models train on
    heldout_episodes: PositiveInt  # episodes only evaluated on
    episode_steps: Annotated[int, Bounds(low=2)]  # agent steps per recorded episode
    action_noise: UnitFloat  # std of the Gaussian noise added to the scripted actions
    updates: PositiveInt  # world-model updates per model
    eval_every: PositiveInt  # updates between evaluations on the held-out episodes
    context: PositiveInt  # observed frames before an open-loop prediction
    moved_distance: PositiveFloat  # metres from the episode's start pose: a "moved" frame
    moved_angle: PositiveFloat  # radians from the episode's start pose: a "moved" frame


@dataclass(frozen=True)
class RecordConfig:
    """The recorder of a simulated robot dataset (`focus offline-record`)."""

    train_episodes: PositiveInt  # scripted interaction episodes, then the held-out ones
    heldout_episodes: PositiveInt
    episode_steps: Annotated[int, Bounds(low=2)]  # frames per recorded episode
    image_size: Annotated[int, Bounds(low=16)]  # pixels of the recorded frames
    action_noise: UnitFloat  # std of the Gaussian noise added to the scripted actions


@dataclass(frozen=True)
class OfflineConfig:
    """World models trained on a recorded dataset with masks (`focus offline`)."""

    preset: str  # agent size preset of both world models
    updates: PositiveInt  # world-model updates per model
    eval_every: PositiveInt  # updates between evaluations on the held-out episodes
    checkpoint_every: PositiveInt  # updates between checkpoints (resume)
    context: PositiveInt  # observed frames before an open-loop prediction
    window: Annotated[int, Bounds(low=2)]  # frames per imported sequence (episodes are cut)
    moved_pixels: PositiveFloat  # mask centroid shift (64x64 pixels) of a "moved" frame
    record: RecordConfig


@dataclass(frozen=True)
class RunConfig:
    budget: str
    agent_preset: str
    explore: StageFrames
    adapt: StageFrames
    dense: StageFrames
    seed_frames: NonNegativeInt  # uniform random actions first
    train_every: PositiveInt  # frames between updates
    eval_every: PositiveInt  # frames between evaluations
    eval_episodes: PositiveInt
    milestones: tuple[PositiveInt, ...]  # frames at which a checkpoint is kept for good
    checkpoint_every: PositiveInt  # frames between rolling checkpoints
    log_every: PositiveInt  # updates between rows of train.csv
    replay_capacity: PositiveInt  # agent steps
    keep_replay: bool  # adaptation continues with the exploration replay
    env_overrides: dict[str, Any]  # applied to every env of the budget
    envs: EnvsConfig
    probe: ProbeConfig
    offline: OfflineConfig


def budgets() -> list[str]:
    return sorted(p.stem for p in BUDGETS_DIR.glob("*.yaml"))


def load_run_config(budget: str, overrides: dict[str, Any] | None = None) -> RunConfig:
    path = BUDGETS_DIR / f"{budget}.yaml"
    if not path.exists():
        raise ConfigError(f"unknown budget '{budget}'; valid budgets: {', '.join(budgets())}")
    config = build(RunConfig, merge(read_yaml(path), overrides or {}))
    if config.budget != budget:
        raise ConfigError(f"{path}: budget must be '{budget}'")
    if config.agent_preset not in PRESETS:
        raise ConfigError(f"config key 'agent_preset' must be one of {', '.join(PRESETS)}")
    if config.envs.eval_workers and not config.envs.overlap:
        raise ConfigError("config key 'envs.eval_workers' needs envs.overlap: true (or 0)")
    _validate_schedule("probe", config.probe, config.probe.episode_steps, "episode_steps")
    _validate_schedule("offline", config.offline, config.offline.window, "window")
    return config


def check_rounds(config: RunConfig, env: EnvConfig) -> None:
    """Rounds of `envs.num` episodes end on every schedule point, so that evaluations,
    checkpoints and the end of the seed phase land on their frames exactly."""
    num = config.envs.num
    step = num * env.action_repeat
    round_frames = step * env.episode_steps
    periods = {
        "eval_every": (config.eval_every, round_frames),
        "checkpoint_every": (config.checkpoint_every, round_frames),
        **{f"milestone {m}": (m, round_frames) for m in config.milestones},
        "seed_frames": (config.seed_frames, step),
    }
    for name, (value, unit) in periods.items():
        if value % unit:
            raise ConfigError(
                f"envs.num={num} on {env.name}: {name}={value} is not a multiple of "
                f"{unit} frames ({'an agent step' if unit == step else 'a round'} of {num} "
                "envs); choose envs.num so that it is"
            )


def _validate_schedule(
    block: str, schedule: ProbeConfig | OfflineConfig, steps: int, steps_key: str
) -> None:
    """What the probe's and the offline block share: an open-loop context inside the
    episode (or window) of `steps`, evaluations within the budget, a known preset."""

    def need(cond: bool, message: str) -> None:
        if not cond:
            raise ConfigError(f"{block}.{message}")

    need(schedule.context < steps, f"context must lie in 1..{steps_key}-1")
    need(schedule.eval_every <= schedule.updates, "eval_every must not exceed updates")
    need(schedule.preset in PRESETS, f"preset must be one of {', '.join(PRESETS)}")
