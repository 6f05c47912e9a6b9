"""The RSSM: LayerNorm GRU deterministic path and categorical stochastic state."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from focus.nets.dists import OneHotST


class LayerNormGRUCell(nn.Module):
    """GRU cell with one fused linear layer and LayerNorm on its output (DreamerV2); the
    linear layer has a bias with `bias` (the authors' code)."""

    def __init__(self, inp: int, size: int, update_bias: float = -1.0, bias: bool = False) -> None:
        super().__init__()
        self.linear = nn.Linear(inp + size, 3 * size, bias=bias)
        self.norm = nn.LayerNorm(3 * size)
        self.update_bias = update_bias

    def forward(self, x: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        parts = self.norm(self.linear(torch.cat([x, state], -1)))
        reset, cand, update = parts.chunk(3, -1)
        reset = torch.sigmoid(reset)
        cand = torch.tanh(reset * cand)
        update = torch.sigmoid(update + self.update_bias)
        return update * cand + (1 - update) * state


@dataclass
class State:
    """One RSSM state; tensors share leading dims."""

    deter: torch.Tensor  # (..., deter)
    stoch: torch.Tensor  # (..., stoch, classes), one-hot
    logits: torch.Tensor  # (..., stoch, classes)

    def feature(self) -> torch.Tensor:
        return torch.cat([self.stoch.flatten(-2), self.deter], -1)

    def detach(self) -> State:
        return State(self.deter.detach(), self.stoch.detach(), self.logits.detach())

    def map(self, fn) -> State:
        return State(fn(self.deter), fn(self.stoch), fn(self.logits))

    @staticmethod
    def stack(states: list[State], dim: int) -> State:
        return State(
            torch.stack([s.deter for s in states], dim),
            torch.stack([s.stoch for s in states], dim),
            torch.stack([s.logits for s in states], dim),
        )


class RSSM(nn.Module):
    def __init__(
        self,
        embed: int,
        action: int,
        deter: int,
        hidden: int,
        stoch: int,
        classes: int,
        gru_bias: bool = False,
    ) -> None:
        super().__init__()
        self.deter_size, self.stoch_size, self.classes = deter, stoch, classes
        self.feature_dim = deter + stoch * classes
        self.img_in = nn.Sequential(nn.Linear(stoch * classes + action, hidden), nn.ELU())
        self.gru = LayerNormGRUCell(hidden, deter, bias=gru_bias)
        self.prior_head = nn.Sequential(
            nn.Linear(deter, hidden), nn.ELU(), nn.Linear(hidden, stoch * classes)
        )
        self.post_head = nn.Sequential(
            nn.Linear(deter + embed, hidden), nn.ELU(), nn.Linear(hidden, stoch * classes)
        )

    def initial(self, batch: int, device: torch.device) -> State:
        zeros = torch.zeros(batch, self.stoch_size, self.classes, device=device)
        return State(torch.zeros(batch, self.deter_size, device=device), zeros, zeros)

    def _logits(self, head: nn.Module, x: torch.Tensor) -> torch.Tensor:
        return head(x).reshape(*x.shape[:-1], self.stoch_size, self.classes)

    def img_step(
        self,
        prev: State,
        action: torch.Tensor,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> State:
        x = self.img_in(torch.cat([prev.stoch.flatten(-2), action], -1))
        deter = self.gru(x, prev.deter)
        logits = self._logits(self.prior_head, deter)
        dist = OneHotST(logits)
        return State(deter, dist.sample(generator) if sample else dist.mode(), logits)

    def obs_step(
        self,
        prev: State,
        action: torch.Tensor,
        embed: torch.Tensor,
        is_first: torch.Tensor,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> tuple[State, State]:
        """Posterior and prior for one step; `is_first` resets the state and action to zero.
        `generator` draws the samples (None: torch's global generator)."""
        keep = (1.0 - is_first.float())[:, None]
        prev = State(prev.deter * keep, prev.stoch * keep[..., None], prev.logits)
        prior = self.img_step(prev, action * keep, sample, generator)
        logits = self._logits(self.post_head, torch.cat([prior.deter, embed], -1))
        dist = OneHotST(logits)
        post = State(prior.deter, dist.sample(generator) if sample else dist.mode(), logits)
        return post, prior

    def observe(
        self, embed: torch.Tensor, action: torch.Tensor, is_first: torch.Tensor, start: State
    ) -> tuple[State, State]:
        """Runs (B, T) sequences; returns posteriors and priors with dims (B, T, ...)."""
        posts, priors = [], []
        state = start
        for t in range(embed.shape[1]):
            state, prior = self.obs_step(state, action[:, t], embed[:, t], is_first[:, t])
            posts.append(state)
            priors.append(prior)
        return State.stack(posts, 1), State.stack(priors, 1)
