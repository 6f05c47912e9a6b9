"""The offline path's settings: a budget's `offline` block (`focus offline-record`, `offline`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from focus.config import Bounds, PositiveFloat, PositiveInt, UnitFloat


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
