"""The `sam2` mask source: SAM 2's video predictor (the `sam2` package), prompted on each
episode's labelled frame with every object's points and/or box and propagated forward and
backward through the episode: the paper's protocol (SAM prompted with one labelled frame,
tracking the objects through the sequence).

The weights come from the local file `sam2.checkpoint`; nothing is downloaded. The package
is imported only here. Each pixel goes to the object with the highest positive mask logit;
pixels where none is positive are background.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from focus.errors import FocusError
from focus.masks.prompts import Prompt
from focus.masks.settings import Sam2Settings

_JPEG_QUALITY = 95


class Sam2Error(FocusError):
    """SAM 2 is not installed, or its weights are not where the recording says."""


def build_predictor(settings: Sam2Settings) -> Any:
    """SAM 2's video predictor from the package config and the local checkpoint."""
    if settings.checkpoint is None:
        raise Sam2Error("sam2.checkpoint is not set: give the local path of SAM 2's weights")
    checkpoint = Path(settings.checkpoint).expanduser()
    if not checkpoint.is_file():
        raise Sam2Error(f"sam2.checkpoint {checkpoint} is not a file")
    try:
        from sam2.build_sam import build_sam2_video_predictor
    except ImportError as err:
        raise Sam2Error(f"the sam2 package is not installed ({err}); scripts/install.sh") from err
    from focus.agents.agent import resolve_device

    return build_sam2_video_predictor(
        settings.config,
        str(checkpoint),
        device=str(resolve_device(settings.device)),
        hydra_overrides_extra=[f"++model.image_size={settings.image_size}"],
    )


class Sam2Tracker:
    """Segments one episode's frames from its prompt (`segment`) with a video predictor."""

    def __init__(self, predictor: Any) -> None:
        self.predictor = predictor

    def segment(self, rgb: np.ndarray, prompt: Prompt) -> np.ndarray:
        """(T, H, W, 3) uint8 frames -> (T, H, W) uint8 labels: objects 0..N-1 in the
        prompt's order, background N."""
        import torch
        from PIL import Image

        frames, height, width = rgb.shape[:3]
        objects = len(prompt.objects)
        logits = np.full((frames, objects, height, width), -np.inf, np.float32)
        with tempfile.TemporaryDirectory(prefix="focus-sam2-") as folder, torch.inference_mode():
            for t, frame in enumerate(rgb):  # the predictor reads a folder of JPEG frames
                Image.fromarray(frame).save(Path(folder) / f"{t:05d}.jpg", quality=_JPEG_QUALITY)
            state = self.predictor.init_state(video_path=folder)
            for i, obj in enumerate(prompt.objects):
                points = np.array(obj.points, np.float32).reshape(-1, 2)
                self.predictor.add_new_points_or_box(
                    state,
                    frame_idx=prompt.frame,
                    obj_id=i,
                    points=points if len(points) else None,
                    labels=np.ones(len(points), np.int32) if len(points) else None,
                    box=None if obj.box is None else np.array(obj.box, np.float32),
                )
            for reverse in (False, True):
                for t, ids, masks in self.predictor.propagate_in_video(
                    state, start_frame_idx=prompt.frame, reverse=reverse
                ):
                    if list(ids) != list(range(objects)):
                        raise Sam2Error(f"SAM 2 tracked objects {list(ids)}, not 0..{objects - 1}")
                    logits[t] = masks[:, 0].float().cpu().numpy()
        labels = logits.argmax(1).astype(np.uint8)
        labels[logits.max(1) <= 0] = objects
        return labels
