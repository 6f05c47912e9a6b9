"""Atomic checkpoints of plain state dicts: a rolling `last` and `previous`, and milestones.

Files are written to a temporary name and renamed, so a crash never leaves a half-written
`last`; a corrupt `last` (e.g. truncated by a full disk) falls back to `previous`.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

import torch

from focus.errors import FocusError

LAST, PREVIOUS = "last.pt", "previous.pt"


class CheckpointError(FocusError):
    """No readable checkpoint where one was expected."""


def save(directory: Path, state: dict[str, Any], milestone: int | None = None) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    last, previous = directory / LAST, directory / PREVIOUS
    tmp = directory / f"{LAST}.tmp"
    torch.save(state, tmp)
    with tmp.open("rb") as f:
        os.fsync(f.fileno())
    if last.exists():
        os.replace(last, previous)
    os.replace(tmp, last)
    if milestone is not None:
        shutil.copyfile(last, directory / f"frames_{milestone:09d}.pt")
    return last


def _read(path: Path) -> dict[str, Any]:
    return torch.load(path, map_location="cpu", weights_only=True)


def load_latest(directory: Path) -> dict[str, Any] | None:
    """The newest readable checkpoint, or None when the directory has none at all."""
    candidates = [directory / LAST, directory / PREVIOUS]
    present = [p for p in candidates if p.exists()]
    if not present:
        return None
    errors = []
    for path in present:
        try:
            return _read(path)
        except Exception as err:  # a truncated or corrupt file: try the older one
            errors.append(f"{path.name}: {err}")
    raise CheckpointError(f"no readable checkpoint in {directory}: {'; '.join(errors)}")
