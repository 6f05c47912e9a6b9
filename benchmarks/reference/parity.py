"""Parity on one fixed batch: our world model and theirs with the same weights, the same
batch of our probe data and the same stochastic draws; every loss term and each module's
gradient norm side by side.

Draws. Both sides sample their categorical states through `torch.multinomial` (ours in
`OneHotST.sample`, theirs in torch's `OneHotCategorical.sample`), prior first, then the
posterior, at every step. `shared_draws` replaces it, while active, by an inverse-CDF draw
whose uniform numbers depend only on the call's index: the k-th draw of either side uses the
same numbers, so equal probabilities give equal samples. The straight-through gradient is
each side's own (probs - sg(probs) on both).

Constants. Their Gaussian likelihoods keep the normaliser (0.5 log 2 pi per element), and
their object decoder scores m * prediction against the whole image, not m * image: pixels
outside a slot's mask add 0.5 x^2 there. Neither depends on a parameter (no gradient); the
check subtracts both from their values and reports them (`Row.constant`).

Tolerance. Two float32 computations of one function differ by at most the sum of their
rounding errors. Each side's rounding error is measured against its own float64 run on the
same batch, weights and draws (`in_float64`: float64 throughout, our loss reductions'
`.float()` casts included); a term's tolerance is twice that sum (the error
depends on the order of operations, which the float64 run does not share) and at least 64
units of float32 roundoff.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from benchmarks.reference import authors, mapping
from focus.agents import load_agent_config, make_agent
from focus.agents.config import AgentConfig
from focus.agents.world_model import WorldModel, vectors
from focus.data import Replay
from focus.nets.dists import categorical_kl, unit_gaussian_nll
from focus.probe.config import PROBE_MODELS
from focus.probe.train import ProbeData, spaces
from focus.protocols import load_protocol

FLOAT32_ROUNDOFF = 2.0**-24
TOLERANCE_FLOOR = 64 * FLOAT32_ROUNDOFF
HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)
PROTOCOL, PRESET = "code", "small"  # the reading of the authors' code, at the probe's size


@contextlib.contextmanager
def shared_draws(seed: int) -> Iterator[None]:
    """`torch.multinomial` as an inverse-CDF draw of uniforms seeded by `seed` and the call's
    index (module docstring)."""
    original = torch.multinomial
    calls = itertools.count()

    def draw(probs: torch.Tensor, num_samples: int, replacement: bool = False, **_: Any):
        generator = torch.Generator().manual_seed(seed * 1_000_003 + next(calls))
        flat = probs.reshape(-1, probs.shape[-1]).detach().double().cpu()
        u = torch.rand(flat.shape[0], num_samples, generator=generator, dtype=torch.float64)
        cdf = flat.cumsum(-1)
        index = torch.searchsorted(cdf, u * cdf[:, -1:]).clamp_max(flat.shape[-1] - 1)
        return index.to(probs.device)

    torch.multinomial = draw  # type: ignore[assignment]
    try:
        yield
    finally:
        torch.multinomial = original  # type: ignore[assignment]


@contextlib.contextmanager
def in_float64() -> Iterator[None]:
    """While active, new tensors default to float64 and `Tensor.float()` gives float64 (the
    reference runs: no float32 rounding anywhere on either side)."""
    original, default = torch.Tensor.float, torch.get_default_dtype()

    def double(self: torch.Tensor, *args: Any, **kwargs: Any) -> torch.Tensor:
        return self.double(*args, **kwargs)

    torch.Tensor.float = double  # type: ignore[method-assign]
    torch.set_default_dtype(torch.float64)
    try:
        yield
    finally:
        torch.Tensor.float = original  # type: ignore[method-assign]
        torch.set_default_dtype(default)


@dataclass
class Measured:
    """One side on one batch: its loss terms (as each enters its model loss) and gradient
    norms per module group (`mapping.Pair.group`, and `all`)."""

    terms: dict[str, float]
    grads: dict[str, float]
    samples: torch.Tensor  # the posterior's one-hot states, to check the draws agreed


def group_norms(grads: dict[str, torch.Tensor | None], groups: dict[str, str]) -> dict:
    squares: dict[str, float] = {}
    for name, grad in grads.items():
        value = 0.0 if grad is None else float(grad.double().pow(2).sum())
        squares[groups[name]] = squares.get(groups[name], 0.0) + value
    norms = {f"grad_norm/{k}": math.sqrt(v) for k, v in sorted(squares.items())}
    return {**norms, "grad_norm/all": math.sqrt(sum(squares.values()))}


def _our_batch(batch: dict[str, np.ndarray], dtype: torch.dtype, device) -> dict:
    out = {k: torch.as_tensor(np.asarray(v), device=device) for k, v in batch.items()}
    for key in ("action", "reward", "proprio", "object_pos", "depth"):
        if key in out:
            out[key] = out[key].to(dtype)
    return out


def measure_ours(
    wm: WorldModel, batch: dict[str, np.ndarray], pairs: list[mapping.Pair], seed: int
) -> Measured:
    """Our terms: the model's own loss metrics, scaled as they enter its loss; the KL's value
    KL(post || prior) and the proprio head's two target blocks apart (Dreamer's one head
    predicts the proprio and, under `code`, the positions; theirs has a layer for each)."""
    param = next(wm.parameters())
    data = _our_batch(batch, param.dtype, param.device)
    scales = wm.cfg.loss
    wm.zero_grad(set_to_none=True)
    with shared_draws(seed), torch.no_grad():
        post, prior, _ = wm.observe(data)  # the loss's states (same draws), with the prior
    with shared_draws(seed):
        out = wm.loss(data)
    out.loss.backward()
    m = out.metrics
    terms = {
        "model_loss": float(out.loss),
        "kl_loss": float(m["kl"]),
        "kl_value": float(categorical_kl(post.logits, prior.logits).mean()),
        "reward": scales.reward * float(m["reward_loss"]),
    }
    proprio = data["proprio"].shape[-1]
    with torch.no_grad():
        pred = wm.vector_prediction(post.feature())
        target = vectors(data, wm.vector_targets, wm.cfg.symlog_vectors)
        block = {"proprio": slice(0, proprio), "objects_pos": slice(proprio, None)}
        for name in ("proprio", "objects_pos") if wm.vector_targets else ("proprio",):
            part = unit_gaussian_nll(pred[..., block[name]], target[..., block[name]], 1)
            terms[name] = scales.proprio * float(part.mean())
    if "image_loss" in m:
        terms["rgb"] = scales.image * float(m["image_loss"])
    if "mask_loss" in m:
        terms["segmentation"] = scales.mask * float(m["mask_loss"])
        terms["rgb"] = scales.object_recon * float(m["object_recon_loss"])
    if "object_pos_loss" in m:
        terms["objects_pos"] = scales.object_pos * float(m["object_pos_loss"])
    groups = {p.ours: p.group for p in pairs}
    grads = group_norms({n: p.grad for n, p in wm.named_parameters()}, groups)
    return Measured(terms, grads, post.stoch.detach())


def their_constants(data: dict[str, Any], model: str) -> dict[str, float]:
    """What their terms add to ours with no parameter in it (module docstring): the Gaussian
    normalisers and, for FOCUS, the unmasked target's pixels outside each slot's mask."""
    image = data["rgb"].double() / 255.0 - 0.5  # (B, T, C, H, W), their preprocess
    constants = {"reward": HALF_LOG_2PI, "rgb": HALF_LOG_2PI * image[0, 0].numel()}
    if model == "focus":
        masks = data["segmentation"].double()  # (B, T, S, H, W) one-hot
        outside = ((1.0 - masks[:, :, :, None]) * image[:, :, None] ** 2).sum((-3, -2, -1))
        constants["rgb"] += float(0.5 * outside.mean())
    constants["model_loss"] = sum(constants.values())
    return constants


def measure_theirs(
    theirs: nn.Module,
    ours: WorldModel,
    batch: dict[str, np.ndarray],
    pairs: list[mapping.Pair],
    seed: int,
) -> tuple[Measured, dict[str, float]]:
    """Their terms (`loss_scales` applied, constants subtracted) and gradient norms, joined
    into our parameters by `pairs`; and the constants."""
    param = next(theirs.parameters())
    data = authors.their_batch(batch, ours.objects, param.device)
    for key in ("objects_pos", "reward", "proprio", "action"):
        data[key] = data[key].to(param.dtype)
    constants = their_constants(data, "focus" if "object_decoder" in theirs.heads else "dreamer")
    scales = theirs.cfg.loss_scales
    theirs.zero_grad(set_to_none=True)
    with authors.cuda_shim(param.device), shared_draws(seed):
        loss, _, outs, metrics = theirs.loss(data)
    loss.backward()
    terms = {"model_loss": float(loss), "kl_value": float(metrics["model_kl"])}
    for name, value in metrics.items():
        if name.endswith("_loss") and name != "model_loss":
            key = name[: -len("_loss")]
            terms["kl_loss" if key == "kl" else key] = float(scales.get(key, 1.0) * value)
    terms = {k: v - constants.get(k, 0.0) for k, v in terms.items()}
    groups = {p.ours: p.group for p in pairs}
    grads = group_norms(dict(mapping.their_gradients(theirs, pairs, ours)), groups)
    return Measured(terms, grads, outs["post"]["stoch"].detach()), constants


@dataclass
class Row:
    model: str
    term: str
    ours: float
    theirs: float  # their value less `constant`
    constant: float
    rel_diff: float
    tolerance: float

    @property
    def agrees(self) -> bool:
        return self.rel_diff <= self.tolerance


def rel_diff(a: float, b: float, scale: float = 0.0) -> float:
    """|a - b| relative to the larger of |a|, |b| and `scale` (a term's subtracted constant:
    their computed value, which the rounding is relative to)."""
    size = max(abs(a), abs(b), abs(scale))
    return abs(a - b) / size if size > 0 else 0.0


def tolerance(
    ours32: float, ours64: float, theirs32: float, theirs64: float, scale: float = 0.0
) -> float:
    """Twice the two sides' float32 rounding errors, each against its own float64 run, and
    at least `TOLERANCE_FLOOR` (module docstring)."""
    errors = rel_diff(ours32, ours64, scale) + rel_diff(theirs32, theirs64, scale)
    return max(2 * errors, TOLERANCE_FLOOR)


def compare(
    model: str,
    ours: WorldModel,
    theirs: nn.Module,
    pairs: list[mapping.Pair],
    batch: dict[str, np.ndarray],
    seed: int,
) -> tuple[list[Row], dict[str, Any]]:
    """Every term and gradient-norm group of both sides on `batch`, in float32 with the
    tolerance from float64 copies; and what else was checked (draws agreed, constants)."""
    runs = {}
    for dtype in (torch.float32, torch.float64):
        mine, yours = copy.deepcopy(ours).to(dtype), copy.deepcopy(theirs).to(dtype)
        context = in_float64() if dtype == torch.float64 else contextlib.nullcontext()
        with context:
            our_side = measure_ours(mine, batch, pairs, seed)
            their_side, constants = measure_theirs(yours, mine, batch, pairs, seed)
        runs[dtype] = (our_side, their_side, constants)
    ours32, theirs32, constants = runs[torch.float32]
    ours64, theirs64, _ = runs[torch.float64]
    rows = []
    names = sorted(set(ours32.terms) | set(theirs32.terms))
    for name in [*names, *sorted(ours32.grads)]:
        side = "terms" if name in names else "grads"
        values = [
            getattr(m, side).get(name, math.nan) for m in (ours32, ours64, theirs32, theirs64)
        ]
        rows.append(
            Row(
                model,
                name,
                values[0],
                values[2],
                constants.get(name, 0.0),
                rel_diff(values[0], values[2]),
                tolerance(*values),
            )
        )
    checks = {
        "draws_agree": bool(torch.equal(ours32.samples.round(), theirs32.samples.round())),
        "constants": constants,
    }
    return rows, checks


# The checks run: as configured, and with no free nats (at initialisation the KL is below
# them, so the clamp hides the balance and the KL's gradient; without it both show).
VARIANTS = {
    "": ({}, ()),
    "free_nats=0/": ({"loss": {"free_nats": 0.0}}, ("world_model.kl.free=0",)),
}


def our_config(model: str, overrides: dict[str, Any] | None = None) -> AgentConfig:
    """Our config of `model` that the harness compares with theirs (`PROTOCOL`, `PRESET`,
    on the CPU)."""
    overrides = {"device": "cpu", **(overrides or {})}
    return load_agent_config(model, PRESET, overrides, load_protocol(PROTOCOL))


def build_pair(
    checkout: authors.Checkout,
    model: str,
    data: ProbeData,
    seed: int,
    overrides: dict[str, Any],
    extra: tuple[str, ...],
) -> tuple[WorldModel, nn.Module, Any, AgentConfig]:
    """Our world model of `model` (from `seed`) and theirs at its sizes, with our weights;
    the reward head's zero output layer drawn at random first, so that its term and
    gradient are not zero on both sides by construction."""
    obs, act = spaces(data.heldout, len(data.names))
    cfg = our_config(model, overrides)
    torch.manual_seed(seed)
    ours = make_agent(model, obs, act, cfg).wm
    with torch.no_grad():
        last = ours.reward_head[-1]
        nn.init.normal_(last.weight, std=1.0 / math.sqrt(last.in_features))
    theirs, yaml = authors.world_model_for(checkout, model, cfg, data, torch.device("cpu"), extra)
    return ours, theirs, yaml, cfg


def sample_batch(data: ProbeData, size: int, length: int, seed: int) -> dict[str, np.ndarray]:
    """One batch of the probe's training split, as the probe samples them."""
    sampler = Replay(data.train_dir, 10**9, extra_keys=data.extra_keys)
    try:
        return sampler.sample(size, length, np.random.default_rng(seed))
    finally:
        sampler.close()


