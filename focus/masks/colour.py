"""The `colour` mask source: a prompted colour-and-connectivity tracker, for objects of
distinct colours on a plain background (the paper's coloured bricks on a white table).

Colour: a pixel's chromaticity (r, g) = (R, G) / (R + G + B), which shading barely changes.
Each object's colour model is a Gaussian fitted to the pixels around its prompt points (and
the inner half of its box) on the labelled frame, its spread floored at `min_spread`. A
pixel has an object's colour when it is bright enough to have one (`min_value`), its squared
Mahalanobis distance to that object is below `threshold`, and no other object is nearer.
Tracking: on the labelled frame, the component of the object's pixels nearest its prompt;
then, frame by frame forward and backward, the connected component (8-connected, holes
filled) nearest the previous mask, within `max_jump`. With none near, the object is hidden
in that frame, and the next frame is matched against its last mask.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from focus.masks.prompts import ObjectPrompt, Prompt
from focus.masks.settings import ColourSettings

_EIGHT = np.ones((3, 3), bool)


def chromaticity(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(..., 3) uint8 -> chromaticity (..., 2) and brightness (...) (max channel), in [0, 1]."""
    x = rgb.astype(np.float32) / 255.0
    chroma = x[..., :2] / np.maximum(x.sum(-1), 1e-6)[..., None]
    return chroma, x.max(-1)


@dataclass
class ColourModel:
    mean: np.ndarray  # (2,)
    inverse: np.ndarray  # (2, 2) inverse covariance

    @classmethod
    def fit(cls, samples: np.ndarray, min_spread: float) -> ColourModel:
        """A Gaussian of (n, 2) chromaticity samples, every variance at least min_spread**2."""
        cov = np.cov(samples.T) if len(samples) > 1 else np.zeros((2, 2))
        cov = cov + min_spread**2 * np.eye(2)
        return cls(samples.mean(0), np.linalg.inv(cov))

    def distance(self, chroma: np.ndarray) -> np.ndarray:
        """Squared Mahalanobis distance of each (..., 2) colour."""
        d = chroma - self.mean
        return np.einsum("...i,ij,...j->...", d, self.inverse, d)


def seed_pixels(prompt: ObjectPrompt, shape: tuple[int, int], radius: int) -> np.ndarray:
    """(H, W) pixels within `radius` of each prompt point's pixel, and the inner half of the
    prompt's box (at least its centre pixel)."""
    rows, cols = np.mgrid[: shape[0], : shape[1]]
    seed = np.zeros(shape, bool)
    for x, y in prompt.points:
        r, c = min(int(y), shape[0] - 1), min(int(x), shape[1] - 1)
        seed |= (rows - r) ** 2 + (cols - c) ** 2 <= radius**2
    if prompt.box is not None:
        x0, y0, x1, y1 = prompt.box
        cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 4, (y1 - y0) / 4
        inner = (np.abs(cols + 0.5 - cx) <= hx) & (np.abs(rows + 0.5 - cy) <= hy)
        inner[min(int(cy), shape[0] - 1), min(int(cx), shape[1] - 1)] = True
        seed |= inner
    return seed


def nearest_component(
    candidates: np.ndarray, reference: np.ndarray, max_jump: float, min_pixels: int
) -> np.ndarray | None:
    """The connected component of `candidates` (H, W) nearest `reference` (its pixel nearest
    to any of reference's; among equally near ones, the one overlapping it most), holes
    filled; None when no component of `min_pixels` lies within `max_jump` pixels."""
    labels, count = ndimage.label(candidates, structure=_EIGHT)
    if count == 0:
        return None
    index = np.arange(1, count + 1)
    distance = ndimage.distance_transform_edt(~reference)
    nearest = np.asarray(ndimage.minimum(distance, labels, index))
    sizes = np.bincount(labels.ravel(), minlength=count + 1)[1:]
    overlap = np.bincount(labels[reference], minlength=count + 1)[1:]
    eligible = (sizes >= min_pixels) & (nearest <= max_jump)
    if not eligible.any():
        return None
    order = np.lexsort((-sizes, -overlap, nearest))
    chosen = next(i for i in order if eligible[i])
    return ndimage.binary_fill_holes(labels == chosen + 1)


class ColourTracker:
    """Segments one episode's frames from its prompt (`segment`)."""

    def __init__(self, settings: ColourSettings) -> None:
        self.settings = settings

    def _claims(self, rgb: np.ndarray, models: list[ColourModel]) -> np.ndarray:
        """(N, H, W): the pixels of one frame that have each object's colour."""
        chroma, value = chromaticity(rgb)
        distance = np.stack([m.distance(chroma) for m in models])
        coloured = (distance.min(0) < self.settings.threshold) & (value >= self.settings.min_value)
        return (distance.argmin(0) == np.arange(len(models))[:, None, None]) & coloured

    def segment(self, rgb: np.ndarray, prompt: Prompt) -> np.ndarray:
        """(T, H, W, 3) uint8 frames -> (T, H, W) uint8 labels: objects 0..N-1 in the
        prompt's order, background N."""
        s = self.settings
        frames, height, width = rgb.shape[:3]
        objects = len(prompt.objects)
        seeds = [seed_pixels(p, (height, width), s.seed_radius) for p in prompt.objects]
        chroma, _ = chromaticity(rgb[prompt.frame])
        models = [ColourModel.fit(chroma[seed], s.min_spread) for seed in seeds]
        masks = np.zeros((frames, objects, height, width), bool)
        jump = s.max_jump * width
        claims = self._claims(rgb[prompt.frame], models)
        for i, seed in enumerate(seeds):
            found = nearest_component(claims[i], seed, jump, s.min_pixels)
            masks[prompt.frame, i] = seed if found is None else found

        def follow(order: Iterable[int]) -> None:
            references = list(masks[prompt.frame])
            for t in order:
                claims = self._claims(rgb[t], models)
                for i in range(objects):
                    found = nearest_component(claims[i], references[i], jump, s.min_pixels)
                    if found is not None:
                        masks[t, i] = references[i] = found

        follow(range(prompt.frame + 1, frames))
        follow(range(prompt.frame - 1, -1, -1))
        labels = np.full((frames, height, width), objects, np.uint8)
        for i in range(objects):
            labels[masks[:, i]] = i
        return labels
