"""Per-episode exploration metrics (SPEC section 9) from the per-step `info` of an env."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from focus.envs.config import AREA_NAMES


def rotation_angle(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Angle (rad) of the rotation between two orientations, row-wise, from quaternions in any
    component order and of any length (ManiSkill's are float32, slightly off unit length).

    Twice the angle between the normalised float64 quaternions, by Kahan's
    `2 atan2(|a - b|, |a + b|)`: exact for identical inputs and accurate near zero, where
    `arccos` of the dot product turns rounding into up to 1e-3 rad a step."""
    a, b = (np.asarray(q, dtype=np.float64) for q in (q1, q2))
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0.0, -b, b)  # q and -q: one rotation
    return 4.0 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


class EpisodeMetrics:
    """Accumulates one episode: call `reset(info)` after `env.reset`, `step(info)` after every
    `env.step`, then `row()`. Contact and placements count agent steps; displacements sum
    over steps and objects. Envs with a non-movable object (the faucet) report `ang_disp` as
    the summed absolute joint-angle change and no position or placement metrics (NaN)."""

    def __init__(self, tasks: list[str], movable: bool) -> None:
        self._tasks = list(tasks)
        self._movable = movable
        self._prev: Mapping[str, Any] | None = None

    def reset(self, info: Mapping[str, Any]) -> None:
        self._prev = info
        self._steps = 0
        self._contact = 0
        self._pos = 0.0
        self._ang = 0.0
        self._place = dict.fromkeys(AREA_NAMES, 0)
        self._found = dict.fromkeys(self._tasks, 0.0)

    def step(self, info: Mapping[str, Any]) -> None:
        if self._prev is None:
            raise RuntimeError("EpisodeMetrics.step() before reset()")
        prev = self._prev
        self._steps += 1
        self._contact += int(bool(info["contact"]))
        if self._movable:
            self._pos += float(
                np.linalg.norm(info["object_pos"] - prev["object_pos"], axis=-1).sum()
            )
            self._ang += float(rotation_angle(info["object_quat"], prev["object_quat"]).sum())
            for area in AREA_NAMES:
                self._place[area] += int(info["areas"][area])
        else:
            self._ang += abs(float(info["joint_angle"]) - float(prev["joint_angle"]))
        for task, reward in info["sparse"].items():
            self._found[task] += float(reward)
        self._prev = info

    def row(self) -> dict[str, float]:
        """contact, pos_disp, ang_disp, place_<area>, sparse_<task> (reward steps) and
        sparse_found_<task> (0/1)."""
        nan = math.nan
        row = {
            "steps": float(self._steps),
            "contact": self._contact / max(self._steps, 1),
            "pos_disp": self._pos if self._movable else nan,
            "ang_disp": self._ang,
        }
        for area in AREA_NAMES:
            row[f"place_{area}"] = float(self._place[area]) if self._movable else nan
        for task in self._tasks:
            row[f"sparse_{task}"] = self._found[task]
            row[f"sparse_found_{task}"] = float(self._found[task] > 0)
        return row
