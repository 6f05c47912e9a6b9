"""Distributions: straight-through one-hot categoricals and a truncated-normal actor."""

from __future__ import annotations

import torch
from torch import distributions as td
from torch.nn import functional as F


class OneHotST:
    """Independent categoricals over the last axis, sampled as one-hot vectors with
    straight-through gradients (sample + probs - sg(probs))."""

    def __init__(self, logits: torch.Tensor) -> None:
        self.logits = logits
        self.probs = F.softmax(logits, dim=-1)

    def sample(self, generator: torch.Generator | None = None) -> torch.Tensor:
        """A one-hot sample; `generator` None draws from torch's global generator."""
        probs = td.Categorical(logits=self.logits.float()).probs
        flat = probs.reshape(-1, probs.shape[-1])
        index = torch.multinomial(flat, 1, True, generator=generator).reshape(probs.shape[:-1])
        hard = F.one_hot(index, self.logits.shape[-1]).to(self.probs.dtype)
        return hard + self.probs - self.probs.detach()

    def mode(self) -> torch.Tensor:
        hard = F.one_hot(self.logits.argmax(-1), self.logits.shape[-1]).to(self.probs.dtype)
        return hard + self.probs - self.probs.detach()


def categorical_kl(logits_p: torch.Tensor, logits_q: torch.Tensor) -> torch.Tensor:
    """KL(p || q) of independent categoricals (..., vars, classes), summed over vars."""
    logp = F.log_softmax(logits_p.float(), -1)
    logq = F.log_softmax(logits_q.float(), -1)
    return (logp.exp() * (logp - logq)).sum((-2, -1))


class TruncNormalActor:
    """Normal(tanh(mean), std) clipped to (-1, 1) with straight-through gradients, std in
    [min_std, max_std]: DreamerV2's continuous actor."""

    _CLIP = 1.0 - 1e-6

    def __init__(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        self.normal = td.Normal(torch.tanh(mean), std)

    @classmethod
    def from_raw(
        cls, raw: torch.Tensor, min_std: float, max_std: float, form: str = "dreamerv2"
    ) -> TruncNormalActor:
        """dreamerv2: std = (max - min) sigmoid(x + 2) + min, in (min, max);
        softplus_sigmoid (the authors' code): std = max sigmoid(softplus(x) / 2) + min, in
        (max / 2 + min, max + min)."""
        mean, std = raw.chunk(2, -1)
        if form == "softplus_sigmoid":
            std = max_std * torch.sigmoid(F.softplus(std) / 2.0) + min_std
        else:
            std = (max_std - min_std) * torch.sigmoid(std + 2.0) + min_std
        return cls(mean, std)

    def rsample(self, generator: torch.Generator | None = None) -> torch.Tensor:
        """A reparameterised sample; `generator` None draws from torch's global generator."""
        loc, scale = self.normal.loc, self.normal.scale
        x = loc + torch.empty_like(loc).normal_(generator=generator) * scale
        clipped = x.clamp(-self._CLIP, self._CLIP)
        return x + (clipped - x).detach()

    def mode(self) -> torch.Tensor:
        return self.normal.mean

    def entropy(self) -> torch.Tensor:
        return self.normal.entropy().sum(-1)


def symlog(x: torch.Tensor) -> torch.Tensor:
    """sign(x) log(1 + |x|)."""
    return torch.sign(x) * torch.log1p(x.abs())


def symexp(x: torch.Tensor) -> torch.Tensor:
    """The inverse of `symlog`: sign(x) (exp(|x|) - 1)."""
    return torch.sign(x) * torch.expm1(x.abs())


def unit_gaussian_nll(pred: torch.Tensor, target: torch.Tensor, dims: int) -> torch.Tensor:
    """Negative log-likelihood of a unit-variance Gaussian without its constant, summed over
    the last `dims` axes."""
    squared = 0.5 * (pred.float() - target.float()) ** 2
    return squared.sum(tuple(range(-dims, 0))) if dims else squared
