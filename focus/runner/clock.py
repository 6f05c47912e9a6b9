"""Schedules counted in frames (updates, evaluations, checkpoints)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Every:
    """Counts the multiples of `period` that a growing count passes. Calling it with the
    count returns how many it passed since the last call (0 when none); `passed`, the
    multiples counted so far, is all its state (checkpointed with the run)."""

    period: int
    passed: int = 0

    def __call__(self, count: int) -> int:
        due = max(count // self.period - self.passed, 0)
        self.passed += due
        return due
