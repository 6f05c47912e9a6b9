"""Scripted end-effector policies that read the env's `info` (object and gripper positions).

They drive the real simulators in the tests, the env data check and the probe's interaction
data: a reach, a grasp-and-lift, a push into a placement area, and a still robot. Actions
are proportional moves toward waypoints.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

OPEN, CLOSE = -1.0, 1.0


def _up(height: float) -> np.ndarray:
    return np.array([0.0, 0.0, height])


def _toward(target: np.ndarray, gripper: np.ndarray, gain: float, grip: float) -> np.ndarray:
    move = np.clip(gain * (target - gripper), -1.0, 1.0)
    return np.concatenate([move, [grip]]).astype(np.float32)


class _Waypoints:
    """Phase bookkeeping shared by the scripts: move toward a waypoint, then go on."""

    gain: float
    tolerance: float
    _phase: str

    @staticmethod
    def _positions(info: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """The (first) object's and the gripper's positions."""
        obj = np.asarray(info["object_pos"][0], dtype=np.float64)
        return obj, np.asarray(info["gripper_pos"], dtype=np.float64)

    def _reach(self, target: np.ndarray, gripper: np.ndarray, grip: float, then: str) -> np.ndarray:
        if np.linalg.norm(target - gripper) < self.tolerance:
            self._phase = then
        return _toward(target, gripper, self.gain, grip)


class Reach(_Waypoints):
    """Hover over the object, touch its top with the open gripper, then rise again."""

    def __init__(self, gain: float = 10.0, hover: float = 0.08, tolerance: float = 0.012) -> None:
        self.gain, self.hover, self.tolerance = gain, hover, tolerance
        self.reset()

    def reset(self) -> None:
        self._phase = "hover"

    def __call__(self, info: Mapping[str, Any]) -> np.ndarray:
        obj, grip = self._positions(info)
        if self._phase == "hover":
            return self._reach(obj + _up(self.hover), grip, OPEN, then="touch")
        if self._phase == "touch":
            return self._reach(obj + _up(0.02), grip, OPEN, then="rise")
        return _toward(obj + _up(2 * self.hover), grip, self.gain, OPEN)


class GraspLift(_Waypoints):
    """Hover over the object, descend, close the gripper, lift to `lift_height` metres."""

    def __init__(
        self,
        gain: float = 10.0,
        hover: float = 0.08,
        grasp_depth: float = 0.0,
        close_steps: int = 6,
        lift_height: float = 0.2,
        tolerance: float = 0.012,
    ) -> None:
        self.gain, self.hover, self.grasp_depth = gain, hover, grasp_depth
        self.close_steps, self.lift_height, self.tolerance = close_steps, lift_height, tolerance
        self.reset()

    def reset(self) -> None:
        self._phase = "hover"
        self._closing = 0
        self._start: np.ndarray | None = None

    def __call__(self, info: Mapping[str, Any]) -> np.ndarray:
        obj, grip = self._positions(info)
        if self._start is None:
            self._start = obj.copy()
        if self._phase == "hover":
            return self._reach(obj + _up(self.hover), grip, OPEN, then="descend")
        if self._phase == "descend":
            return self._reach(obj + _up(self.grasp_depth), grip, OPEN, then="close")
        if self._phase == "close":
            self._closing += 1
            if self._closing >= self.close_steps:
                self._phase = "lift"
            return _toward(grip, grip, self.gain, CLOSE)
        target = self._start + _up(self.lift_height)
        return _toward(target, grip, self.gain, CLOSE)


class Push(_Waypoints):
    """Place the closed gripper beside the object and push it along `direction` (unit vector
    in the workspace plane) until the object's coordinate on that axis reaches `goal`."""

    def __init__(
        self,
        direction: tuple[float, float],
        goal: float,
        gain: float = 10.0,
        offset: float = 0.06,
        hover: float = 0.08,
        push_height: float = 0.0,
        tolerance: float = 0.015,
        lead: float = 0.03,
    ) -> None:
        self.direction = np.array([*direction, 0.0])
        self.goal, self.gain, self.offset = goal, gain, offset
        self.hover, self.push_height, self.tolerance = hover, push_height, tolerance
        self.lead = lead
        self.reset()

    def reset(self) -> None:
        self._phase = "hover"

    def __call__(self, info: Mapping[str, Any]) -> np.ndarray:
        obj, grip = self._positions(info)
        behind = obj - self.offset * self.direction
        if self._phase == "hover":
            return self._reach(behind + _up(self.hover), grip, CLOSE, then="descend")
        if self._phase == "descend":
            return self._reach(behind + _up(self.push_height), grip, CLOSE, then="push")
        # Chase a point just ahead of the object's centre, aligned with it across the push
        # direction, so the object cannot slip sideways; hold once it has passed the goal.
        axis = int(np.argmax(np.abs(self.direction)))
        if np.sign(self.direction[axis]) * (obj[axis] - self.goal) >= 0:
            return _toward(grip, grip, self.gain, CLOSE)
        target = obj + self.lead * self.direction
        target[2] = obj[2] + self.push_height
        return _toward(target, grip, self.gain, CLOSE)


def still(info: Mapping[str, Any]) -> np.ndarray:
    """No motion, gripper open."""
    return np.array([0.0, 0.0, 0.0, OPEN], dtype=np.float32)
