"""Env speed per env: the simulator alone (no rendering) vs our env with full observations.

Prints, per env: simulator frames/s without rendering, our frames/s and agent steps/s with
RGB + depth + segmentation + proprio at 64x64 (action repeat 2, one render per agent step),
and the ratio of our frames/s to the simulator's. ManiSkill envs need assets
(`focus assets download`, or MS_ASSET_DIR pointing at generated ones); envs whose assets are
missing are reported and skipped. With several `--protocols` (config/protocols/), each env
is built under each; their env frames/s are measured in turn, `--rounds` times, and the
medians and the last protocol's over the first's are printed.

    python benchmarks/bench_envs.py [--steps 200] [--protocols text code] [--rounds 3] [ENV ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from focus.envs import env_names, make_env
from focus.envs.config import protocol_overrides
from focus.errors import MissingAssetsError
from focus.protocols import load_protocol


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
    parser.add_argument("--protocols", nargs="+", default=["text"])
    parser.add_argument("--rounds", type=int, default=1, help="measurements per protocol")
    args = parser.parse_args()
    if len(args.protocols) > 1:
        compare_protocols(args)
        return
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


def compare_protocols(args: argparse.Namespace) -> None:
    """Env frames/s of each env under each protocol, measured in turn."""
    first, last = args.protocols[0], args.protocols[-1]
    print(f"{'env':<10} {'protocol':<8} {'env frames/s (median)':>22} {'rounds':>30}")
    for name in args.envs:
        try:
            envs = {
                p: make_env(name, **protocol_overrides(load_protocol(p), name))
                for p in args.protocols
            }
        except MissingAssetsError:
            print(f"{name:<10} skipped: ManiSkill assets missing (focus assets download)")
            continue
        rates: dict[str, list[float]] = {p: [] for p in envs}
        try:
            for _ in range(args.rounds):
                for protocol, env in envs.items():
                    rng = np.random.default_rng(0)
                    steps = env_agent_steps_per_s(env, args.steps, rng)
                    rates[protocol].append(steps * env.config.action_repeat)
        finally:
            for env in envs.values():
                env.close()
        medians = {p: float(np.median(r)) for p, r in rates.items()}
        for protocol, values in rates.items():
            rounds = " ".join(f"{v:.1f}" for v in values)
            print(f"{name:<10} {protocol:<8} {medians[protocol]:>22.1f} {rounds:>30}")
        print(f"{name}: env frames/s {last} / {first} {medians[last] / medians[first]:.2f}")


if __name__ == "__main__":
    main()
