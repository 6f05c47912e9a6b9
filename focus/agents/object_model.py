"""FOCUS's object-centric decoder: object latents, object decoder, and their two losses.

Object i in 0..N (N = the background, the "special object") gets the latent
s^i = extractor([feature, one-hot(i)]); the decoder maps every latent, in one batched call,
to a masked image reconstruction (RGB-D or RGB) and one mask logit per pixel. With
`object_pos.object_heads` (the authors' code), each object's latent, the background's
excluded, also predicts that object's 3-D position, its loss reaching the RSSM (averaged
over the objects, or summed as the authors' code does: `objects.position_loss_objects`).
"""

from __future__ import annotations

import torch
from torch.nn import functional as F

from focus.agents.config import AgentConfig
from focus.agents.decoders import Decoder, LossTerms, Reconstruction
from focus.nets.dists import symlog, unit_gaussian_nll
from focus.nets.layers import MLP, ConvDecoder


class ObjectModel(Decoder):
    def __init__(self, feature_dim: int, slots: int, channels: int, cfg: AgentConfig) -> None:
        super().__init__()
        self.slots, self.channels = slots, channels
        objects = cfg.objects
        extractor = objects.extractor
        self.extractor = MLP(
            feature_dim + slots,
            objects.latent,
            extractor.layers,
            extractor.units,
            objects.extractor_act,
        )
        self.net = ConvDecoder(
            objects.latent,
            channels + 1,
            objects.decoder_depth,
            cfg.decoder.cnn_kernels,
            objects.decoder_linear,
        )
        self.position_head = (
            MLP(objects.latent, 3, cfg.heads.layers, cfg.heads.units)
            if cfg.object_pos.object_heads
            else None
        )
        self.symlog_positions = cfg.symlog_vectors
        self.sum_objects = objects.position_loss_objects == "sum"
        self.scales = cfg.loss
        self.register_buffer("one_hot", torch.eye(slots), persistent=False)

    def latents(self, feature: torch.Tensor) -> torch.Tensor:
        """(..., F) -> (..., slots, latent)."""
        lead = feature.shape[:-1]
        expanded = feature[..., None, :].expand(*lead, self.slots, feature.shape[-1])
        ids = self.one_hot.expand(*lead, self.slots, self.slots)
        return self.extractor(torch.cat([expanded, ids], -1))

    def decode(self, latents: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(..., slots, latent) -> images (..., slots, C, H, W) and mask logits
        (..., slots, H, W), all slots folded into the batch of one decoder call."""
        out = self.net(latents)
        return out[..., : self.channels, :, :], out[..., self.channels, :, :]

    def positions(self, latents: torch.Tensor) -> torch.Tensor:
        """(..., slots, latent) -> each object's predicted position (..., slots - 1, 3), in
        symlog space where `symlog_vectors`."""
        assert self.position_head is not None
        return self.position_head(latents[..., :-1, :])

    def loss(
        self, feature: torch.Tensor, image: torch.Tensor, batch: dict[str, torch.Tensor]
    ) -> LossTerms:
        latents = self.latents(feature)
        images, logits = self.decode(latents)
        segmentation = batch["segmentation"]
        terms = {
            "mask_loss": (self.scales.mask, mask_loss(logits, segmentation)),
            "object_recon_loss": (
                self.scales.object_recon,
                masked_recon_loss(images, image, segmentation),
            ),
        }
        if self.position_head is not None:
            target = batch["object_pos"].float()
            target = symlog(target) if self.symlog_positions else target
            error = unit_gaussian_nll(self.positions(latents), target, 1)  # (..., N)
            error = error.sum(-1).mean() if self.sum_objects else error.mean()
            terms["object_pos_loss"] = (self.scales.object_pos, error)
        return terms

    def reconstruct(self, feature: torch.Tensor) -> Reconstruction:
        """The slots combined by their masks (softmax over slots), and both."""
        slots, logits = self.decode(self.latents(feature))
        masks = torch.softmax(logits.float(), dim=-3)
        image = (masks[..., None, :, :] * slots.float()).sum(-4)
        return Reconstruction(image, masks, slots)


def mask_loss(logits: torch.Tensor, segmentation: torch.Tensor) -> torch.Tensor:
    """Per-pixel softmax cross-entropy over the slots against the true object id; summed over
    pixels, averaged over the leading dims. logits (..., slots, H, W), segmentation (..., H, W)."""
    slots, height, width = logits.shape[-3:]
    flat_logits = logits.reshape(-1, slots, height, width).float()
    flat_target = segmentation.reshape(-1, height, width).long()
    per_pixel = F.cross_entropy(flat_logits, flat_target, reduction="none")
    return per_pixel.sum((-2, -1)).mean()


def masked_recon_loss(
    prediction: torch.Tensor, image: torch.Tensor, segmentation: torch.Tensor
) -> torch.Tensor:
    """Unit-Gaussian NLL of m^i * prediction^i against m^i * image, summed over pixels and
    channels, averaged over slots and leading dims. prediction (..., slots, C, H, W),
    image (..., C, H, W), segmentation (..., H, W)."""
    slots = prediction.shape[-4]
    masks = F.one_hot(segmentation.long(), slots).movedim(-1, -3).to(prediction.dtype)
    masks = masks[..., None, :, :]  # (..., slots, 1, H, W)
    error = masks * (prediction - image[..., None, :, :, :])
    return (0.5 * error.float() ** 2).sum((-3, -2, -1)).mean()
