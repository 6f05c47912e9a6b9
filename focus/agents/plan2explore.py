"""Plan2Explore: disagreement of an ensemble that predicts the next encoder embedding."""

from __future__ import annotations

import torch
from torch import nn

from focus.agents.agent import Agent
from focus.agents.optim import make_optimizer, optimize
from focus.nets.rssm import State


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


class Plan2Explore(Agent):
    def build_extras(self) -> None:
        feature = self.wm.rssm.feature_dim
        self.ensemble = Ensemble(
            feature + self.action_dim, self.wm.embed_dim, self.cfg.exploration.ensemble
        ).to(self.device)
        self.ensemble_opt = make_optimizer(self.ensemble.parameters(), self.cfg.model_opt)

    def exploration_reward(
        self, features: torch.Tensor, states: State, actions: torch.Tensor
    ) -> torch.Tensor:
        """Variance across members, averaged over embedding dims; reward of state t+1 is the
        disagreement about the transition (s_t, a_t)."""
        inputs = torch.cat([features[:-1].detach(), actions.detach()], -1)
        steps, batch = inputs.shape[:2]
        with torch.no_grad():
            predictions = self.ensemble(inputs.reshape(steps * batch, -1))
        disagreement = predictions.float().var(0).mean(-1).reshape(steps, batch)
        return torch.cat([torch.zeros_like(disagreement[:1]), disagreement])

    def train_extras(
        self, post: State, embed: torch.Tensor, batch: dict[str, torch.Tensor]
    ) -> dict[str, torch.Tensor]:
        feature = post.feature()[:, :-1].detach()
        inputs = torch.cat([feature, batch["action"][:, 1:]], -1)
        target = embed[:, 1:].detach()
        prediction = self.ensemble(inputs.reshape(-1, inputs.shape[-1]))
        loss = ((prediction - target.reshape(1, -1, target.shape[-1])) ** 2).mean()
        optimize(self.ensemble_opt, loss, self.cfg.model_opt.clip)
        return {"ensemble_loss": loss.detach()}

    def extra_state(self) -> dict:
        return {
            "ensemble": self.ensemble.state_dict(),
            "ensemble_opt": self.ensemble_opt.state_dict(),
        }

    def load_extra_state(self, state: dict) -> None:
        self.ensemble.load_state_dict(state["ensemble"])
        self.ensemble_opt.load_state_dict(state["ensemble_opt"])
