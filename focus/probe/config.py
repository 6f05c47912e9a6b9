"""The world-model probe's settings: a budget's `probe` block (`focus probe-data`, `probe`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

from focus.agents.config import PRESETS
from focus.config import Bounds, NonNegativeInt, PositiveFloat, PositiveInt, UnitFloat
from focus.errors import ConfigError

PROBE_MODELS = ("focus", "dreamer")  # the agents whose world models the probe trains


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
    # the first k training episodes' moved frames are scored too (split `train_moved`) at every
    # evaluation, beside the held-out ones: how far the models fit what they train on
    scored_train_episodes: NonNegativeInt
    # updates between checkpoints: a rerun resumes where the last one stopped (None: it
    # starts over)
    checkpoint_every: PositiveInt | None


def validate_schedule(block: str, schedule: Any, steps: int, steps_key: str) -> None:
    """What the probe's and the offline block share: an open-loop context inside the
    episode (or window) of `steps`, evaluations within the budget, a known preset."""

    def need(cond: bool, message: str) -> None:
        if not cond:
            raise ConfigError(f"{block}.{message}")

    need(schedule.context < steps, f"context must lie in 1..{steps_key}-1")
    need(schedule.eval_every <= schedule.updates, "eval_every must not exceed updates")
    need(schedule.preset in PRESETS, f"preset must be one of {', '.join(PRESETS)}")
