"""The authors' world models, imported unmodified from a checkout of their public code
(StefanoFerraro/FOCUS at b8eb2a3) and built from their own yaml through their own config
library (Hydra), at the sizes of one of our agent configs.

Their code hard-codes CUDA in a few places (`.cuda()` on a constant, `device="cuda:0"` in the
object decoder). `cuda_shim` runs it on the CPU where there is no GPU, by redirecting those
two calls while it is active; their files are never edited.
"""

from __future__ import annotations

import contextlib
import importlib
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from focus.agents.config import AgentConfig
from focus.errors import FocusError
from focus.probe.train import ProbeData, spaces

COMMIT = "b8eb2a3"  # the commit docs/fidelity.md compares against, and this harness runs
# The observation keys of their envs, in their order (env/base_envs.py common_obs_space, then
# env/rs.py's proprio): the order decides how their encoder and decoders concatenate keys.
OBS_ORDER = ("rgb", "objects_pos", "segmentation", "reward", "is_first", "is_terminal", "proprio")


def _redirect(device: Any, to: torch.device) -> Any:
    if device is None:
        return None
    return to if torch.device(device).type == "cuda" else device


@contextlib.contextmanager
def cuda_shim(device: torch.device) -> Iterator[None]:
    """While active, `Tensor.cuda()` and `torch.tensor(..., device="cuda...")` put their
    tensors on `device`: their hard-coded CUDA runs on the CPU. On a CUDA `device` it
    changes nothing."""
    if device.type == "cuda":
        yield
        return
    target = device
    tensor_cuda, make_tensor = torch.Tensor.cuda, torch.tensor

    def cuda(self: torch.Tensor, *args: Any, **kwargs: Any) -> torch.Tensor:
        return self.to(target)

    def tensor(*args: Any, device: Any = None, **kwargs: Any) -> torch.Tensor:
        return make_tensor(*args, device=_redirect(device, target), **kwargs)

    torch.Tensor.cuda, torch.tensor = cuda, tensor  # type: ignore[method-assign, assignment]
    try:
        yield
    finally:
        torch.Tensor.cuda, torch.tensor = tensor_cuda, make_tensor  # type: ignore[method-assign]


@dataclass(frozen=True)
class Checkout:
    """A checkout of the authors' repository and its world-model modules."""

    root: Path
    focus: ModuleType  # agent.focus (OCWorldModel)
    dreamer: ModuleType  # agent.dreamer (WorldModel)
    utils: ModuleType  # agent.utils (OneHotDist)


def commit_of(root: Path) -> str | None:
    """The checkout's commit, where it is a git work tree (None otherwise)."""
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True
        )
    except OSError:
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def open_checkout(root: Path) -> Checkout:
    """Imports their `agent.focus` and `agent.dreamer` from `root` (put first on sys.path:
    their modules import `utils` and `agent.*` as top-level names)."""
    root = Path(root).resolve()
    for part in ("agent/focus.py", "agent/dreamer_utils.py", "configs/agent/focus.yaml"):
        if not (root / part).is_file():
            raise FocusError(f"{root} is no checkout of StefanoFerraro/FOCUS (no {part})")
    commit = commit_of(root)
    if commit is not None and not commit.startswith(COMMIT):
        raise FocusError(f"{root} is at {commit[:7]}; the harness runs their {COMMIT}")
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    try:
        modules = [importlib.import_module(f"agent.{m}") for m in ("focus", "dreamer", "utils")]
    except ImportError as error:
        raise FocusError(
            f"importing their code failed ({error}); run it from the reference environment "
            "(make reference-setup, then .venv-reference/bin/python)"
        ) from error
    for module in modules:
        if not str(module.__file__).startswith(str(root)):
            raise FocusError(f"agent.{module.__name__} comes from {module.__file__}, not {root}")
    return Checkout(root, *modules)


