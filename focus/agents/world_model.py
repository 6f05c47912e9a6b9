"""Dreamer's world model: encoder, RSSM, proprio and reward heads, and a decoder (`decoders`):
the global RGB-D image decoder (Dreamer) or FOCUS's object model. Config keys decide whether
the image has its depth channel (`depth`) and where each object's position goes
(`object_pos`: the encoder's MLP, the proprio head's targets, FOCUS's per-object heads)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from focus.agents.config import AgentConfig
from focus.agents.decoders import Decoder, ImageDecoder, Reconstruction
from focus.agents.object_model import ObjectModel
from focus.nets.dists import categorical_kl, symexp, symlog, unit_gaussian_nll
from focus.nets.layers import MLP, ConvEncoder
from focus.nets.rssm import RSSM, State

# What an env observes of a step (the replay keeps all of it); a model reads `batch_keys`.
OBS_KEYS = ("rgb", "depth", "segmentation", "proprio", "object_pos")
STEP_KEYS = ("action", "reward", "is_first")


def uses_object_pos(cfg: AgentConfig) -> bool:
    where = cfg.object_pos
    return where.encoder or where.decoder or where.object_heads


def batch_keys(cfg: AgentConfig) -> tuple[str, ...]:
    """The keys of a training batch (`WorldModel.loss`) of a model of config `cfg`."""
    observed = tuple(k for k in OBS_KEYS if k != "object_pos" or uses_object_pos(cfg))
    return (*observed, *STEP_KEYS)


@dataclass
class WorldModelOutput:
    loss: torch.Tensor
    post: State  # (B, T, ...)
    embed: torch.Tensor  # (B, T, E)
    metrics: dict[str, torch.Tensor]


def kl_loss(post: State, prior: State, rep: float, dyn: float, free: float) -> torch.Tensor:
    """Balanced KL: rep * max(KL(post || sg prior), free) + dyn * max(KL(sg post || prior),
    free), each averaged over batch and time before the free-nats clamp."""
    rep_kl = categorical_kl(post.logits, prior.logits.detach()).mean()
    dyn_kl = categorical_kl(post.logits.detach(), prior.logits).mean()
    free_t = torch.tensor(free, device=rep_kl.device)
    return rep * torch.maximum(rep_kl, free_t) + dyn * torch.maximum(dyn_kl, free_t)


def image_channels(cfg: AgentConfig) -> int:
    """RGB-D, or RGB only (`depth: false`)."""
    return 4 if cfg.depth else 3


def vectors(batch: dict[str, torch.Tensor], positions: bool, log: bool) -> torch.Tensor:
    """The proprio (..., P), then, with `positions`, the object positions (..., N * 3);
    symlog-ed with `log`."""
    parts = [batch["proprio"].float()]
    if positions:
        parts.append(batch["object_pos"].float().flatten(-2))
    vector = torch.cat(parts, -1)
    return symlog(vector) if log else vector


class Encoder(nn.Module):
    """An observation's embedding: a CNN of the image (RGB-D or RGB) and an MLP of the
    proprio, with the objects' positions where `object_pos.encoder` says."""

    def __init__(self, image_size: int, proprio_dim: int, objects: int, cfg: AgentConfig) -> None:
        super().__init__()
        enc = cfg.encoder
        self.depth = cfg.depth
        self.positions, self.log = cfg.object_pos.encoder, cfg.symlog_vectors
        self.cnn = ConvEncoder(image_channels(cfg), enc.cnn_depth, enc.cnn_kernels, image_size)
        vector_dim = proprio_dim + (3 * objects if self.positions else 0)
        self.mlp = MLP(vector_dim, None, enc.mlp.layers, enc.mlp.units)
        self.out_dim = self.cnn.out_dim + self.mlp.out_dim
        # The observations the encoder reads (acting needs nothing else).
        self.keys = ("rgb", "depth", "proprio", *(("object_pos",) if self.positions else ()))
        lo, hi = enc.depth_range
        self.register_buffer("depth_lo", torch.tensor(lo), persistent=False)
        self.register_buffer("depth_hi", torch.tensor(hi), persistent=False)

    def image(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        """uint8 RGB (..., H, W, 3) and metric depth (..., H, W, 1) -> (..., C, H, W) in
        [-0.5, 0.5]: RGB / 255 - 0.5 and depth clipped to the range, then scaled (C = 4), or
        the RGB alone (C = 3, `depth: false`)."""
        rgb = rgb.float() / 255.0 - 0.5
        if not self.depth:
            return rgb.movedim(-1, -3)
        depth = depth.float().clamp(self.depth_lo, self.depth_hi)
        depth = (depth - self.depth_lo) / (self.depth_hi - self.depth_lo) - 0.5
        return torch.cat([rgb, depth], -1).movedim(-1, -3)

    def vector(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """The MLP's input of a batch of observations."""
        return vectors(batch, self.positions, self.log)

    def forward(self, image: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
        return torch.cat([self.cnn(image), self.mlp(vector)], -1)


class WorldModel(nn.Module):
    def __init__(
        self, image_size: int, proprio_dim: int, objects: int, action_dim: int, cfg: AgentConfig
    ) -> None:
        super().__init__()
        self.cfg = cfg
        self.objects = objects
        self.encoder = Encoder(image_size, proprio_dim, objects, cfg)
        self.embed_dim = self.encoder.out_dim
        r = cfg.rssm
        self.rssm = RSSM(
            self.embed_dim, action_dim, r.deter, r.hidden, r.stoch, r.classes, r.gru_bias
        )
        feature = self.rssm.feature_dim
        heads = cfg.heads
        # Dreamer's MLP decoder: the proprio, and the positions where `object_pos.decoder`.
        self.vector_targets = cfg.object_pos.decoder
        vector_dim = proprio_dim + (3 * objects if self.vector_targets else 0)
        self.proprio_head = MLP(feature, vector_dim, heads.layers, heads.units)
        self.proprio_head_symlog = cfg.proprio_head_symlog_input
        self.reward_head = MLP(feature, 1, heads.layers, heads.units).zero_output()
        self.decoder: Decoder = (
            ObjectModel(feature, objects + 1, image_channels(cfg), cfg)
            if cfg.world_model == "focus"
            else ImageDecoder(feature, image_channels(cfg), cfg)
        )

    def image(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        return self.encoder.image(rgb, depth)

    def reward(self, feature: torch.Tensor) -> torch.Tensor:
        return self.reward_head(feature).squeeze(-1)

    def observe(self, batch: dict[str, torch.Tensor]) -> tuple[State, State, torch.Tensor]:
        """Posterior and prior states (B, T, ...) of a batch (keys as in `loss`) and its
        embedding."""
        return self._observe(self.image(batch["rgb"], batch["depth"]), batch)

    def _observe(
        self, image: torch.Tensor, batch: dict[str, torch.Tensor]
    ) -> tuple[State, State, torch.Tensor]:
        embed = self.encoder(image, self.encoder.vector(batch))
        start = self.rssm.initial(embed.shape[0], embed.device)
        post, prior = self.rssm.observe(embed, batch["action"], batch["is_first"], start)
        return post, prior, embed

    def open_loop(self, batch: dict[str, torch.Tensor], context: int) -> State:
        """States (B, T, ...) that see the first `context` observations (posterior), then
        only the recorded actions (the prior's mode): the model's prediction of the rest."""
        post, _, _ = self.observe({k: v[:, :context] for k, v in batch.items()})
        state = post.map(lambda x: x[:, -1])
        states = [post]
        for t in range(context, batch["action"].shape[1]):
            state = self.rssm.img_step(state, batch["action"][:, t], sample=False)
            states.append(state.map(lambda x: x[:, None]))
        return State(
            torch.cat([s.deter for s in states], 1),
            torch.cat([s.stoch for s in states], 1),
            torch.cat([s.logits for s in states], 1),
        )

    def reconstruct(self, feature: torch.Tensor) -> Reconstruction:
        """The decoded image of features (..., F)."""
        return self.decoder.reconstruct(feature)

    def predicted_positions(self, feature: torch.Tensor) -> torch.Tensor | None:
        """The objects' positions (..., N, 3), metres, that features (..., F) predict: FOCUS's
        per-object heads, or the proprio head's position targets; None where neither."""
        if isinstance(self.decoder, ObjectModel) and self.decoder.position_head is not None:
            predicted = self.decoder.positions(self.decoder.latents(feature))
        elif self.vector_targets:
            flat = self.vector_prediction(feature)[..., -3 * self.objects :]
            predicted = flat.reshape(*flat.shape[:-1], self.objects, 3)
        else:
            return None
        return symexp(predicted) if self.cfg.symlog_vectors else predicted

    def vector_prediction(self, feature: torch.Tensor) -> torch.Tensor:
        """The proprio head's prediction (`vectors`' layout) from features (..., F), which it
        reads symlog-ed with `proprio_head_symlog_input` (the authors' code)."""
        return self.proprio_head(symlog(feature) if self.proprio_head_symlog else feature)

    def compile(self) -> None:
        """Compiles (torch.compile) the convolutional encoder and decoder, where an update
        spends most of its compute. With static shapes: a run meets a few batch shapes (the
        update's, acting's, evaluating's), each compiled once. Left to torch's default, the
        second shape recompiles the encoder for symbolic shapes, which cost 27 CPU s against
        6 s for a static recompile (acting after an update, small preset, CPU, 2026-12-23)."""
        self.encoder.cnn.compile(dynamic=False)
        self.decoder.net.compile(dynamic=False)

    def loss(self, batch: dict[str, torch.Tensor]) -> WorldModelOutput:
        """batch (`batch_keys`): rgb (B,T,H,W,3) uint8, depth (B,T,H,W,1), segmentation
        (B,T,H,W), proprio (B,T,P), object_pos (B,T,N,3) where the config uses it, action
        (B,T,A) = the action that led to each observation, reward (B,T), is_first (B,T)."""
        cfg = self.cfg.loss
        image = self.image(batch["rgb"], batch["depth"])
        post, prior, embed = self._observe(image, batch)
        feature = post.feature()
        kl = kl_loss(post, prior, cfg.kl_rep, cfg.kl_dyn, cfg.free_nats)
        targets = vectors(batch, self.vector_targets, self.cfg.symlog_vectors)
        proprio = unit_gaussian_nll(self.vector_prediction(feature), targets, 1).mean()
        reward_in = feature if self.cfg.reward_grad else feature.detach()
        reward = unit_gaussian_nll(self.reward(reward_in), batch["reward"], 0).mean()
        metrics = {"kl": kl, "proprio_loss": proprio, "reward_loss": reward}
        loss = kl + cfg.proprio * proprio + cfg.reward * reward
        terms = self.decoder.loss(feature, image, batch)
        for name, (scale, value) in terms.items():
            metrics[name] = value
            loss = loss + scale * value
        metrics["model_loss"] = loss
        return WorldModelOutput(loss=loss, post=post, embed=embed, metrics=metrics)
