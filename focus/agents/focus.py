"""FOCUS: the object-centric world model and particle-based entropy over object latents."""

from __future__ import annotations

import torch

from focus.agents.agent import Agent
from focus.agents.entropy import pbe_reward
from focus.agents.object_model import ObjectModel
from focus.nets.rssm import State


class Focus(Agent):
    def exploration_reward(
        self, features: torch.Tensor, states: State, actions: torch.Tensor
    ) -> torch.Tensor:
        """Sum over objects 0..N-1 (background excluded) of the entropy reward of that
        object's latents over all imagined states."""
        objects = self.wm.decoder
        assert isinstance(objects, ObjectModel)
        latents = objects.latents(features.detach())  # (H+1, N, slots, L)
        steps, batch = latents.shape[:2]
        cfg = self.cfg.exploration
        total = torch.zeros(steps * batch, device=latents.device)
        for i in range(objects.slots - 1):
            total += pbe_reward(latents[:, :, i].reshape(steps * batch, -1), cfg.k, cfg.chunk_mb)
        return total.reshape(steps, batch)
