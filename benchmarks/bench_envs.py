"""Env speed per env: the simulator alone (no rendering) vs our env with full observations.

Prints, per env: simulator frames/s without rendering, our frames/s and agent steps/s with
RGB + depth + segmentation + proprio at 64x64 (action repeat 2, one render per agent step),
and the ratio of our frames/s to the simulator's. ManiSkill envs need assets
(`focus assets download`, or MS_ASSET_DIR pointing at generated ones); envs whose assets are
missing are reported and skipped.

    python benchmarks/bench_envs.py [--steps 200] [ENV ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from focus.envs import env_names, make_env
from focus.errors import MissingAssetsError


def simulator_frames_per_s(env, steps: int, rng: np.random.Generator) -> float:
    """Frames/s of the backend's control step alone: no observation is rendered."""
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        env.backend.frame(rng.uniform(-1, 1, 4))
    return steps / (time.perf_counter() - start)


def env_agent_steps_per_s(env, steps: int, rng: np.random.Generator) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    done = 0
    while done < steps:
        _, _, _, truncated, _ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        done += 1
        if truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("envs", nargs="*", default=env_names())
    parser.add_argument("--steps", type=int, default=200, help="agent steps per measurement")
    args = parser.parse_args()
    header = (
        f"{'env':<10} {'sim frames/s':>13} {'env frames/s':>13} {'agent steps/s':>14} {'ratio':>6}"
    )
    print(header)
    for name in args.envs:
        try:
            env = make_env(name)
        except MissingAssetsError:
            print(f"{name:<10} skipped: ManiSkill assets missing (focus assets download)")
            continue
        rng = np.random.default_rng(0)
        try:
            repeat = env.config.action_repeat
            sim = simulator_frames_per_s(env, args.steps * repeat, rng)
            agent = env_agent_steps_per_s(env, args.steps, rng)
        finally:
            env.close()
        frames = agent * repeat
        print(f"{name:<10} {sim:>13.1f} {frames:>13.1f} {agent:>14.1f} {frames / sim:>6.2f}")


if __name__ == "__main__":
    main()
