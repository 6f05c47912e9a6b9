"""The decoder interface of a world model, and Dreamer's decoder behind it.

A decoder turns RSSM features into images. The world model asks it for two things: its loss
terms on a batch and its reconstruction of features. Dreamer's decoder (here) predicts the
whole RGB-D image; FOCUS's object model (`focus.agents.object_model`) predicts one masked
RGB-D image per object slot.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from focus.agents.config import AgentConfig
from focus.nets.dists import unit_gaussian_nll
from focus.nets.layers import ConvDecoder

# name -> (scale, value): the world model adds scale * value to its loss, logs value as name.
LossTerms = dict[str, tuple[float, torch.Tensor]]


@dataclass
class Reconstruction:
    """What a world model's decoder says about its features, in the model's image space."""

    image: torch.Tensor  # (..., C, H, W) RGB-D or RGB in [-0.5, 0.5]; FOCUS: mask-weighted
    masks: torch.Tensor | None  # FOCUS: (..., slots, H, W) softmax over slots, else None
    slots: torch.Tensor | None  # FOCUS: (..., slots, C, H, W) each slot's image, else None


class Decoder(nn.Module):
    """Features (..., F) -> images. `net` is the transposed-convolution stack, the bulk of
    the decoder's compute (what `WorldModel.compile` compiles)."""

    net: ConvDecoder

    def loss(
        self, feature: torch.Tensor, image: torch.Tensor, batch: dict[str, torch.Tensor]
    ) -> LossTerms:
        """The decoder's loss terms. feature (B, T, F), image (B, T, C, H, W) in the model's
        image space, batch the training batch (segmentation (B, T, H, W) object ids, ...)."""
        raise NotImplementedError

    def reconstruct(self, feature: torch.Tensor) -> Reconstruction:
        raise NotImplementedError


class ImageDecoder(Decoder):
    """Dreamer's global image decoder, trained with a unit-Gaussian likelihood."""

    def __init__(self, feature_dim: int, channels: int, cfg: AgentConfig) -> None:
        super().__init__()
        dec = cfg.decoder
        self.net = ConvDecoder(feature_dim, channels, dec.cnn_depth, dec.cnn_kernels)
        self.scale = cfg.loss.image

    def loss(
        self, feature: torch.Tensor, image: torch.Tensor, batch: dict[str, torch.Tensor]
    ) -> LossTerms:
        return {"image_loss": (self.scale, unit_gaussian_nll(self.net(feature), image, 3).mean())}

    def reconstruct(self, feature: torch.Tensor) -> Reconstruction:
        return Reconstruction(self.net(feature), None, None)
