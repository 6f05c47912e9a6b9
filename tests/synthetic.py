"""Synthetic batches shaped like the env observations, with learnable structure: each object
is a coloured square moving along a fixed path; segmentation, depth and proprio agree."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

SIZE = 64
PROPRIO = 25
COLOURS = np.array([[220, 30, 30], [30, 200, 40], [40, 40, 220]], dtype=np.uint8)


def spaces(objects: int) -> tuple[gym.spaces.Dict, gym.spaces.Box]:
    obs = gym.spaces.Dict(
        {
            "rgb": gym.spaces.Box(0, 255, (SIZE, SIZE, 3), np.uint8),
            "depth": gym.spaces.Box(0.0, np.inf, (SIZE, SIZE, 1), np.float32),
            "segmentation": gym.spaces.Box(0, objects, (SIZE, SIZE), np.uint8),
            "proprio": gym.spaces.Box(-np.inf, np.inf, (PROPRIO,), np.float32),
        }
    )
    return obs, gym.spaces.Box(-1.0, 1.0, (4,), np.float32)


def batch(batch: int, length: int, objects: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    rgb = np.full((batch, length, SIZE, SIZE, 3), 200, dtype=np.uint8)
    depth = np.full((batch, length, SIZE, SIZE, 1), 1.5, dtype=np.float32)
    seg = np.full((batch, length, SIZE, SIZE), objects, dtype=np.uint8)
    proprio = np.zeros((batch, length, PROPRIO), dtype=np.float32)
    action = rng.uniform(-1, 1, (batch, length, 4)).astype(np.float32)
    start = rng.integers(4, 40, (batch, objects, 2))
    for b in range(batch):
        for t in range(length):
            for i in range(objects):
                y, x = start[b, i] + t % 16
                rgb[b, t, y : y + 8, x : x + 8] = COLOURS[i]
                depth[b, t, y : y + 8, x : x + 8] = 1.0
                seg[b, t, y : y + 8, x : x + 8] = i
                proprio[b, t, 2 * i : 2 * i + 2] = (y / SIZE, x / SIZE)
    reward = (proprio[..., 0] > 0.5).astype(np.float32)
    is_first = np.zeros((batch, length), dtype=bool)
    is_first[:, 0] = True
    return {
        "rgb": rgb,
        "depth": depth,
        "segmentation": seg,
        "proprio": proprio,
        "action": action,
        "reward": reward,
        "is_first": is_first,
    }
