"""Exploration rewards, picked by the agent config's `exploration.kind`:

- `pbe_objects` (FOCUS): particle-based entropy of each object's latent, summed over the
  objects, background excluded; needs the object world model;
- `pbe_deter` (APT): particle-based entropy of the RSSM's deterministic state;
- `ensemble` (Plan2Explore): disagreement of an ensemble that predicts the next embedding.

`none` (Dreamer) has no exploration reward and no exploration actor-critic.
"""

from __future__ import annotations

import torch
from torch import nn

from focus.agents.config import AgentConfig
from focus.agents.entropy import pbe_reward
from focus.agents.object_model import ObjectModel
from focus.agents.optim import make_optimizer, optimize
from focus.agents.world_model import WorldModel
from focus.nets.rssm import State


class Exploration:
    """An exploration reward of imagined trajectories: features (H+1, N, F), states
    (H+1, N, ...), actions (H, N, A) -> (H+1, N). `learn` trains what the reward owns.
    Each is built from the world model, the action size and the agent config."""

    def reward(self, features: torch.Tensor, states: State, actions: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def learn(
        self, post: State, embed: torch.Tensor, batch: dict[str, torch.Tensor]
    ) -> dict[str, torch.Tensor]:
        """One step on the world model's batch, its posterior (B, T, ...) and embedding."""
        return {}

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        """Restores what `state_dict` saved."""


class ObjectEntropy(Exploration):
    """FOCUS: the sum over objects 0..N-1 (the background slot N excluded) of the entropy
    reward of that object's latents over all imagined states."""

    def __init__(self, wm: WorldModel, action_dim: int, cfg: AgentConfig) -> None:
        assert isinstance(wm.decoder, ObjectModel)  # load_agent_config checks the pairing
        self.objects, self.cfg = wm.decoder, cfg.exploration

    def reward(self, features: torch.Tensor, states: State, actions: torch.Tensor) -> torch.Tensor:
        latents = self.objects.latents(features.detach())  # (H+1, N, slots, L)
        steps, batch = latents.shape[:2]
        total = torch.zeros(steps * batch, device=latents.device)
        for i in range(self.objects.slots - 1):
            points = latents[:, :, i].reshape(steps * batch, -1)
            total += pbe_reward(points, self.cfg.k, self.cfg.chunk_mb)
        return total.reshape(steps, batch)


class DeterEntropy(Exploration):
    """APT: the entropy reward of the deterministic state over all imagined states."""

    def __init__(self, wm: WorldModel, action_dim: int, cfg: AgentConfig) -> None:
        self.cfg = cfg.exploration

    def reward(self, features: torch.Tensor, states: State, actions: torch.Tensor) -> torch.Tensor:
        deter = states.deter.detach()
        steps, batch = deter.shape[:2]
        points = deter.reshape(steps * batch, -1)
        return pbe_reward(points, self.cfg.k, self.cfg.chunk_mb).reshape(steps, batch)


class Ensemble(nn.Module):
    """`members` MLPs with one ReLU hidden layer as wide as the embedding, evaluated at once
    as batched matrix products: [feature_t, action_t] -> embedding_{t+1}."""

    def __init__(self, inp: int, embed: int, members: int) -> None:
        super().__init__()

        def weights(rows: int, cols: int) -> nn.Parameter:
            bound = rows**-0.5
            return nn.Parameter(torch.empty(members, rows, cols).uniform_(-bound, bound))

        self.w1, self.b1 = weights(inp, embed), nn.Parameter(torch.zeros(members, 1, embed))
        self.w2, self.b2 = weights(embed, embed), nn.Parameter(torch.zeros(members, 1, embed))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(N, inp) -> (members, N, embed)."""
        hidden = torch.relu(torch.baddbmm(self.b1, x.expand(self.w1.shape[0], *x.shape), self.w1))
        return torch.baddbmm(self.b2, hidden, self.w2)


class Disagreement(Exploration):
    """Plan2Explore: the variance across ensemble members, averaged over embedding dims; the
    reward of state t+1 is the disagreement about the transition (s_t, a_t). With
    `reward_grad`, the reward is differentiable in the imagined features and actions."""

    def __init__(self, wm: WorldModel, action_dim: int, cfg: AgentConfig) -> None:
        feature = wm.rssm.feature_dim
        device = next(wm.parameters()).device
        self.ensemble = Ensemble(feature + action_dim, wm.embed_dim, cfg.exploration.ensemble)
        self.ensemble.to(device)
        self.opt = make_optimizer(self.ensemble.parameters(), cfg.model_opt)
        self.clip = cfg.model_opt.clip
        self.cfg = cfg.exploration

    def reward(self, features: torch.Tensor, states: State, actions: torch.Tensor) -> torch.Tensor:
        grad = self.cfg.reward_grad
        inputs = torch.cat([features[:-1], actions], -1)
        inputs = inputs if grad else inputs.detach()
        steps, batch = inputs.shape[:2]
        with torch.set_grad_enabled(grad and torch.is_grad_enabled()):
            predictions = self.ensemble(inputs.reshape(steps * batch, -1))
        disagreement = predictions.float().var(0).mean(-1).reshape(steps, batch)
        return torch.cat([torch.zeros_like(disagreement[:1]), disagreement])

    def learn(
        self, post: State, embed: torch.Tensor, batch: dict[str, torch.Tensor]
    ) -> dict[str, torch.Tensor]:
        """Every member regresses embedding t+1 from the posterior feature and action t."""
        feature = post.feature()[:, :-1].detach()
        inputs = torch.cat([feature, batch["action"][:, 1:]], -1)
        target = embed[:, 1:].detach()
        prediction = self.ensemble(inputs.reshape(-1, inputs.shape[-1]))
        error = prediction - target.reshape(1, -1, target.shape[-1])
        if self.cfg.ensemble_loss == "l2_norm":
            loss = error.float().norm(dim=-1).mean()
        else:
            loss = (error**2).mean()
        optimize(self.opt, loss, self.clip)
        return {"ensemble_loss": loss.detach()}

    def state_dict(self) -> dict:
        return {"ensemble": self.ensemble.state_dict(), "ensemble_opt": self.opt.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.ensemble.load_state_dict(state["ensemble"])
        self.opt.load_state_dict(state["ensemble_opt"])


EXPLORATIONS: dict[str, type[Exploration]] = {
    "pbe_objects": ObjectEntropy,
    "pbe_deter": DeterEntropy,
    "ensemble": Disagreement,
}
