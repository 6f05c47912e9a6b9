"""The probe stage: FOCUS's and Dreamer's world models trained on identical batches of the
interaction dataset, scored on its held-out episodes at regular points during training.

Only the world models train (no actor-critic). Both see the very same batch at each update
(one sampler, one seed); `train_<model>.csv` logs a digest of what each model received. Scores go to
`metrics.csv` as they are computed, one tidy row per (updates, model, mode, split, object,
metric); the baselines are scored once (updates 0, mode `none`).
"""

from __future__ import annotations

import json
import time
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from focus import provenance
from focus.agents import load_agent_config, make_agent
from focus.agents.agent import Agent
from focus.agents.world_model import BATCH_KEYS
from focus.config import to_dict
from focus.data import Replay
from focus.errors import FocusError
from focus.probe import metrics as pm
from focus.probe.dataset import load_split, motion_keys
from focus.runner.config import PROBE_MODELS as MODELS
from focus.runner.config import ProbeConfig
from focus.runner.logging import CsvLog, Progress


@dataclass
class Prediction:
    image: np.ndarray  # (E, T, 4, H, W), in the model's image space (`model_images`)
    masks: np.ndarray | None  # FOCUS: (E, T, S, H, W)
    slots: np.ndarray | None  # FOCUS: (E, T, S, 4, H, W)


def spaces(data: dict[str, np.ndarray], objects: int) -> tuple[gym.spaces.Dict, gym.spaces.Box]:
    """The env's observation and action spaces, rebuilt from recorded arrays."""
    size = data["rgb"].shape[-2]
    obs = gym.spaces.Dict(
        {
            "rgb": gym.spaces.Box(0, 255, (size, size, 3), np.uint8),
            "depth": gym.spaces.Box(0.0, np.inf, (size, size, 1), np.float32),
            "segmentation": gym.spaces.Box(0, objects, (size, size), np.uint8),
            "proprio": gym.spaces.Box(-np.inf, np.inf, data["proprio"].shape[-1:], np.float32),
        }
    )
    return obs, gym.spaces.Box(-1.0, 1.0, data["action"].shape[-1:], np.float32)


@torch.no_grad()
def predict(agent: Agent, episodes: dict[str, np.ndarray], context: int | None) -> Prediction:
    """Reconstructions of whole episodes: posterior (`context` None) or open-loop, seeing the
    first `context` frames and then only the recorded actions."""
    wm = agent.wm
    parts: dict[str, list[np.ndarray]] = {"image": [], "masks": [], "slots": []}
    for e in range(episodes["rgb"].shape[0]):
        batch = agent.batch_tensors({k: episodes[k][e : e + 1] for k in BATCH_KEYS})
        with agent.autocast():
            states = wm.observe(batch)[0] if context is None else wm.open_loop(batch, context)
            rec = wm.reconstruct(states.feature())
        parts["image"].append(rec.image[0].float().cpu().numpy())
        if rec.masks is not None and rec.slots is not None:
            parts["masks"].append(rec.masks[0].float().cpu().numpy())
            parts["slots"].append(rec.slots[0].float().cpu().numpy())
    stacked = {k: np.stack(v) if v else None for k, v in parts.items()}
    return Prediction(**stacked)  # type: ignore[arg-type]


def frame_splits(
    episodes: dict[str, np.ndarray], objects: int, probe: ProbeConfig
) -> dict[str, list[np.ndarray]]:
    """Per split, one (E, T) selection per object: `all` scored frames (after the context),
    `moved` those where that object has moved."""
    scored = np.zeros(episodes["rgb"].shape[:2], bool)
    scored[:, probe.context :] = True
    moved = [
        scored
        & pm.moved_frames(
            episodes[f"disp_{i}"], episodes[f"rot_{i}"], probe.moved_distance, probe.moved_angle
        )
        for i in range(objects)
    ]
    return {"all": [scored] * objects, "moved": moved}


def _image_rows(image, target, truth, splits, names) -> list[tuple[str, str, str, float, int]]:
    rows = []
    for split, selections in splits.items():
        for i, name in enumerate(names):
            count = int(selections[i].sum())
            for channels in pm.CHANNELS:
                value = pm.masked_mse(image, target, truth, i, selections[i], channels)
                rows.append((split, name, f"{channels}_mse", value, count))
    return rows


