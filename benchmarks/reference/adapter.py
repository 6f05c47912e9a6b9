"""Their world model behind the interface our probe's training loop and scores use
(`focus.probe.train`: `train_world_model`, `batch_tensors`, `wm.observe`, `wm.open_loop`,
`wm.reconstruct`, `wm.predicted_positions`, `wm.image`, state dicts), so that their models
train on the very batches ours do and are scored by the same code.

Every step of theirs is a call of their own code: `WorldModel.update` (their loss, their
optimiser with its clipping and weight decay), their encoder, RSSM and heads. The open-loop
prediction uses their `img_step` and takes the prior's mode (`OneHotDist.mode`), as ours
does.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from benchmarks.reference import authors
from focus.agents.config import AgentConfig
from focus.agents.decoders import Reconstruction

BATCH_KEYS = ("rgb", "segmentation", "proprio", "object_pos", "action", "reward", "is_first")


@dataclass
class TheirState:
    """Their RSSM state dict (B, T, ...) and the feature their heads read."""

    state: dict[str, torch.Tensor]
    rssm: nn.Module

    def feature(self) -> torch.Tensor:
        return self.rssm.get_feat(self.state)


class TheirWorldModel:
    """Their world model `wm` (OCWorldModel or WorldModel) as our probe reads a model."""

    def __init__(self, wm: nn.Module, checkout: authors.Checkout) -> None:
        self.net, self.checkout = wm, checkout
        self.focus = "object_decoder" in wm.heads

    def image(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        """Their image space: RGB / 255 - 0.5, channel-first (their preprocess)."""
        return (rgb.float() / 255.0 - 0.5).movedim(-1, -3)

    def observe(self, batch: dict[str, Any]) -> tuple[TheirState, TheirState, torch.Tensor]:
        data = self.net.preprocess(batch)
        embed = self.net.encoder(data)
        post, prior = self.net.rssm.observe(embed, data["action"], data["is_first"])
        return TheirState(post, self.net.rssm), TheirState(prior, self.net.rssm), embed

    def open_loop(self, batch: dict[str, Any], context: int) -> TheirState:
        seen = {k: v[:, :context] for k, v in batch.items()}
        post = self.observe(seen)[0].state
        state = {k: v[:, -1] for k, v in post.items()}
        steps = [post]
        for t in range(context, batch["action"].shape[1]):
            state = self.net.rssm.img_step(state, batch["action"][:, t], sample=False)
            state["stoch"] = self.checkout.utils.OneHotDist(logits=state["logit"]).mode()
            steps.append({k: v[:, None] for k, v in state.items()})
        return TheirState({k: torch.cat([s[k] for s in steps], 1) for k in post}, self.net.rssm)

    def reconstruct(self, feature: torch.Tensor) -> Reconstruction:
        if not self.focus:
            return Reconstruction(self.net.heads["decoder"](feature)["rgb"].mean, None, None)
        dists = self.net.heads["object_decoder"](feature)
        slots = dists["rgb"].mean  # (B, T, S, C, H, W), unmasked
        logits = dists["segmentation"].base_dist.logits  # (B, T, H, W, S)
        masks = torch.softmax(logits, -1).movedim(-1, -3)
        return Reconstruction((masks[..., None, :, :] * slots).sum(-4), masks, slots)

    def predicted_positions(self, feature: torch.Tensor) -> torch.Tensor | None:
        head = self.net.heads["object_decoder" if self.focus else "decoder"]
        if "objects_pos" not in head.mlp_keys:
            return None
        return head(feature, only_mlp=True)["objects_pos"].mean


def _scalar(value: Any) -> torch.Tensor:
    """One of their metrics (tensor, numpy or float) as a detached tensor."""
    if isinstance(value, torch.Tensor):
        return value.detach().float()
    return torch.as_tensor(np.asarray(value, np.float64))


class TheirAgent:
    """Their world model where our probe expects an `Agent`: `cfg` is our config of the same
    model (its batch shape and which outputs it predicts), `wm` theirs."""

    def __init__(
        self,
        wm: nn.Module,
        checkout: authors.Checkout,
        cfg: AgentConfig,
        objects: int,
        device: torch.device,
    ) -> None:
        self.cfg, self.device, self.objects = cfg, device, objects
        self.wm = TheirWorldModel(wm, checkout)
        self.batch_keys = BATCH_KEYS

    def autocast(self) -> contextlib.AbstractContextManager:
        return authors.cuda_shim(self.device)

    def batch_tensors(self, batch: dict[str, Any]) -> dict[str, torch.Tensor]:
        return authors.their_batch(batch, self.objects, self.device)

    def train_world_model(self, data: dict[str, Any]) -> tuple[None, dict[str, torch.Tensor]]:
        """One step of their `WorldModel.update`; their metrics as tensors."""
        with self.autocast():
            _, _, metrics = self.wm.net.update(data)
        return None, {k: _scalar(v) for k, v in metrics.items()}

    def state_dict(self) -> dict[str, Any]:
        return {"wm": self.wm.net.state_dict(), "opt": self.wm.net.model_opt._opt.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.wm.net.load_state_dict(state["wm"])
        self.wm.net.model_opt._opt.load_state_dict(state["opt"])
