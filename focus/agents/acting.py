"""The networks a policy step runs (encoder, RSSM, actors), apart from the rest of the agent.

`Agent.nets` holds the agent's own modules, so acting with it sees every update at once.
`copy()` gives networks of their own that act while a learner thread updates the agent's
(`focus.runner.train`), refreshed between updates by `copy_from`; with a `torch.Generator`
of its own, the samples a copy draws do not depend on what the learner draws meanwhile. On
CUDA a copy runs on a stream of its own, so that acting does not queue behind the update
kernels on the default stream; `copy_from` orders the copy after the updates before it and
the updates after it before the next.
"""

from __future__ import annotations

import contextlib
import copy
from typing import Any, Literal

import numpy as np
import torch
from torch import nn

from focus.agents.actor_critic import ActorCritic
from focus.agents.world_model import WorldModel
from focus.nets.dists import TruncNormalActor
from focus.nets.rssm import State

Mode = Literal["explore", "task", "eval"]
PolicyState = tuple[State, torch.Tensor] | None


def autocast(device: torch.device, dtype: torch.dtype | None) -> contextlib.AbstractContextManager:
    """Mixed precision in `dtype` on `device`'s kind; None: full precision."""
    if dtype is None:
        return contextlib.nullcontext()
    return torch.autocast(device.type, dtype=dtype)


class ActingNets(nn.Module):
    def __init__(
        self,
        wm: WorldModel,
        task: ActorCritic,
        expl: ActorCritic | None,
        action_dim: int,
        amp_dtype: torch.dtype | None,
    ) -> None:
        super().__init__()
        self.encoder, self.rssm = wm.encoder, wm.rssm
        self.task_actor = task.actor
        self.expl_actor = None if expl is None else expl.actor
        self.std = task.cfg.min_std, task.cfg.max_std, task.cfg.std_form
        self.action_dim = action_dim
        self.amp_dtype = amp_dtype
        self.stream: torch.cuda.Stream | None = None  # a copy's own, on CUDA

    def _on_stream(self) -> contextlib.AbstractContextManager:
        return contextlib.nullcontext() if self.stream is None else torch.cuda.stream(self.stream)

    @property
    def device(self) -> torch.device:
        return self.encoder.depth_lo.device

    def copy(self) -> ActingNets:
        """Networks of their own with these weights (no gradients kept)."""
        twin = copy.deepcopy(self)
        twin.requires_grad_(False)
        if self.device.type == "cuda":
            twin.stream = torch.cuda.Stream(self.device)
            twin.stream.wait_stream(torch.cuda.current_stream(self.device))  # the clone first
        return twin

    @torch.no_grad()
    def copy_from(self, source: ActingNets) -> None:
        """Takes `source`'s current weights (those its last queued update left)."""
        if self.stream is None:
            self._take(source)
            return
        updates = torch.cuda.current_stream(self.device)  # the learner's (the default)
        self.stream.wait_stream(updates)
        with torch.cuda.stream(self.stream):
            self._take(source)
        updates.wait_stream(self.stream)  # the next update writes after the copy read

    def _take(self, source: ActingNets) -> None:
        for mine, theirs in zip(
            self.state_dict().values(), source.state_dict().values(), strict=True
        ):
            mine.copy_(theirs)

    @torch.no_grad()
    def policy(
        self,
        obs: dict[str, Any],
        state: PolicyState,
        mode: Mode,
        generator: torch.Generator | None = None,
    ) -> tuple[np.ndarray, PolicyState]:
        """Action for one observation (or a batch of them). `state` None starts an episode.
        explore: the exploration actor (the task actor for Dreamer), sampled; task: the task
        actor, sampled; eval: the task actor's mean. `generator` draws the samples (None:
        torch's global generator)."""
        with self._on_stream():
            return self._policy(obs, state, mode, generator)

    def _policy(
        self,
        obs: dict[str, Any],
        state: PolicyState,
        mode: Mode,
        generator: torch.Generator | None,
    ) -> tuple[np.ndarray, PolicyState]:
        device = self.device
        data = {k: torch.as_tensor(obs[k], device=device) for k in self.encoder.keys}
        single = data["rgb"].ndim == 3
        if single:
            data = {k: v[None] for k, v in data.items()}
        batch = data["rgb"].shape[0]
        if state is None:
            latent = self.rssm.initial(batch, device)
            prev_action = torch.zeros(batch, self.action_dim, device=device)
            is_first = torch.ones(batch, device=device)
        else:
            latent, prev_action = state
            is_first = torch.zeros(batch, device=device)
        with autocast(self.device, self.amp_dtype):
            image = self.encoder.image(data["rgb"], data["depth"])
            embed = self.encoder(image, self.encoder.vector(data))
            latent, _ = self.rssm.obs_step(latent, prev_action, embed, is_first, True, generator)
            explore = mode == "explore" and self.expl_actor is not None
            actor = self.expl_actor if explore else self.task_actor
            dist = TruncNormalActor.from_raw(actor(latent.feature()), *self.std)
            action = dist.mode() if mode == "eval" else dist.rsample(generator)
        action = action.float().clamp(-1.0, 1.0)
        out = action[0] if single else action
        return out.cpu().numpy(), (latent, action)
