"""Labelled frames: `prompts.json` in a dataset directory gives, for every episode, one
frame and each object's points (clicks on it) and/or box, as the paper labels one frame for
SAM. Coordinates are pixels of the recorded images: x the column, y the row."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from focus.recordings.episodes import EpisodeInfo, Recording, RecordingError, listed

PROMPTS = "prompts.json"


@dataclass(frozen=True)
class ObjectPrompt:
    points: tuple[tuple[float, float], ...]  # (x, y) pixels on the object
    box: tuple[float, float, float, float] | None  # (x0, y0, x1, y1) pixels around it


@dataclass(frozen=True)
class Prompt:
    """One labelled frame of an episode: each object's points and/or box, in the order of
    the recording's objects, in pixels of the recorded images (x = column, y = row)."""

    frame: int
    objects: tuple[ObjectPrompt, ...]


def load_prompts(
    directory: Path, recording: Recording, episodes: dict[str, EpisodeInfo]
) -> dict[str, Prompt]:
    """`prompts.json`: {episode: {"frame": t, "objects": {name: {"points": [[x, y], ...],
    "box": [x0, y0, x1, y1]}}}}, every episode and object present, checked against the
    episodes' lengths and image sizes."""
    path = directory / PROMPTS
    if not path.exists():
        raise RecordingError(
            f"{path} missing: a prompted source needs one labelled frame per episode"
        )
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise RecordingError(f"{path} is not JSON: {err}") from err
    problems: list[str] = []
    prompts = {}
    for name, info in episodes.items():
        entry = raw.get(name) if isinstance(raw, dict) else None
        if not isinstance(entry, dict):
            problems.append(f"{name}: no prompt")
            continue
        frame = entry.get("frame")
        if not isinstance(frame, int) or not 0 <= frame < info.length:
            problems.append(f"{name}: frame must lie in 0..{info.length - 1}, is {frame!r}")
            continue
        given = entry.get("objects", {})
        objects = []
        for obj in recording.objects:
            prompt, problem = _object_prompt(
                given.get(obj) if isinstance(given, dict) else None, info
            )
            if problem:
                problems.append(f"{name}/{obj}: {problem}")
            objects.append(prompt)
        prompts[name] = Prompt(frame, tuple(objects))
    if problems:
        raise RecordingError(f"{path}: {listed(problems)}")
    return prompts


def _object_prompt(entry: Any, info: EpisodeInfo) -> tuple[ObjectPrompt, str | None]:
    empty = ObjectPrompt((), None)
    if not isinstance(entry, dict) or not (entry.get("points") or entry.get("box")):
        return empty, "needs points or a box"
    try:
        points = tuple((float(x), float(y)) for x, y in entry.get("points") or [])
        box = entry.get("box")
        box = None if box is None else tuple(float(v) for v in box)
    except (TypeError, ValueError):
        return empty, "points are [[x, y], ...] and a box is [x0, y0, x1, y1]"
    if box is not None and (len(box) != 4 or box[0] >= box[2] or box[1] >= box[3]):
        return empty, "a box is [x0, y0, x1, y1] with x0 < x1 and y0 < y1"
    corners = list(points) + ([] if box is None else [box[:2], box[2:]])
    if any(not (0 <= x <= info.width and 0 <= y <= info.height) for x, y in corners):
        return empty, f"lies outside the {info.width}x{info.height} image"
    return ObjectPrompt(points, box), None
