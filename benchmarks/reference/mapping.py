"""Their world model's parameter names, mapped to ours: every parameter of both sides, with
how one of ours is made of theirs (`Pair.join`).

Joins:
- `same`: one tensor each, equal shapes;
- `rows`: ours is theirs stacked along dim 0 (our one vector head's output layer is their
  `dense_proprio` and `dense_objects_pos` layers, in our target order: proprio, positions);
- `encoder_cols`: the encoder MLP's first weight; their input is (positions, proprio) in their
  key order, ours (proprio, positions), so ours = theirs with the two column blocks swapped.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from focus.errors import FocusError

# Their layer of our vector head's output layer: one layer per key on their side (`rows`).
VECTOR_OUT = "<their dense_proprio and dense_objects_pos>"


@dataclass(frozen=True)
class Pair:
    ours: str
    theirs: tuple[str, ...]
    join: str  # same | rows | encoder_cols
    group: str  # the module whose gradient norm the parity check reports


def _linears(module: nn.Module, prefix: str) -> list[str]:
    """Our names of the linear / conv layers of a Sequential `module`, in order."""
    kinds = (nn.Linear, nn.Conv2d, nn.ConvTranspose2d)
    return [f"{prefix}.{name}" for name, m in module.named_children() if isinstance(m, kinds)]


def _their_mlp(prefix: str, layers: int, out: str | None) -> list[str]:
    """Their MLP's layers (agent/utils.py MLP): dense0..dense{L-1}, then `out`."""
    return [f"{prefix}.dense{i}" for i in range(layers)] + ([out] if out else [])


def _their_convs(prefix: str, kernels: int) -> list[str]:
    """Their conv stacks: (conv, NormLayer, act) per layer, so convs at 0, 3, 6, ..."""
    return [f"{prefix}.{3 * i}" for i in range(kernels)]


def _pairs(ours: list[str], theirs: list[str], group: str) -> list[tuple[str, str, str]]:
    if len(ours) != len(theirs):
        raise FocusError(f"{group}: {len(ours)} layers of ours, {len(theirs)} of theirs")
    return [(o, t, group) for o, t in zip(ours, theirs, strict=True)]


def layer_pairs(wm: nn.Module, model: str) -> list[tuple[str, str, str]]:
    """(our layer, their layer, group) for every layer with parameters: our world model `wm`
    (focus.agents.world_model.WorldModel) against their OCWorldModel / WorldModel."""
    enc, cfg = wm.encoder, wm.cfg
    kernels = len(cfg.encoder.cnn_kernels)
    heads = cfg.heads.layers
    layers = _pairs(
        _linears(enc.cnn.net, "encoder.cnn.net"),
        _their_convs("encoder._conv_model", kernels),
        "encoder",
    )
    layers += _pairs(
        _linears(enc.mlp, "encoder.mlp"),
        _their_mlp("encoder._mlp_model", cfg.encoder.mlp.layers, None),
        "encoder",
    )
    rssm = [
        ("rssm.img_in.0", "rssm._img_in.0"),
        ("rssm.gru.linear", "rssm._cell._layer"),
        ("rssm.gru.norm", "rssm._cell._norm"),
        ("rssm.prior_head.0", "rssm._ensemble_img_out.0.0"),
        ("rssm.prior_head.2", "rssm._ensemble_img_dist.0"),
        ("rssm.post_head.0", "rssm._obs_out.0"),
        ("rssm.post_head.2", "rssm._obs_dist"),
    ]
    layers += [(o, t, "rssm") for o, t in rssm]
    proprio = _linears(wm.proprio_head, "proprio_head")
    layers += _pairs(
        proprio[:-1], _their_mlp("heads.decoder._mlp_model", heads, None), "proprio_head"
    )
    layers.append((proprio[-1], VECTOR_OUT, "proprio_head"))
    layers += _pairs(
        _linears(wm.reward_head, "reward_head"),
        _their_mlp("heads.reward", heads, "heads.reward._out._out"),
        "reward_head",
    )
    dec = wm.decoder
    if model == "focus":
        extractor = _their_mlp(
            "heads.object_decoder._object_extractor",
            cfg.objects.extractor.layers,
            "heads.object_decoder._object_extractor._out._out",
        )
        layers += _pairs(_linears(dec.extractor, "decoder.extractor"), extractor, "extractor")
        layers += _pairs(
            _linears(dec.net.net, "decoder.net.net"),
            _their_convs("heads.object_decoder._conv_model", kernels),
            "object_decoder",
        )
        if dec.position_head is not None:
            layers += _pairs(
                _linears(dec.position_head, "decoder.position_head"),
                _their_mlp(
                    "heads.object_decoder._mlp_model",
                    heads,
                    "heads.object_decoder.dense_objects_pos._out",
                ),
                "position_head",
            )
    else:
        layers.append(("decoder.net.linear", "heads.decoder._conv_in.0", "image_decoder"))
        layers += _pairs(
            _linears(dec.net.net, "decoder.net.net"),
            _their_convs("heads.decoder._conv_model", kernels),
            "image_decoder",
        )
    return layers