def size_overrides(model: str, cfg: AgentConfig) -> list[str]:
    """Hydra overrides that set their world model's sizes to those of our config `cfg`."""
    enc, rssm, heads, dec, obj = cfg.encoder, cfg.rssm, cfg.heads, cfg.decoder, cfg.objects
    wm = "world_model"
    out = [
        f"{wm}.encoder.cnn_depth={enc.cnn_depth}",
        f"{wm}.encoder.cnn_kernels=[{','.join(map(str, enc.cnn_kernels))}]",
        f"{wm}.encoder.mlp_layers={enc.mlp.layers}",
        f"{wm}.encoder.mlp_units={enc.mlp.units}",
        f"{wm}.rssm.hidden={rssm.hidden}",
        f"{wm}.rssm.deter={rssm.deter}",
        f"{wm}.rssm.stoch={rssm.stoch}",
        f"{wm}.rssm.discrete={rssm.classes}",
        f"{wm}.reward_head.layers={heads.layers}",
        f"{wm}.reward_head.units={heads.units}",
        f"{wm}.decoder.cnn_depth={dec.cnn_depth}",
        f"{wm}.decoder.cnn_kernels=[{','.join(map(str, dec.cnn_kernels))}]",
        f"{wm}.decoder.mlp_layers={heads.layers}",
        f"{wm}.decoder.mlp_units={heads.units}",
    ]
    if model == "focus":
        out += [
            f"{wm}.object_decoder.cnn_depth={obj.decoder_depth}",
            f"{wm}.object_decoder.cnn_kernels=[{','.join(map(str, dec.cnn_kernels))}]",
            f"{wm}.object_decoder.mlp_layers={heads.layers}",
            f"{wm}.object_decoder.mlp_units={heads.units}",
            f"{wm}.object_extractor.layers={obj.extractor.layers}",
            f"{wm}.object_extractor.units={obj.extractor.units}",
        ]
    return out


def agent_yaml(checkout: Checkout, model: str, cfg: AgentConfig, extra: tuple[str, ...] = ()):
    """Their agent config `model` (configs/agent/<model>.yaml over default.yaml), composed by
    Hydra with our sizes and the `extra` overrides."""
    from hydra import compose, initialize_config_dir

    overrides = [*size_overrides(model, cfg), *extra]
    with initialize_config_dir(str(checkout.root / "configs" / "agent"), version_base=None):
        return compose(config_name=model, overrides=overrides)


def disagreements(agent: Any, cfg: AgentConfig) -> list[str]:
    """Their yaml values the harness does not set, against ours (`code` protocol): each
    line a value that differs. The sizes come from ours (`size_overrides`)."""
    wm = agent.world_model
    checks = {
        "kl.free": (wm.kl.free, cfg.loss.free_nats),
        # balance [a, b] with forward False: b on KL(post || sg prior), a on KL(sg post || prior)
        "kl.balance": (list(wm.kl.balance), [cfg.loss.kl_dyn, cfg.loss.kl_rep]),
        "kl.free_avg": (wm.kl.free_avg, True),
        "model_opt.lr": (wm.model_opt.lr, cfg.model_opt.lr),
        "model_opt.eps": (wm.model_opt.eps, cfg.model_opt.eps),
        "model_opt.clip": (wm.model_opt.clip, cfg.model_opt.clip),
        "model_opt.wd": (wm.model_opt.wd, cfg.model_opt.weight_decay),
        "symlog_inputs": (agent.symlog_inputs, cfg.symlog_vectors),
        "encoder.cnn_keys": (wm.encoder.cnn_keys, "rgb" if not cfg.depth else "rgb|depth"),
        "rssm.ensemble": (wm.rssm.ensemble, 1),
        "rssm.full_posterior": (wm.rssm.full_posterior, True),
    }
    if cfg.world_model == "focus":
        act = {"relu": "ReLU", "elu": "ELU"}[cfg.objects.extractor_act]
        checks["object_extractor.act"] = (wm.object_extractor.act, act)
        checks["grad_heads has reward"] = ("reward" in wm.grad_heads, cfg.reward_grad)
    else:
        checks["grad_heads has reward"] = ("reward" in wm.grad_heads, cfg.reward_grad)
    return [f"{k}: theirs {a!r}, ours {b!r}" for k, (a, b) in checks.items() if a != b]


