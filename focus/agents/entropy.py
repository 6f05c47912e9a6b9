"""Particle-based entropy: each point's reward is log(1 + mean distance to its k nearest
neighbours within the set, itself included). Distances are computed one block of rows at a
time so that no M x M matrix is ever held."""

from __future__ import annotations

import torch

_BYTES_PER_DISTANCE = 4 * 3  # float32 distances plus the temporaries of cdist and topk


def chunk_rows(points: int, budget_mb: int) -> int:
    """How many rows of the distance matrix fit in `budget_mb`."""
    return max(1, (budget_mb * 2**20) // (points * _BYTES_PER_DISTANCE))


@torch.no_grad()
def pbe_reward(points: torch.Tensor, k: int, budget_mb: int) -> torch.Tensor:
    """(M, D) -> (M,) rewards, in float32.

    Squared distances come from |a|^2 + |b|^2 - 2 a.b with the norms computed once, so each
    block costs one (rows, M) matrix (torch.cdist would copy all M points again per block);
    the k nearest are picked on squared distances and only they are square-rooted.
    """
    points = points.float()
    total = points.shape[0]
    k = min(k, total)
    rows = chunk_rows(total, budget_mb)
    squared = points.square().sum(-1)
    rewards = torch.empty(total, device=points.device)
    for start in range(0, total, rows):
        block = points[start : start + rows]
        distances = torch.addmm(squared[None, :], block, points.T, alpha=-2.0)
        distances += squared[start : start + rows, None]
        nearest = distances.topk(k, dim=-1, largest=False).values.clamp_(min=0).sqrt_()
        rewards[start : start + rows] = torch.log1p(nearest.mean(-1))
    return rewards


def pbe_reward_bruteforce(points: torch.Tensor, k: int) -> torch.Tensor:
    """Reference: the full distance matrix at once (tests only use small M)."""
    distances = torch.cdist(points.float(), points.float())
    return torch.log1p(distances.topk(min(k, len(points)), -1, largest=False).values.mean(-1))