def parameter_map(
    ours: nn.Module, theirs: nn.Module, model: str, strict: bool = True
) -> tuple[list[Pair], list[str]]:
    """Every parameter of our world model `ours`, each made of theirs, and the problems: a
    parameter of either side left over, or a shape that disagrees. `strict` raises on any;
    otherwise the pairs keep only the parameters both sides have."""
    our_params = dict(ours.named_parameters())
    their_params = dict(theirs.named_parameters())
    vector_out = ["heads.decoder.dense_proprio._out"]
    if ours.vector_targets:
        vector_out.append("heads.decoder.dense_objects_pos._out")
    pairs = []
    for our_layer, their_layer, group in layer_pairs(ours, model):
        for kind in ("weight", "bias"):
            name = f"{our_layer}.{kind}"
            if their_layer == VECTOR_OUT:
                pairs.append(Pair(name, tuple(f"{t}.{kind}" for t in vector_out), "rows", group))
            elif our_layer == "encoder.mlp.0" and ours.encoder.positions and kind == "weight":
                pairs.append(Pair(name, (f"{their_layer}.{kind}",), "encoder_cols", group))
            elif name in our_params or f"{their_layer}.{kind}" in their_params:
                pairs.append(Pair(name, (f"{their_layer}.{kind}",), "same", group))
    problems = _check(pairs, our_params, their_params, ours)
    if problems and strict:
        raise FocusError("parameter map: " + "; ".join(problems))
    both = [p for p in pairs if p.ours in our_params and all(t in their_params for t in p.theirs)]
    return both, problems


def _check(
    pairs: list[Pair],
    our_params: dict[str, torch.Tensor],
    their_params: dict[str, torch.Tensor],
    ours: nn.Module,
) -> list[str]:
    mapped_ours = [p.ours for p in pairs]
    mapped_theirs = [t for p in pairs for t in p.theirs]
    problems = []
    for side, mapped, params in (
        ("ours", mapped_ours, our_params),
        ("theirs", mapped_theirs, their_params),
    ):
        missing = sorted(set(mapped) - set(params))
        left = sorted(set(params) - set(mapped))
        twice = sorted({n for n in mapped if mapped.count(n) > 1})
        problems += [f"{side} has no {n}" for n in missing]
        problems += [f"{side}' {n} is not mapped" for n in left]
        problems += [f"{side}' {n} is mapped twice" for n in twice]
    for pair in pairs:
        if pair.ours in our_params and all(t in their_params for t in pair.theirs):
            made = join(pair, [their_params[t].detach() for t in pair.theirs], ours)
            if made.shape != our_params[pair.ours].shape:
                problems.append(
                    f"{pair.ours} {tuple(our_params[pair.ours].shape)} <- {pair.theirs} "
                    f"{tuple(made.shape)}"
                )
    return problems


def _position_columns(ours: nn.Module) -> int:
    return 3 * ours.objects


def join(pair: Pair, tensors: list[torch.Tensor], ours: nn.Module) -> torch.Tensor:
    """Our parameter `pair.ours` made of their tensors."""
    if pair.join == "same":
        return tensors[0]
    if pair.join == "rows":
        return torch.cat(tensors, 0)
    if pair.join == "encoder_cols":
        split = _position_columns(ours)
        weight = tensors[0]
        return torch.cat([weight[:, split:], weight[:, :split]], 1)
    raise FocusError(f"unknown join {pair.join}")


def split(pair: Pair, tensor: torch.Tensor, ours: nn.Module, shapes: list[torch.Size]) -> list:
    """The inverse of `join`: their tensors (of `shapes`) made of our parameter."""
    if pair.join == "same":
        return [tensor]
    if pair.join == "rows":
        return list(torch.split(tensor, [s[0] for s in shapes], 0))
    if pair.join == "encoder_cols":
        positions = _position_columns(ours)
        proprio = tensor.shape[1] - positions
        return [torch.cat([tensor[:, proprio:], tensor[:, :proprio]], 1)]
    raise FocusError(f"unknown join {pair.join}")


@torch.no_grad()
def copy_ours_to_theirs(ours: nn.Module, theirs: nn.Module, pairs: list[Pair]) -> None:
    """Sets every parameter of theirs from ours (the same weights on both sides); one of
    theirs with no counterpart (`parameter_map(strict=False)`'s problems) is set to zero,
    where theirs computes what ours does (their GRU's bias, before `rssm.gru_bias`)."""
    our_params = dict(ours.named_parameters())
    their_params = dict(theirs.named_parameters())
    mapped = {t for pair in pairs for t in pair.theirs}
    for name, param in their_params.items():
        if name not in mapped:
            param.zero_()
    for pair in pairs:
        shapes = [their_params[t].shape for t in pair.theirs]
        for name, value in zip(
            pair.theirs, split(pair, our_params[pair.ours], ours, shapes), strict=True
        ):
            their_params[name].copy_(value)


def their_gradients(
    theirs: nn.Module, pairs: list[Pair], ours: nn.Module
) -> dict[str, torch.Tensor]:
    """Their gradients, joined into our parameters' shapes (by our names)."""
    params = dict(theirs.named_parameters())
    grads = {}
    for pair in pairs:
        parts = [
            params[t].grad if params[t].grad is not None else torch.zeros_like(params[t])
            for t in pair.theirs
        ]
        grads[pair.ours] = join(pair, parts, ours)
    return grads