def obs_space(image_size: int, proprio_dim: int, objects: int) -> dict[str, gym.spaces.Box]:
    """Their observation space for our data, in their key order (`OBS_ORDER`)."""
    size = (image_size, image_size)
    spaces = {
        "rgb": gym.spaces.Box(0, 255, (3, *size), np.uint8),
        "objects_pos": gym.spaces.Box(-2, 2, (objects, 3), np.float32),
        "segmentation": gym.spaces.Box(0, 1, (objects + 1, *size), np.uint8),
        "reward": gym.spaces.Box(-np.inf, np.inf, (1,), np.float32),
        "is_first": gym.spaces.Box(0, 1, (), bool),
        "is_terminal": gym.spaces.Box(0, 1, (), bool),
        "proprio": gym.spaces.Box(-np.inf, np.inf, (proprio_dim,), np.float32),
    }
    assert tuple(spaces) == OBS_ORDER
    return spaces


def build_world_model(
    checkout: Checkout,
    model: str,
    cfg: AgentConfig,
    image_size: int,
    proprio_dim: int,
    objects: int,
    action_dim: int,
    device: torch.device,
    extra: tuple[str, ...] = (),
) -> tuple[nn.Module, Any]:
    """Their world model of `model` (focus: OCWorldModel, dreamer: WorldModel) and its
    composed config (`agent_yaml`)."""
    from omegaconf import OmegaConf

    agent = agent_yaml(checkout, model, cfg, extra)
    full = OmegaConf.create(
        {"agent": OmegaConf.to_container(agent), "device": str(device), "precision": 32}
    )
    space = obs_space(image_size, proprio_dim, objects)
    with cuda_shim(device):
        if model == "focus":
            wm = checkout.focus.OCWorldModel(full, space, action_dim, None)
        else:
            wm = checkout.dreamer.WorldModel(full, space, action_dim, None)
            wm.model_init()
    return wm.to(device), agent


def world_model_for(
    checkout: Checkout,
    model: str,
    cfg: AgentConfig,
    data: ProbeData,
    device: torch.device,
    extra: tuple[str, ...] = (),
) -> tuple[nn.Module, Any]:
    """`build_world_model` for the shapes of a probe dataset `data`."""
    obs, act = spaces(data.heldout, len(data.names))
    size, proprio, objects = obs["rgb"].shape[0], obs["proprio"].shape[0], len(data.names)
    return build_world_model(
        checkout, model, cfg, size, proprio, objects, act.shape[0], device, extra
    )


def their_batch(batch: dict[str, Any], objects: int, device: torch.device) -> dict[str, Any]:
    """One of our replay batches (rgb (B,T,H,W,3), segmentation ids (B,T,H,W) with the
    background N, object_pos, ...) in their keys and layout: channel-first images, the
    segmentation one-hot over the N + 1 slots (background last, as their extractor's), the
    reward (B,T,1) as their replay's spec."""
    t = {k: torch.as_tensor(np.asarray(v), device=device) for k, v in batch.items()}
    segmentation = nn.functional.one_hot(t["segmentation"].long(), objects + 1)
    return {
        "rgb": t["rgb"].movedim(-1, -3).contiguous(),
        "objects_pos": t["object_pos"].float(),
        "segmentation": segmentation.movedim(-1, -3).to(torch.uint8),
        "reward": t["reward"].float()[..., None],
        "is_first": t["is_first"].bool(),
        "is_terminal": torch.zeros_like(t["is_first"], dtype=torch.bool),
        "proprio": t["proprio"].float(),
        "action": t["action"].float(),
    }
