"""The probe's pictures: each metric against updates, and one held-out episode decoded."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from focus.probe.train import Prediction

MASK_COLOURS = np.array(
    [[230, 25, 75], [60, 180, 75], [255, 225, 25], [0, 130, 200], [145, 30, 180]], np.float32
)
_PANELS = [("iou", "mask IoU"), ("rgb_mse", "RGB MSE"), ("depth_mse", "depth MSE")]
_LINES = [
    ("focus", "posterior", "FOCUS", "#d62728", "-"),
    ("focus", "open_loop", "FOCUS open-loop", "#d62728", ":"),
    ("focus_slot", "posterior", "FOCUS own slot", "#ff9896", "-"),
    ("dreamer", "posterior", "Dreamer", "#1f77b4", "-"),
    ("dreamer", "open_loop", "Dreamer open-loop", "#1f77b4", ":"),
]
_BASELINES = [
    ("static_prior", "static prior", "#7f7f7f"),
    ("all_background", "all background", "#c7c7c7"),
    ("mean_image", "mean image", "#7f7f7f"),
]


def write_curves(metrics_csv: Path, names: list[str], path: Path) -> None:
    """Rows: objects; columns: IoU, RGB and depth error on moved frames, against updates."""
    data = pd.read_csv(metrics_csv)
    data = data[data["split"] == "moved"]
    fig, axes = plt.subplots(len(names), 3, figsize=(11, 2.8 * len(names)), squeeze=False)
    for row, name in enumerate(names):
        for col, (metric, title) in enumerate(_PANELS):
            ax = axes[row, col]
            part = data[(data["object"] == name) & (data["metric"] == metric)]
            for model, mode, label, colour, style in _LINES:
                line = part[(part["model"] == model) & (part["mode"] == mode)]
                if not line.empty:
                    ax.plot(line["updates"], line["value"], style, color=colour, label=label)
            for model, label, colour in _BASELINES:
                level = part[part["model"] == model]["value"]
                if not level.empty:
                    ax.axhline(float(level.iloc[0]), color=colour, ls="--", lw=1, label=label)
            ax.set_title(f"{name}: {title}, moved frames", fontsize=9)
            ax.set_xlabel("updates", fontsize=8)
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=6)
    axes[0, 1].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def to_rgb(image: np.ndarray) -> np.ndarray:
    """(4, H, W) model-space RGB-D -> (H, W, 3) uint8 RGB."""
    return np.clip((image[:3].transpose(1, 2, 0) + 0.5) * 255, 0, 255).astype(np.uint8)


def overlay(image: np.ndarray, masks: np.ndarray, alpha: float = 0.45) -> np.ndarray:
    """RGB of `image` with each object's winning pixels tinted in its colour."""
    rgb = to_rgb(image).astype(np.float32)
    winner = masks.argmax(0)
    colours = MASK_COLOURS[winner % len(MASK_COLOURS)]
    background = winner == masks.shape[0] - 1
    blended = (1 - alpha) * rgb + alpha * colours
    blended[background] = rgb[background]
    return blended.astype(np.uint8)


def _label_colours(segmentation: np.ndarray, objects: int) -> np.ndarray:
    """Objects in their mask colours, the background black."""
    colours = MASK_COLOURS[segmentation % len(MASK_COLOURS)]
    colours[segmentation >= objects] = 0
    return colours.astype(np.uint8)


def _crop(image: np.ndarray, centre: tuple[int, int], half: int) -> np.ndarray:
    padded = np.pad(image, ((half, half), (half, half), (0, 0)), mode="edge")
    r, c = centre
    return padded[r : r + 2 * half, c : c + 2 * half]


def _centre(segmentation: np.ndarray, obj: int, fallback: tuple[int, int]) -> tuple[int, int]:
    rows, cols = np.nonzero(segmentation == obj)
    return (int(rows.mean()), int(cols.mean())) if rows.size else fallback


def showcase(motion: np.ndarray, length: int, columns: int) -> tuple[int, np.ndarray]:
    """The episode whose objects move most (`motion`, one score per episode), and `columns`
    frames of its `length`."""
    return int(np.argmax(motion)), np.linspace(0, length - 1, min(columns, length)).astype(int)


def write_grid(
    heldout: dict[str, np.ndarray],
    predictions: dict[str, Prediction],
    names: list[str],
    title: str,
    path: Path,
    episode: int,
    picks: np.ndarray,
    masks_label: str = "segmentation",
    half: int = 8,
) -> None:
    """Frames `picks` of held-out `episode`: truth, its masks (`masks_label`), FOCUS
    (combined image, masks), Dreamer, then crops around each object (truth, FOCUS, Dreamer)."""
    e = episode
    focus, dreamer = predictions["focus"], predictions["dreamer"]
    assert focus.masks is not None
    seg = heldout["segmentation"][e]
    decoded = {
        "truth": [heldout["rgb"][e, t] for t in picks],
        "FOCUS": [to_rgb(focus.image[e, t]) for t in picks],
        "Dreamer": [to_rgb(dreamer.image[e, t]) for t in picks],
    }
    rows: list[tuple[str, list[np.ndarray]]] = [
        ("truth", decoded["truth"]),
        (masks_label, [_label_colours(seg[t], len(names)) for t in picks]),
        ("FOCUS", decoded["FOCUS"]),
        ("FOCUS masks", [overlay(focus.image[e, t], focus.masks[e, t]) for t in picks]),
        ("Dreamer", decoded["Dreamer"]),
    ]
    size = seg.shape[-1]
    for i, name in enumerate(names):
        centres, last = [], (size // 2, size // 2)
        for t in picks:
            last = _centre(seg[t], i, last)
            centres.append(last)
        for label, images in decoded.items():
            crops = [_crop(image, c, half) for image, c in zip(images, centres, strict=True)]
            rows.append((f"{name} {label}", crops))
    fig, axes = plt.subplots(
        len(rows), len(picks), figsize=(1.3 * len(picks), 1.35 * len(rows)), squeeze=False
    )
    for r, (label, images) in enumerate(rows):
        for c, image in enumerate(images):
            ax = axes[r, c]
            ax.imshow(image, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(f"t={picks[c]}", fontsize=7)
        axes[r, 0].set_ylabel(label, fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
