"""The mask sources' settings: the `masks`, `colour` and `sam2` blocks of a dataset's
`recording.yaml`, checked (types and ranges) when the description is read."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

from focus.config import (
    Bounds,
    NonNegativeInt,
    PositiveFloat,
    PositiveInt,
    UnitFloat,
    build,
    to_dict,
)
from focus.errors import ConfigError
from focus.recordings.episodes import DESCRIPTION, GivenMasks, Recording, load_recording

SOURCES = ("given", "colour", "sam2")


@dataclass(frozen=True)
class ColourSettings:
    seed_radius: NonNegativeInt  # pixels around each prompt point whose colour is the object's
    threshold: PositiveFloat  # squared Mahalanobis distance of an object-coloured pixel
    min_spread: PositiveFloat  # floor of the colour model's standard deviation
    min_value: UnitFloat  # darker pixels (max channel, 0..1) have no reliable colour
    min_pixels: PositiveInt  # smaller connected components are noise
    max_jump: UnitFloat  # of the image width: a farther component is not the object


@dataclass(frozen=True)
class Sam2Settings:
    config: str  # a model config of the sam2 package
    checkpoint: str | None  # local weights file (never downloaded)
    device: str  # auto, cpu, cuda
    image_size: Annotated[int, Bounds(low=64)]  # the model's input size


@dataclass(frozen=True)
class SourceSettings:
    """Each source's settings from one dataset description."""

    given: GivenMasks
    colour: ColourSettings
    sam2: Sam2Settings

    def of(self, source: str) -> dict:
        """`source`'s settings as a plain dict (what its mask folder records)."""
        if source not in SOURCES:
            raise ConfigError(
                f"unknown mask source '{source}'; valid sources: {', '.join(SOURCES)}"
            )
        return to_dict(getattr(self, source))


def load_with_sources(directory: Path) -> tuple[Recording, SourceSettings]:
    """The dataset's description and its mask sources' settings, all checked."""
    recording = load_recording(directory)
    try:
        colour = build(ColourSettings, recording.colour, "colour")
        sam2 = build(Sam2Settings, recording.sam2, "sam2")
    except ConfigError as err:
        raise ConfigError(f"{directory / DESCRIPTION}: {err}") from None
    return recording, SourceSettings(recording.masks, colour, sam2)
