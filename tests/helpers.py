"""Shared helpers: run a policy for one episode and collect the metrics row; measure the
rotation of objects left at rest after a known turn; measure the gripper's response; run the
`focus` command, optionally killed (SIGKILL) inside a chosen write; read a pipeline config as
Snakemake merges it; wait for processes to end; check a finished run directory; count
MuJoCo's compiles."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import textwrap
import time
from collections.abc import Callable
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from focus.envs import driver
from focus.envs.base import ObjectCentricEnv
from focus.envs.driver import Step
from focus.envs.metrics import rotation_angle
from focus.envs.scripted import still

ROOT = Path(__file__).resolve().parents[1]
YAW = 0.6  # rad about the vertical
# The Panda's fingers (both simulators) span 0 to 0.08 m; these bound closed and open.
CLOSED_BELOW, OPEN_ABOVE = 0.01, 0.07


# The env pool with overlap (two workers, the learner thread, the acting copy), which the ci
# budget's serial loop does not take: as a run's overrides and as `focus` arguments.
POOL = {"envs": {"num": 2, "overlap": True}}
POOL_ARGS = ["--set", "envs.num=2", "--set", "envs.overlap=true"]


def run_episode(
    env: ObjectCentricEnv, policy: Any, seed: int = 0
) -> tuple[dict[str, float], list[dict[str, Any]], list[dict[str, np.ndarray]]]:
    """Returns (metrics row, infos, observations) of one episode of `policy(info)`, reset
    included."""
    if hasattr(policy, "reset"):
        policy.reset()
    infos, observations = [], []

    def keep(step: Step) -> None:
        infos.append(step.info)
        observations.append(step.obs)

    row = driver.run_episode(env, seed, lambda obs, info: policy(info), keep)
    return row, infos, observations


def still_rotation_after_yaw(
    env: ObjectCentricEnv, set_orientation: Callable[[np.ndarray], None]
) -> np.ndarray:
    """Rotation (rad, summed over objects) at each agent step of a still-robot episode in
    which `set_orientation(q)` turns the first object, right after reset, from its spawn
    orientation (the identity) to the wxyz quaternion `q` of a yaw of `YAW`."""
    _, info = env.reset(seed=0)
    set_orientation(np.array([math.cos(YAW / 2), 0.0, 0.0, math.sin(YAW / 2)]))
    infos = [info]
    for _ in range(env.config.episode_steps):
        *_, info = env.step(still(info))
        infos.append(info)
    return np.array(
        [rotation_angle(a["object_quat"], b["object_quat"]).sum() for a, b in pairwise(infos)]
    )


def openings_after_gripper(
    env: ObjectCentricEnv, opening: Callable[[], float], steps: int = 10
) -> tuple[float, float]:
    """Finger opening (m, read by `opening`) after the gripper action is held at +1 for
    `steps` agent steps from reset, then after it is held at -1 for as many more."""
    env.reset(seed=0)
    result = []
    for grip in (1.0, -1.0):
        for _ in range(steps):
            env.step(np.array([0.0, 0.0, 0.0, grip], dtype=np.float32))
        result.append(opening())
    return result[0], result[1]


# Runs `focus` with os.replace made to kill the process (SIGKILL) right before the `nth`
# rename onto a file whose name starts with `target`: the moment inside a write that a crash
# would hit, with the new data complete in its temporary file and the old file in place.
_KILLER = textwrap.dedent(
    """
    import os, signal, sys
    from pathlib import Path
    from focus.cli import main
    target, nth, argv = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    real, seen = os.replace, [0]
    def replace(src, dst, *args, **kwargs):
        if Path(dst).name.startswith(target):
            seen[0] += 1
            if seen[0] == nth:
                os.kill(os.getpid(), signal.SIGKILL)
        return real(src, dst, *args, **kwargs)
    os.replace = replace
    sys.exit(main(argv))
    """
)


def focus_command(
    arguments: list[str], kill_at: tuple[str, int] | None = None, cwd: Path = ROOT
) -> tuple[list[str], dict[str, str]]:
    """The command line and environment of `focus_process`, for a process run otherwise."""
    command = [sys.executable, "-m", "focus.cli"]
    if kill_at is not None:
        command = [sys.executable, "-c", _KILLER, kill_at[0], str(kill_at[1])]
    env = {**os.environ, "PYTHONPATH": str(cwd)}  # the checkout's `focus`, not the installed one
    return command + arguments, env


def focus_process(arguments: list[str], kill_at: tuple[str, int] | None = None, cwd: Path = ROOT):
    command, env = focus_command(arguments, kill_at, cwd)
    return subprocess.run(command, capture_output=True, text=True, cwd=cwd, env=env, check=False)


def pipeline_config(name: str) -> dict[str, Any]:
    """The pipeline config a run of `name` (a file under config/) sees: the overlay merged
    over config/config.yaml by Snakemake's own merge, as `--configfile` does."""
    from snakemake.utils import update_config

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    update_config(config, yaml.safe_load((ROOT / "config" / name).read_text()))
    return config


