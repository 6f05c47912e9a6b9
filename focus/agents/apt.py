"""APT: Dreamer with particle-based entropy over the RSSM's deterministic state."""

from __future__ import annotations

import torch

from focus.agents.agent import Agent
from focus.agents.entropy import pbe_reward
from focus.nets.rssm import State


class APT(Agent):
    def exploration_reward(
        self, features: torch.Tensor, states: State, actions: torch.Tensor
    ) -> torch.Tensor:
        deter = states.deter.detach()
        steps, batch = deter.shape[:2]
        cfg = self.cfg.exploration
        return pbe_reward(deter.reshape(steps * batch, -1), cfg.k, cfg.chunk_mb).reshape(
            steps, batch
        )
