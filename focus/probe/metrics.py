"""The probe's metrics and baselines, on numpy arrays (no torch, no simulator).

Shapes: E episodes of T frames, S = N + 1 slots (objects 0..N-1, background N), H x W pixels.
Images are in the world model's space: (..., C, H, W) RGB-D (C = 4) or RGB (C = 3) in
[-0.5, 0.5]. `select` (E, T)
picks the frames scored. IoU is pooled: intersections and unions summed over the selected
frames, so frames where an object is hidden weigh nothing.
"""

from __future__ import annotations

import numpy as np

CHANNELS = {"rgb": slice(0, 3), "depth": slice(3, 4)}


def channels_of(images: np.ndarray) -> list[str]:
    """The channel groups that images (..., C, H, W) have: rgb, and depth where C = 4."""
    return [name for name, part in CHANNELS.items() if part.stop <= images.shape[-3]]


# The columns of a probe's metrics.csv (one tidy row per score).
METRIC_FIELDS = ["env", "updates", "model", "mode", "split", "object", "metric", "value", "frames"]
_LOG_FLOOR = 1e-8


def moved_frames(disp: np.ndarray, rot: np.ndarray, distance: float, angle: float) -> np.ndarray:
    """Frames where an object is at least `distance` metres or `angle` radians from its pose
    at the episode's start; disp and rot (..., T) per object."""
    return (disp >= distance) | (rot >= angle)


def overlap(labels: np.ndarray, truth: np.ndarray, obj: int) -> tuple[int, int]:
    """Pixels of object `obj` in both `labels` and `truth` (same shape), and in either."""
    pred, true = labels == obj, truth == obj
    return int(np.logical_and(pred, true).sum()), int(np.logical_or(pred, true).sum())


def iou(labels: np.ndarray, truth: np.ndarray, obj: int, select: np.ndarray) -> float:
    """Pooled IoU of predicted `labels` (E, T, H, W) with `truth` for object `obj`."""
    intersection, union = overlap(labels[select], truth[select], obj)
    return intersection / union if union else float("nan")


def cross_entropy(probs: np.ndarray, truth: np.ndarray, obj: int, select: np.ndarray) -> float:
    """Mean of -log p(obj) over the selected pixels whose true label is `obj`; probs
    (E, T, S, H, W) (or broadcastable to it) sum to one over S."""
    chosen = np.broadcast_to(probs, (*truth.shape[:2], *probs.shape[-3:]))[select]
    pixels = truth[select] == obj
    if not pixels.any():
        return float("nan")
    return float(-np.log(np.maximum(chosen[:, obj][pixels], _LOG_FLOOR)).mean())


def masked_mse(
    image: np.ndarray,
    target: np.ndarray,
    truth: np.ndarray,
    obj: int,
    select: np.ndarray,
    channels: str,
) -> float:
    """Squared error over the selected pixels whose true label is `obj`, averaged over them
    and over the channels `rgb` or `depth`; image broadcastable to target (E, T, C, H, W)."""
    part = CHANNELS[channels]
    image = np.broadcast_to(image, target.shape)[select][:, part]
    squared = ((image - target[select][:, part]) ** 2).mean(1)  # (frames, H, W)
    pixels = truth[select] == obj
    return float(squared[pixels].mean()) if pixels.any() else float("nan")


def static_prior(segmentation: np.ndarray, slots: int, smoothing: float = 1.0) -> np.ndarray:
    """Per-pixel label frequencies of training frames (..., H, W), each count plus
    `smoothing`: (S, H, W) probabilities. Its argmax is the most frequent label per pixel."""
    flat = segmentation.reshape(-1, *segmentation.shape[-2:])
    counts = np.stack([(flat == s).sum(0) for s in range(slots)]).astype(np.float64)
    counts += smoothing
    return counts / counts.sum(0, keepdims=True)


def all_background(shape: tuple[int, int], slots: int) -> np.ndarray:
    """(S, H, W) probabilities that put every pixel on the background slot."""
    probs = np.zeros((slots, *shape))
    probs[-1] = 1.0
    return probs


def mean_image(images: np.ndarray) -> np.ndarray:
    """The mean of training images (..., 4, H, W): (4, H, W)."""
    return images.reshape(-1, *images.shape[-3:]).mean(0)


def position_error_cm(
    predicted: np.ndarray, truth: np.ndarray, obj: int, select: np.ndarray
) -> float:
    """Mean distance (cm) over the selected frames between the predicted and the true
    position of object `obj`; predicted broadcastable to truth (E, T, N, 3)."""
    chosen = np.broadcast_to(predicted, truth.shape)[select][:, obj]
    if not len(chosen):
        return float("nan")
    return float(100.0 * np.linalg.norm(chosen - truth[select][:, obj], axis=-1).mean())
