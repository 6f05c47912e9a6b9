"""The exploration stage's control: uniform random actions, with no model and no updates."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


def uniform_action(space: gym.spaces.Box, rng: np.random.Generator) -> np.ndarray:
    """One action drawn uniformly from the box `space` (also the agents' seed phase)."""
    return rng.uniform(space.low, space.high).astype(space.dtype)


class RandomControl:
    """Acts like an agent (`policy`, `state_dict`) in every mode; its only state is `rng`,
    which the run checkpoints."""

    def __init__(self, act_space: gym.spaces.Box, rng: np.random.Generator) -> None:
        self.space = act_space
        self.rng = rng

    def policy(self, obs: dict[str, np.ndarray], state: None, mode: str) -> tuple[np.ndarray, None]:
        return uniform_action(self.space, self.rng), None

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Nothing to restore: the run restores the shared `rng`."""
