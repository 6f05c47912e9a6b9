"""The exploration stage's control: uniform random actions, with no model and no updates."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


def uniform_actions(space: gym.spaces.Box, rng: np.random.Generator, n: int) -> np.ndarray:
    """n actions drawn uniformly from the box `space`, as an (n, ...) array (also the
    agents' seed phase). Row by row, the draws are those of n single draws."""
    return rng.uniform(space.low, space.high, (n, *space.shape)).astype(space.dtype)


class RandomControl:
    """Acts like an agent (`policy` on a batch of observations, `state_dict`) in every mode;
    its only state is `rng`, which the run checkpoints."""

    def __init__(self, act_space: gym.spaces.Box, rng: np.random.Generator) -> None:
        self.space = act_space
        self.rng = rng

    def policy(self, obs: dict[str, np.ndarray], state: None, mode: str) -> tuple[np.ndarray, None]:
        return uniform_actions(self.space, self.rng, len(obs["proprio"])), None

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Nothing to restore: the run restores the shared `rng`."""
