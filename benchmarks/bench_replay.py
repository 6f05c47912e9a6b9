"""Replay memory and sampling speed on a synthetic buffer of 250k agent steps.

Writes episodes of 126 steps of 64x64 RGB-D + segmentation (~6 GB) once into a temporary
directory (or --dir), then prints the resident memory at 50k and 250k steps and the
batches/s of sampling 32 x 32 sequences on one core.

    python benchmarks/bench_replay.py [--steps 250000] [--dir PATH] [--batches 200]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from focus.data import Replay

EPISODE = 126


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        resident_pages = int(f.read().split()[1])
    return resident_pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def add_episodes(replay: Replay, episodes: int, rng: np.random.Generator) -> None:
    rgb = rng.integers(0, 256, (EPISODE, 64, 64, 3), dtype=np.uint8)
    depth = rng.uniform(0.3, 3.0, (EPISODE, 64, 64, 1)).astype(np.float32)
    seg = rng.integers(0, 3, (EPISODE, 64, 64), dtype=np.uint8)
    for _ in range(episodes):
        for t in range(EPISODE):
            replay.add(
                {
                    "rgb": rgb[t],
                    "depth": depth[t],
                    "segmentation": seg[t],
                    "proprio": np.zeros(25, np.float32),
                    "action": np.zeros(4, np.float32),
                    "reward": 0.0,
                    "is_first": t == 0,
                    "is_last": t == EPISODE - 1,
                }
            )


def sample_rate(replay: Replay, batches: int, rng: np.random.Generator) -> float:
    start = time.perf_counter()
    for _ in range(batches):
        replay.sample(32, 32, rng)
    return batches / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=250_000)
    parser.add_argument("--dir", type=Path)
    parser.add_argument("--batches", type=int, default=200)
    args = parser.parse_args()
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    directory = args.dir or Path(tempfile.mkdtemp(prefix="focus-replay-bench-"))
    rng = np.random.default_rng(0)
    try:
        replay = Replay(directory, capacity=args.steps)
        start_rss = rss_mb()
        checkpoints = sorted({min(50_000, args.steps), args.steps})
        print(f"replay in {directory}; RSS before: {start_rss:.0f} MB")
        print(f"{'steps':>8} {'episodes':>8} {'RSS MB':>8} {'batches/s':>10} {'write s':>8}")
        for target in checkpoints:
            began = time.perf_counter()
            add_episodes(replay, (target - replay.steps) // EPISODE, rng)
            written = time.perf_counter() - began
            rate = sample_rate(replay, args.batches, rng)
            print(
                f"{replay.steps:>8} {replay.episodes:>8} {rss_mb():>8.0f} {rate:>10.1f} "
                f"{written:>8.0f}"
            )
        replay.close()
    finally:
        if args.dir is None:
            shutil.rmtree(directory, ignore_errors=True)


if __name__ == "__main__":
    main()
