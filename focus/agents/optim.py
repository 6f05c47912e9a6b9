"""The optimiser of every learned part (AdamW) and one clipped step of it."""

from __future__ import annotations

from collections.abc import Iterator

import torch
from torch import nn

from focus.agents.config import OptimConfig


def make_optimizer(params: Iterator[nn.Parameter], cfg: OptimConfig) -> torch.optim.Optimizer:
    """AdamW; its decay shrinks the weights by lr * weight_decay a step, or, with
    `decay_per_step` (the authors' code), by weight_decay a step whatever the lr."""
    decay = cfg.weight_decay / cfg.lr if cfg.decay_per_step else cfg.weight_decay
    return torch.optim.AdamW(params, lr=cfg.lr, eps=cfg.eps, weight_decay=decay)


def optimize(optimizer: torch.optim.Optimizer, loss: torch.Tensor, clip: float) -> torch.Tensor:
    """One step on `loss`: gradients of the optimiser's parameters, their norm clipped to
    `clip`; returns the norm before clipping."""
    params = [p for group in optimizer.param_groups for p in group["params"]]
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    norm = nn.utils.clip_grad_norm_(params, clip)
    optimizer.step()
    return norm
