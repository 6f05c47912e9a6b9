"""Reconstructions of random-action trajectories by a FOCUS and a Dreamer run (the paper's
reconstruction figure) and the per-object masked reconstruction error of each model."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from focus.agents import make_agent
from focus.agents.agent import Agent
from focus.agents.config import AgentConfig
from focus.config import build
from focus.envs import make_env
from focus.envs.config import load_env_config
from focus.errors import FocusError
from focus.runner import checkpoint

_OBS_KEYS = ("rgb", "depth", "segmentation", "proprio")
MASK_COLOURS = np.array(
    [[230, 25, 75], [60, 180, 75], [255, 225, 25], [0, 130, 200], [145, 30, 180]], np.float32
)


def load_run_agent(run_dir: Path, obs_space: Any, act_space: Any) -> tuple[Agent, dict]:
    """The agent of a run directory, from its resolved config and newest checkpoint."""
    config_path = run_dir / "config.yaml"
    if not config_path.exists():
        raise FocusError(f"{run_dir} is not a run directory (no config.yaml)")
    resolved = yaml.safe_load(config_path.read_text())
    # The resolved agent config is complete: rebuild it as it was, without re-resolving.
    cfg = build(AgentConfig, resolved["agent_config"])
    agent = make_agent(resolved["agent"], obs_space, act_space, cfg)
    state = checkpoint.load_latest(run_dir / "checkpoints")
    if state is None:
        raise FocusError(f"{run_dir} has no checkpoint")
    agent.load_state_dict(state["agent"])
    return agent, resolved


def rollout(env_name: str, overrides: dict, steps: int, seed: int) -> tuple[dict, Any, Any]:
    env = make_env(env_name, **overrides)
    try:
        rng = np.random.default_rng(seed)
        obs, _ = env.reset(seed=seed)
        frames = {k: [obs[k]] for k in _OBS_KEYS}
        actions = [np.zeros(env.action_space.shape, np.float32)]
        for _ in range(steps - 1):
            action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
            obs, _, _, truncated, _ = env.step(action)
            for k in _OBS_KEYS:
                frames[k].append(obs[k])
            actions.append(action)
            if truncated:
                break
        data = {k: np.stack(v)[None] for k, v in frames.items()}
        data["action"] = np.stack(actions)[None]
        first = np.zeros((1, len(actions)), bool)
        first[0, 0] = True
        data["is_first"] = first
        return data, env.observation_space, env.action_space
    finally:
        env.close()


@torch.no_grad()
def reconstruct(agent: Agent, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Posterior reconstructions: `image` (T, 4, H, W) in [-0.5, 0.5], `target` the same for
    the observation, and for FOCUS `masks` (T, slots, H, W) softmax weights."""
    wm = agent.wm
    tensors = {k: torch.as_tensor(v, device=agent.device) for k, v in data.items()}
    target = wm.image(tensors["rgb"], tensors["depth"])
    embed = wm.encode(target, tensors["proprio"])
    start = wm.rssm.initial(1, agent.device)
    post, _ = wm.rssm.observe(embed, tensors["action"].float(), tensors["is_first"], start)
    feature = post.feature()
    out = {"target": target[0].float().cpu().numpy()}
    if wm.image_decoder is not None:
        out["image"] = wm.image_decoder(feature)[0].float().cpu().numpy()
    else:
        assert wm.objects is not None
        rgbd, logits = wm.objects.decode(wm.objects.latents(feature))
        masks = torch.softmax(logits.float(), dim=-3)  # over slots
        out["image"] = (masks[..., None, :, :] * rgbd.float()).sum(-4)[0].cpu().numpy()
        out["masks"] = masks[0].cpu().numpy()
    return out


def per_object_error(
    image: np.ndarray, target: np.ndarray, segmentation: np.ndarray, names: list[str]
) -> dict[str, float]:
    """MSE over each object's ground-truth pixels (all channels), and over the background."""
    errors = {}
    squared = ((image - target) ** 2).mean(1)  # (T, H, W)
    for index, name in enumerate([*names, "background"]):
        pixels = segmentation == index
        errors[name] = float(squared[pixels].mean()) if pixels.any() else float("nan")
    return errors


def _to_rgb(image: np.ndarray) -> np.ndarray:
    return np.clip((image[:3].transpose(1, 2, 0) + 0.5) * 255, 0, 255).astype(np.uint8)


def _overlay(image: np.ndarray, masks: np.ndarray, alpha: float = 0.45) -> np.ndarray:
    rgb = _to_rgb(image).astype(np.float32)
    winner = masks.argmax(0)
    colours = MASK_COLOURS[winner % len(MASK_COLOURS)]
    background = winner == masks.shape[0] - 1
    blended = (1 - alpha) * rgb + alpha * colours
    blended[background] = rgb[background]
    return blended.astype(np.uint8)


def write_recon(
    env_name: str,
    focus_run: Path,
    dreamer_run: Path,
    out: Path,
    steps: int,
    seed: int,
    columns: int,
) -> dict[str, dict[str, float]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    overrides = yaml.safe_load((focus_run / "config.yaml").read_text())["run"]["env_overrides"]
    data, obs_space, act_space = rollout(env_name, overrides, steps, seed)
    names = list(load_env_config(env_name).objects)
    results, errors = {}, {}
    for label, run in (("focus", focus_run), ("dreamer", dreamer_run)):
        agent, resolved = load_run_agent(run, obs_space, act_space)
        if resolved["env"] != env_name:
            raise FocusError(f"{run} was trained on {resolved['env']}, not {env_name}")
        results[label] = reconstruct(agent, data)
        errors[label] = per_object_error(
            results[label]["image"], results[label]["target"], data["segmentation"][0], names
        )
    out.mkdir(parents=True, exist_ok=True)
    with (out / "recon_error.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["env", "model", "object", "mse"])
        for model, values in errors.items():
            for obj, mse in values.items():
                writer.writerow([env_name, model, obj, mse])
    length = data["rgb"].shape[1]
    picks = np.linspace(0, length - 1, min(columns, length)).astype(int)
    fig, axes = plt.subplots(3, len(picks), figsize=(1.4 * len(picks), 4.6), squeeze=False)
    rows = ["ground truth", "FOCUS (masks)", "Dreamer"]
    for col, t in enumerate(picks):
        axes[0, col].imshow(data["rgb"][0, t])
        axes[1, col].imshow(_overlay(results["focus"]["image"][t], results["focus"]["masks"][t]))
        axes[2, col].imshow(_to_rgb(results["dreamer"]["image"][t]))
        axes[0, col].set_title(f"t={t}", fontsize=8)
        for row in range(3):
            axes[row, col].set_xticks([])
            axes[row, col].set_yticks([])
    for row, label in enumerate(rows):
        axes[row, 0].set_ylabel(label, fontsize=8)
    fig.suptitle(f"{env_name}: reconstructions of a random-action trajectory", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "recon.png", dpi=120)
    plt.close(fig)
    return errors
