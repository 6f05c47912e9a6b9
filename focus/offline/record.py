"""A simulated robot dataset recorded as a real robot's would be: scripted interaction
episodes (the probe's scripts, `focus.probe.dataset`) written in robomimic's HDF5 layout
with RGB, depth, proprio and actions, and no segmentation. Beside it: `prompts.json` (on
each episode's first frame, a click deep inside each object and its bounding box, as a
person labelling the frame would give), `recording.yaml` (with the camera's pinhole model),
and `truth/`, the simulator's segmentation and object positions, which only score the mask
sources and the positions computed from masks. The episodes are then segmented,
imported and trained on exactly like recorded robot data.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import ndimage

from focus import provenance
from focus.config import to_dict
from focus.envs import make_env
from focus.errors import FocusError
from focus.files.rundir import atomic_write
from focus.masks.files import TRUTH_DIR, save_labels
from focus.masks.prompts import PROMPTS
from focus.offline.config import RecordConfig
from focus.probe.dataset import SPLITS, scripted_episodes, split_rng
from focus.recordings.episodes import DESCRIPTION

CAMERA = "agentview"
PROPRIO_KEY = "robot0_proprio-state"  # robosuite's name for the concatenated proprio
EPISODES_FILE = "episodes.hdf5"
TRUTH_POSITIONS = "positions.npz"  # in truth/: the simulator's object positions, per demo
_COMPRESSION = {"compression": "gzip", "compression_opts": 4}


def object_prompts(segmentation: np.ndarray, names: list[str]) -> dict[str, Any]:
    """Per object of one (H, W) frame: the pixel farthest inside its mask as a click
    (x, y at the pixel's centre) and its bounding box."""
    prompts = {}
    for i, name in enumerate(names):
        mask = segmentation == i
        if not mask.any():
            raise FocusError(f"object {name} is not visible on the labelled frame")
        depth = ndimage.distance_transform_edt(mask)
        row, col = np.unravel_index(int(np.argmax(depth)), mask.shape)
        rows, cols = np.nonzero(mask)
        box = [int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1]
        prompts[name] = {"points": [[col + 0.5, row + 0.5]], "box": box}
    return prompts


def _write_demo(data: Any, name: str, steps: list[dict[str, Any]], plan: dict) -> None:
    """Steps carry the action that led to each observation; robomimic stores the action
    taken at each: frames 0..T-1 with the actions of steps 1..T."""
    frames, following = steps[:-1], steps[1:]
    group = data.create_group(name)
    obs = group.create_group("obs")
    obs.create_dataset(f"{CAMERA}_image", data=np.stack([s["rgb"] for s in frames]), **_COMPRESSION)
    depth = np.stack([s["depth"] for s in frames]).astype(np.float32)
    obs.create_dataset(f"{CAMERA}_depth", data=depth, **_COMPRESSION)
    obs.create_dataset(PROPRIO_KEY, data=np.stack([s["proprio"] for s in frames]))
    group.create_dataset("actions", data=np.stack([s["action"] for s in following]))
    group.create_dataset("rewards", data=np.zeros(len(frames), np.float32))
    dones = np.zeros(len(frames), np.int64)
    dones[-1] = 1
    group.create_dataset("dones", data=dones)
    group.attrs["num_samples"] = len(frames)
    group.attrs["plan"] = json.dumps(plan)


def record_robot_dataset(
    env_name: str, record: RecordConfig, out: Path, seed: int, env_overrides: dict[str, Any]
) -> dict[str, Any]:
    """Records `record.train_episodes` then `record.heldout_episodes` episodes into `out`;
    `recording.yaml` is written last (a finished recording is left as it is)."""
    import h5py

    if (out / DESCRIPTION).exists():
        return yaml.safe_load((out / DESCRIPTION).read_text())
    sizes = {"image_size": record.image_size, "episode_steps": record.episode_steps}
    env = make_env(env_name, **{**env_overrides, **sizes})
    names = list(env.object_names)
    shutil.rmtree(out / TRUTH_DIR, ignore_errors=True)  # an interrupted recording starts over
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / f"{EPISODES_FILE}.tmp"
    prompts, demos = {}, {split: [] for split in SPLITS}
    positions: dict[str, np.ndarray] = {}  # the simulator's, per demo: (T, N, 3)
    counts = {"train": record.train_episodes, "heldout": record.heldout_episodes}
    try:
        with h5py.File(tmp, "w") as f:
            data = f.create_group("data")
            for split in SPLITS:
                rng = split_rng(seed, split)
                for plan, steps in scripted_episodes(env, counts[split], record.action_noise, rng):
                    name = f"demo_{sum(len(d) for d in demos.values())}"
                    _write_demo(data, name, steps, plan)
                    truth = np.stack([s["segmentation"] for s in steps[:-1]])
                    save_labels(out / TRUTH_DIR / f"{name}.npz", truth)
                    positions[name] = np.stack([s["object_pos"] for s in steps[:-1]])
                    prompts[name] = {"frame": 0, "objects": object_prompts(truth[0], names)}
                    demos[split].append(name)
            data.attrs["total"] = record.episode_steps * sum(counts.values())
            data.attrs["env_args"] = json.dumps(
                {"env_name": env_name, "type": "focus", "env_kwargs": to_dict(env.config)}
            )
            data.attrs["provenance"] = json.dumps(provenance.code())
            masks = f.create_group("mask")  # robomimic's filter keys for the two splits
            masks.create_dataset("train", data=np.array(demos["train"], dtype="S"))
            masks.create_dataset("valid", data=np.array(demos["heldout"], dtype="S"))
        camera = env.backend.camera()
    finally:
        env.close()
    os.replace(tmp, out / EPISODES_FILE)
    np.savez(out / TRUTH_DIR / TRUTH_POSITIONS, **positions)
    atomic_write(out / PROMPTS, json.dumps(prompts))
    description = {
        "name": f"{env_name}_recorded",
        "format": "robomimic",
        "path": EPISODES_FILE,
        "camera": CAMERA,
        "depth": True,
        "proprio_keys": [PROPRIO_KEY],
        "objects": names,
        "heldout_episodes": record.heldout_episodes,
        "camera_model": {
            "position": [float(v) for v in camera.position],
            "rotation": [[float(v) for v in row] for row in camera.rotation],
            "intrinsics": [float(v) for v in (camera.fx, camera.fy, camera.cx, camera.cy)],
            "image_size": [record.image_size, record.image_size],
        },
    }
    header = f"# Recorded by `focus offline-record --env {env_name}` (seed {seed}).\n"
    atomic_write(out / DESCRIPTION, header + yaml.safe_dump(description, sort_keys=False))
    return description
