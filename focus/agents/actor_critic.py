"""Actor-critic learned in imagination: rollouts from posterior states, lambda-returns,
actor gradients through the dynamics, a hard-copied target critic, reward normalisation."""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import torch
from torch import nn

from focus.agents.config import ActorCriticConfig
from focus.agents.optim import make_optimizer, optimize
from focus.nets.dists import TruncNormalActor
from focus.nets.layers import MLP
from focus.nets.rssm import RSSM, State

# reward_fn(features (H+1, N, F), states (H+1, N, ...), actions (H, N, A)) -> (H+1, N)
RewardFn = Callable[[torch.Tensor, State, torch.Tensor], torch.Tensor]


@contextmanager
def frozen(module: nn.Module) -> Iterator[None]:
    """Gradients flow through `module` but its parameters collect none."""
    flags = [p.requires_grad for p in module.parameters()]
    for p in module.parameters():
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p, flag in zip(module.parameters(), flags, strict=True):
            p.requires_grad_(flag)


def lambda_returns(
    reward: torch.Tensor, value: torch.Tensor, discount: float, lambda_: float
) -> torch.Tensor:
    """R_t = r_{t+1} + discount * ((1 - lambda) v_{t+1} + lambda R_{t+1}), R_H = v_H.
    reward and value are (H+1, N) over states s_0..s_H; returns (H, N) for t = 0..H-1."""
    returns = []
    last = value[-1]
    for t in reversed(range(reward.shape[0] - 1)):
        last = reward[t + 1] + discount * ((1 - lambda_) * value[t + 1] + lambda_ * last)
        returns.append(last)
    return torch.stack(returns[::-1])


class RewardNormalizer(nn.Module):
    """Divides rewards by a running mean of their magnitude."""

    def __init__(self, momentum: float) -> None:
        super().__init__()
        self.momentum = momentum
        self.register_buffer("scale", torch.zeros(()))
        self.register_buffer("seen", torch.zeros((), dtype=torch.bool))

    def forward(self, reward: torch.Tensor) -> torch.Tensor:
        magnitude = reward.detach().abs().mean()
        if self.seen:
            self.scale.mul_(self.momentum).add_((1 - self.momentum) * magnitude)
        else:
            self.scale.copy_(magnitude)
            self.seen.fill_(True)
        return reward / self.scale.clamp(min=1e-8)


class ActorCritic(nn.Module):
    def __init__(
        self, feature_dim: int, action_dim: int, cfg: ActorCriticConfig, entropy_scale: float
    ) -> None:
        super().__init__()
        self.cfg = cfg
        self.entropy_scale = entropy_scale
        self.actor = MLP(feature_dim, 2 * action_dim, cfg.actor.layers, cfg.actor.units)
        self.critic = MLP(feature_dim, 1, cfg.critic.layers, cfg.critic.units).zero_output()
        self.target = copy.deepcopy(self.critic).requires_grad_(False)
        self.normalizer = RewardNormalizer(cfg.reward_norm_momentum)
        self.register_buffer("updates", torch.zeros((), dtype=torch.long))
        self.actor_opt = make_optimizer(self.actor.parameters(), cfg.actor_opt)
        self.critic_opt = make_optimizer(self.critic.parameters(), cfg.critic_opt)

    def policy(self, feature: torch.Tensor) -> TruncNormalActor:
        cfg = self.cfg
        return TruncNormalActor.from_raw(
            self.actor(feature), cfg.min_std, cfg.max_std, cfg.std_form
        )

    def imagine(self, rssm: RSSM, start: State) -> tuple[torch.Tensor, State, torch.Tensor]:
        states, actions = [start], []
        for _ in range(self.cfg.horizon):
            action = self.policy(states[-1].feature().detach()).rsample()
            states.append(rssm.img_step(states[-1], action))
            actions.append(action)
        traj = State.stack(states, 0)
        return traj.feature(), traj, torch.stack(actions)

    def update(self, rssm: RSSM, start: State, reward_fn: RewardFn) -> dict[str, torch.Tensor]:
        """One actor and one critic step from every state of `start` (B, T, ...), flattened.
        The caller freezes the world model (`frozen`) so that only actor gradients flow."""
        cfg = self.cfg
        start = start.detach().map(lambda x: x.reshape(-1, *x.shape[2:]))
        features, states, actions = self.imagine(rssm, start)
        reward = self.normalizer(reward_fn(features, states, actions))
        value = self.target(features).squeeze(-1)
        returns = lambda_returns(reward, value, cfg.discount, cfg.lambda_)
        steps = torch.arange(cfg.horizon, device=features.device, dtype=torch.float32)
        weight = (cfg.discount**steps)[:, None]
        entropy = self.policy(features[:-1].detach()).entropy()
        actor_loss = -(weight * (returns + self.entropy_scale * entropy)).mean()
        optimize(self.actor_opt, actor_loss, cfg.actor_opt.clip)

        critic = self.critic(features[:-1].detach()).squeeze(-1)
        critic_loss = (weight * 0.5 * (critic - returns.detach()) ** 2).mean()
        optimize(self.critic_opt, critic_loss, cfg.critic_opt.clip)

        self.updates += 1
        if int(self.updates) % cfg.target_every == 0:
            self.target.load_state_dict(self.critic.state_dict())
        return {
            "actor_loss": actor_loss.detach(),
            "critic_loss": critic_loss.detach(),
            "imag_reward": reward.detach().mean(),
            "actor_entropy": entropy.detach().mean(),
        }

    def optimizer_state(self) -> dict[str, dict]:
        return {"actor": self.actor_opt.state_dict(), "critic": self.critic_opt.state_dict()}

    def load_optimizer_state(self, state: dict[str, dict]) -> None:
        self.actor_opt.load_state_dict(state["actor"])
        self.critic_opt.load_state_dict(state["critic"])