def run(
    checkout: authors.Checkout, data: ProbeData, seed: int, batch_size: int | None = None
) -> tuple[list[Row], dict[str, Any]]:
    """Parity of FOCUS and Dreamer (`PROBE_MODELS`) on one batch of `data`, in each of
    `VARIANTS`: the rows, and per model and variant what else was found (parameters of
    either side left unmapped, their yaml's values that differ from ours, whether the draws
    agreed, the constants)."""
    rows, report = [], {}
    for model in PROBE_MODELS:
        for prefix, (overrides, extra) in VARIANTS.items():
            ours, theirs, yaml, cfg = build_pair(checkout, model, data, seed, overrides, extra)
            pairs, unmapped = mapping.parameter_map(ours, theirs, model, strict=False)
            mapping.copy_ours_to_theirs(ours, theirs, pairs)
            batch = sample_batch(data, batch_size or cfg.batch_size, cfg.batch_length, seed)
            found, checks = compare(model, ours, theirs, pairs, batch, seed)
            for row in found:
                row.term = prefix + row.term
            rows += found
            report[f"{model}{'/' + prefix.rstrip('/') if prefix else ''}"] = {
                "unmapped": unmapped,
                "yaml_disagreements": authors.disagreements(yaml, cfg),
                "parameters": sum(p.numel() for p in ours.parameters()),
                **checks,
            }
    return rows, report


FIELDS = ("model", "term", "ours", "theirs", "rel_diff", "tolerance")


def write_csv(rows: list[Row], path: Path) -> None:
    """parity.csv: one row per model and term (`FIELDS`)."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(FIELDS)
        for r in rows:
            writer.writerow(
                [
                    r.model,
                    r.term,
                    f"{r.ours:.9g}",
                    f"{r.theirs:.9g}",
                    f"{r.rel_diff:.3e}",
                    f"{r.tolerance:.3e}",
                ]
            )