def _mask_rows(probs, truth, splits, names, with_ce=True) -> list[tuple[str, str, str, float, int]]:
    labels = np.broadcast_to(probs.argmax(-3), truth.shape)
    rows = []
    for split, selections in splits.items():
        for i, name in enumerate(names):
            count = int(selections[i].sum())
            rows.append((split, name, "iou", pm.iou(labels, truth, i, selections[i]), count))
            if with_ce:
                value = pm.cross_entropy(probs, truth, i, selections[i])
                rows.append((split, name, "ce", value, count))
    return rows


def score_models(
    predictions: dict[str, Prediction],
    target: np.ndarray,
    truth: np.ndarray,
    splits: dict,
    names: list[str],
) -> list[tuple[str, str, str, str, float, int]]:
    """(model, split, object, metric, value, frames) for FOCUS (combined image and masks),
    FOCUS's own slot of each object (`focus_slot`) and Dreamer."""
    rows = []
    for model, pred in predictions.items():
        rows += [(model, *r) for r in _image_rows(pred.image, target, truth, splits, names)]
        if pred.masks is not None and pred.slots is not None:
            rows += [(model, *r) for r in _mask_rows(pred.masks, truth, splits, names)]
            for i, name in enumerate(names):
                own = {s: [sel[i]] for s, sel in splits.items()}
                for split, _, metric, value, count in _image_rows(
                    pred.slots[:, :, i], target, truth, own, [name]
                ):
                    rows.append(("focus_slot", split, name, metric, value, count))
    return rows


def score_mask_baselines(
    train_segmentation: np.ndarray, truth: np.ndarray, splits: dict, names: list[str]
) -> list[tuple[str, str, str, str, float, int]]:
    """The static per-pixel prior of the training frames, and all-background masks."""
    slots = len(names) + 1
    prior = pm.static_prior(train_segmentation, slots)
    background = pm.all_background(truth.shape[-2:], slots)
    rows = [("static_prior", *r) for r in _mask_rows(prior, truth, splits, names)]
    return rows + [
        ("all_background", *r) for r in _mask_rows(background, truth, splits, names, False)
    ]


def score_mean_image(
    train_images: np.ndarray, target: np.ndarray, truth: np.ndarray, splits: dict, names
) -> list[tuple[str, str, str, str, float, int]]:
    """The mean training image (`train_images` in the model's space) as a prediction."""
    mean = pm.mean_image(train_images)
    return [("mean_image", *r) for r in _image_rows(mean, target, truth, splits, names)]


@torch.no_grad()
def model_images(agent: Agent, data: dict[str, np.ndarray]) -> np.ndarray:
    """Recorded frames (..., H, W, C) in the world model's image space (..., 4, H, W)."""
    rgb, depth = torch.as_tensor(data["rgb"]), torch.as_tensor(data["depth"])
    return agent.wm.image(rgb.to(agent.device), depth.to(agent.device)).float().cpu().numpy()


def _digest(batch: dict[str, np.ndarray]) -> int:
    crc = 0
    for key in ("rgb", "action", "segmentation"):
        crc = zlib.crc32(np.ascontiguousarray(batch[key]).tobytes(), crc)
    return crc