def processes_gone(pids: list[int], timeout: float = 20.0) -> bool:
    """True once none of `pids` runs (exited, or a zombie nobody has reaped yet)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        alive = []
        for pid in pids:
            try:
                with open(f"/proc/{pid}/stat") as f:
                    state = f.read().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if state != "Z":
                alive.append(pid)
        if not alive:
            return True
        time.sleep(0.1)
    return False


def count_compiles(monkeypatch) -> list[str]:
    """The XML models MuJoCo compiles from here on (`MjModel.from_xml_string`), in order."""
    import mujoco

    compiled: list[str] = []
    compile_xml = mujoco.MjModel.from_xml_string

    def counting(xml: str, *args):
        compiled.append(xml)
        return compile_xml(xml, *args)

    monkeypatch.setattr(mujoco.MjModel, "from_xml_string", counting)
    return compiled


# What every finished training run directory holds.
RUN_FILES = ["config.yaml", "episodes.csv", "eval.csv", "train.csv", "summary.json"]


def episode_rows(run_dir: Path) -> list[dict]:
    """The rows of a run directory's episodes.csv."""
    import csv

    with (run_dir / "episodes.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def check_run_dir(run_dir: Path, frames: int) -> dict:
    """A finished training run of `frames` frames: its files, TensorBoard events, episodes
    numbered in order up to its last frame with the metrics' columns. Returns its summary."""
    import json

    for name in RUN_FILES:
        assert (run_dir / name).stat().st_size > 0, name
    assert list((run_dir / "tb").iterdir()), "TensorBoard events"
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["frames"] == frames
    rows = episode_rows(run_dir)
    assert [int(r["episode"]) for r in rows] == list(range(1, len(rows) + 1))
    assert int(rows[-1]["frame"]) == frames
    for key in ("contact", "pos_disp", "ang_disp", "place_up", "place_right", "sparse_found_push"):
        assert key in rows[0]
    return summary


def assert_card(folder: Path) -> None:
    """`focus check-env`'s card in `folder`: a row of card.png and an entry per protocol, each
    with the observation spec, objects visible at reset, speed and a contact in its scripted
    episode, and the simulator's versions."""
    import json

    card = json.loads((folder / "card.json").read_text())
    assert (folder / "card.png").stat().st_size > 10_000
    assert list(card["protocols"]) == ["text", "code"]
    objects = len(card["objects"])
    for entry in card["protocols"].values():
        assert entry["observation_spec"]["rgb"] == {"shape": [64, 64, 3], "dtype": "uint8"}
        assert entry["observation_spec"]["object_pos"] == {
            "shape": [objects, 3],
            "dtype": "float32",
        }
        assert all(count > 0 for count in entry["object_pixels_at_reset"].values())
        assert entry["agent_steps_per_s"]["random"] > 0
        assert entry["episodes"]["scripted"]["contact_ours"] > 0
        assert set(entry["area_centres_in_view"]) == {"up", "far", "close", "left", "right"}
    assert set(card["versions"]) in ({"robosuite", "mujoco"}, {"mani_skill", "sapien"})


def snakemake(*args: str, check: bool = True, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """The project environment's Snakemake on 2 cores, with its `focus` first on PATH."""
    bin_dir = Path(sys.executable).parent
    result = subprocess.run(
        [str(bin_dir / "snakemake"), "--cores", "2", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}"},
        check=False,
    )
    if check:
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result


def checkout_copy(dest: Path) -> Path:
    """A copy of the checkout's tracked files in `dest`, their times kept (so Snakemake plans
    the same there). Tests edit inputs in a copy: an edit in the checkout, even undone, gives
    the file a new time while other workers' pipelines read it, and Snakemake reruns a job
    whose input is newer than its output where it has no checksum to compare (one it did
    not see finish, as after an orchestrator's crash)."""
    tracked = subprocess.run(
        ["git", "ls-files"], capture_output=True, text=True, cwd=ROOT, check=True
    ).stdout.split()
    for name in tracked:
        (dest / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, dest / name)
    return dest