def run_probe(
    env_name: str,
    data_dir: Path,
    out: Path,
    probe: ProbeConfig,
    seed: int,
    log_every: int,
    agent_overrides: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Trains both world models for `probe.updates`, scoring them every `probe.eval_every`;
    writes metrics.csv, train_<model>.csv, curves and an image grid, and probe.json last.
    `agent_overrides` apply to both models' configs."""
    manifest_path = data_dir / "dataset.json"
    if not manifest_path.exists():
        raise FocusError(f"{data_dir} holds no probe dataset (run `focus probe-data` first)")
    manifest = json.loads(manifest_path.read_text())
    if manifest["env"] != env_name:
        raise FocusError(f"{data_dir} was recorded on {manifest['env']}, not {env_name}")
    names = list(manifest["objects"])
    objects = len(names)
    heldout = load_split(data_dir / "heldout", objects)
    train = load_split(data_dir / "train", objects)
    obs_space, act_space = spaces(heldout, objects)
    agents = {}
    for model in MODELS:
        torch.manual_seed(seed)
        cfg = load_agent_config(model, probe.preset, agent_overrides)
        agents[model] = make_agent(model, obs_space, act_space, cfg)
    configs = {m: a.cfg for m, a in agents.items()}
    batch_shape = {(c.batch_size, c.batch_length) for c in configs.values()}
    if len(batch_shape) != 1:
        raise FocusError(f"the probed models need one batch shape, got {sorted(batch_shape)}")
    batch_size, batch_length = batch_shape.pop()

    out.mkdir(parents=True, exist_ok=True)
    for stale in [out / "probe.json", out / "metrics.csv", *out.glob("train_*.csv")]:
        stale.unlink(missing_ok=True)  # a rerun starts over
    truth = heldout["segmentation"]
    splits = frame_splits(heldout, objects, probe)
    scores = CsvLog(out / "metrics.csv")
    target = model_images(agents["dreamer"], heldout)
    baselines = score_mask_baselines(train["segmentation"], truth, splits, names)
    baselines += score_mean_image(
        model_images(agents["dreamer"], train), target, truth, splits, names
    )
    for model, split, obj, metric, value, count in baselines:
        scores.write(_row(env_name, 0, model, "none", split, obj, metric, value, count))

    sampler = Replay(data_dir / "train", 10**9, extra_keys=motion_keys(objects))
    rng = np.random.default_rng(seed)
    seconds = dict.fromkeys(MODELS, 0.0)
    logs = {m: CsvLog(out / f"train_{m}.csv") for m in MODELS}
    progress = Progress(f"probe {env_name}", probe.updates, 0, unit="updates")
    try:
        for update in range(1, probe.updates + 1):
            batch = sampler.sample(batch_size, batch_length, rng)
            digest = _digest(batch)
            for model, agent in agents.items():
                began = time.perf_counter()
                data = agent.batch_tensors(batch)
                _, values = agent.train_world_model(data)
                seconds[model] += time.perf_counter() - began
                if update % log_every == 0 or update == 1:
                    losses = {k: float(v.detach()) for k, v in values.items()}
                    logs[model].write({"update": update, "batch": digest, **losses})
            if update % probe.eval_every == 0 or update == probe.updates:
                _evaluate(
                    agents, heldout, target, truth, splits, names, probe, env_name, update, scores
                )
            if update % max(probe.updates // 50, 1) == 0 or update == probe.updates:
                progress.update(update, None)
    finally:
        progress.close()
        sampler.close()

    from focus.probe.figures import write_curves, write_grid

    final = {m: predict(a, heldout, None) for m, a in agents.items()}
    write_curves(out / "metrics.csv", names, out / "curves.png")
    write_grid(heldout, final, names, env_name, out / "grid.png")
    summary = {
        "env": env_name,
        "seed": seed,
        "updates": probe.updates,
        "seconds_per_update": {m: s / probe.updates for m, s in seconds.items()},
        "probe": to_dict(probe),
        "agent_configs": {m: to_dict(c) for m, c in configs.items()},
        "dataset": str(data_dir),
        "provenance": provenance.code(),
    }
    (out / "probe.json").write_text(json.dumps(summary, indent=2))
    return summary


def _row(env, updates, model, mode, split, obj, metric, value, count) -> dict[str, Any]:
    return dict(
        zip(
            pm.METRIC_FIELDS,
            (env, updates, model, mode, split, obj, metric, value, count),
            strict=True,
        )
    )


def _evaluate(
    agents, heldout, target, truth, splits, names, probe, env_name, update, scores
) -> None:
    for mode, context in (("posterior", None), ("open_loop", probe.context)):
        predictions = {m: predict(a, heldout, context) for m, a in agents.items()}
        for model, split, obj, metric, value, count in score_models(
            predictions, target, truth, splits, names
        ):
            scores.write(_row(env_name, update, model, mode, split, obj, metric, value, count))
