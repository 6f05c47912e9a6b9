"""Update cost per agent and size preset on the available device.

Prints, per agent and preset: ms per full update (world model + both actor-critics), ms per
world-model step alone, peak memory, and the FOCUS / Dreamer full-update ratio per preset.
It also counts, for one update, the floating-point operations of its matrix products and
convolutions (torch's FlopCounterMode) and the number of dispatched tensor operations, which
is about the number of GPU kernel launches. Together they bound an update's time on any
device: FLOPs / throughput when compute-bound, ops x launch latency when latency-bound.
Also times the chunked particle-based entropy at M = 16,384 points of 2,304 dims. With
several `--protocols`, each agent is timed under each protocol in turn (config/protocols/),
and the last protocol's time over the first's is printed per agent and preset.

    python benchmarks/bench_update.py [--presets paper small] [--repeats 3] [--objects 2]
        [--protocols text code] [--agents focus dreamer]
        [--repeats 0]  (no timing: the FLOPs and operations of one update only)
        [--compile]   (also each agent with `compile: true`, after a warm-up that compiles)
"""

from __future__ import annotations

import argparse
import math
import resource
import threading
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils.flop_counter import FlopCounterMode

from focus.agents import load_agent_config, make_agent
from focus.agents.entropy import pbe_reward
from focus.protocols import load_protocol

AGENTS = ("focus", "dreamer", "p2e", "apt")


def spaces(objects: int) -> tuple[gym.spaces.Dict, gym.spaces.Box]:
    obs = gym.spaces.Dict(
        {
            "rgb": gym.spaces.Box(0, 255, (64, 64, 3), np.uint8),
            "depth": gym.spaces.Box(0.0, np.inf, (64, 64, 1), np.float32),
            "segmentation": gym.spaces.Box(0, objects, (64, 64), np.uint8),
            "proprio": gym.spaces.Box(-np.inf, np.inf, (25,), np.float32),
            "object_pos": gym.spaces.Box(-np.inf, np.inf, (objects, 3), np.float32),
        }
    )
    return obs, gym.spaces.Box(-1.0, 1.0, (4,), np.float32)


def random_batch(batch: int, length: int, objects: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    first = np.zeros((batch, length), dtype=bool)
    first[:, 0] = True
    return {
        "rgb": rng.integers(0, 256, (batch, length, 64, 64, 3), dtype=np.uint8),
        "depth": rng.uniform(0.3, 3.0, (batch, length, 64, 64, 1)).astype(np.float32),
        "segmentation": rng.integers(0, objects + 1, (batch, length, 64, 64), dtype=np.uint8),
        "proprio": rng.normal(size=(batch, length, 25)).astype(np.float32),
        "object_pos": rng.uniform(-0.3, 0.3, (batch, length, objects, 3)).astype(np.float32),
        "action": rng.uniform(-1, 1, (batch, length, 4)).astype(np.float32),
        "reward": rng.normal(size=(batch, length)).astype(np.float32),
        "is_first": first,
    }


def sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


class PeakMemory:
    """Peak memory (MB) while the block runs: the CUDA allocator's peak on CUDA; on the CPU the
    process's resident set, sampled every 5 ms (ru_maxrss never falls, so it cannot tell one
    agent's peak from an earlier one's)."""

    def __init__(self, device: torch.device) -> None:
        self.device = device
        self.start = self.peak = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    @staticmethod
    def resident_mb() -> float:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
        return pages * resource.getpagesize() / 2**20

    def _sample(self) -> None:
        while not self._stop.wait(0.005):
            self.peak = max(self.peak, self.resident_mb())

    def __enter__(self) -> PeakMemory:
        if self.device.type == "cuda":
            torch.cuda.reset_peak_memory_stats(self.device)
            self.start = torch.cuda.memory_allocated(self.device) / 2**20
        else:
            self.start = self.peak = self.resident_mb()
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.device.type == "cuda":
            self.peak = torch.cuda.max_memory_allocated(self.device) / 2**20
        else:
            self._stop.set()
            self._thread.join()
            self.peak = max(self.peak, self.resident_mb())


def distance_flops(x1_shape, x2_shape, *args, out_shape=None, **kwargs) -> int:
    """Pairwise distances as a matrix product (torch's route for large sets): 2 M N D."""
    return 2 * math.prod(out_shape) * x1_shape[-1]


DISTANCES = {
    torch.ops.aten._euclidean_dist: distance_flops,
    torch.ops.aten._cdist_forward: distance_flops,
}


class OpCounter(TorchDispatchMode):
    """Counts the tensor operations dispatched to the backend."""

    def __init__(self) -> None:
        super().__init__()
        self.ops = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        self.ops += 1
        return func(*args, **(kwargs or {}))


def measure(
    name: str,
    preset: str,
    objects: int,
    repeats: int,
    compile_: bool = False,
    protocol: str = "text",
) -> tuple[float, float, float, float, int]:
    """ms per update, ms per world-model step, peak MB, GFLOP and ops per update."""
    cfg = load_agent_config(name, preset, {"compile": compile_}, load_protocol(protocol))
    obs, act = spaces(objects)
    agent = make_agent(name, obs, act, cfg)
    device = agent.device
    batch = random_batch(cfg.batch_size, cfg.batch_length, objects)
    data = {k: batch[k] for k in agent.batch_keys}
    full = model = peak = math.nan
    if repeats:  # none: only the count below
        with PeakMemory(device) as memory:
            agent.update(data)  # warm-up
            sync(device)
            start = time.perf_counter()
            for _ in range(repeats):
                agent.update(data)
            sync(device)
            full = (time.perf_counter() - start) / repeats * 1000
            tensors = agent.batch_tensors(data)
            start = time.perf_counter()
            for _ in range(repeats):
                agent.train_world_model(tensors)
            sync(device)
            model = (time.perf_counter() - start) / repeats * 1000
        peak = memory.peak
    if compile_:
        return full, model, peak, math.nan, 0  # counted on the eager agent
    with FlopCounterMode(display=False, custom_mapping=DISTANCES) as flops, OpCounter() as ops:
        agent.update(data)
    return full, model, peak, flops.get_total_flops() / 1e9, ops.ops


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["paper", "small"])
    parser.add_argument("--agents", nargs="+", default=list(AGENTS))
    parser.add_argument("--repeats", type=int, default=3, help="0: count FLOPs and ops only")
    parser.add_argument("--objects", type=int, default=2)
    parser.add_argument("--protocols", nargs="+", default=["text"])
    parser.add_argument(
        "--compile", action="store_true", help="also time each agent with compile: true"
    )
    args = parser.parse_args()
    device = "cuda" if torch.cuda.is_available() else f"cpu ({torch.get_num_threads()} threads)"
    print(f"device: {device}; objects: {args.objects}; peak MB: CUDA allocator or process RSS")
    # First, while the heap holds no freed memory that would hide its growth.
    points = torch.randn(16384, 2304, device="cuda" if torch.cuda.is_available() else "cpu")
    with PeakMemory(points.device) as memory:
        start = time.perf_counter()
        pbe_reward(points, k=30, budget_mb=64)
        sync(points.device)
        elapsed = (time.perf_counter() - start) * 1000
    print(
        f"PBE M=16384 D=2304 k=30: {elapsed:.0f} ms, "
        f"peak memory +{memory.peak - memory.start:.0f} MB"
    )
    print(
        f"{'agent':<8} {'preset':<6} {'protocol':<8} {'update ms':>10} {'wm step ms':>11} "
        f"{'peak MB':>9} {'GFLOP':>8} {'ops':>7}"
    )
    first, last = args.protocols[0], args.protocols[-1]
    for preset in args.presets:
        full, gflop = {}, {}
        for name in args.agents:
            times = {}
            for protocol in args.protocols:
                times[protocol], model, peak, flop, ops = measure(
                    name, preset, args.objects, args.repeats, protocol=protocol
                )
                print(
                    f"{name:<8} {preset:<6} {protocol:<8} {times[protocol]:>10.1f} "
                    f"{model:>11.1f} {peak:>9.0f} {flop:>8.1f} {ops:>7}"
                )
                if protocol == first:
                    gflop[name] = flop
            full[name] = times[first]
            if len(times) > 1:
                ratio = times[last] / times[first]
                print(f"{name} ({preset}): update time {last} / {first} {ratio:.2f}")
            if args.compile:
                compiled, model, peak, _, _ = measure(
                    name, preset, args.objects, args.repeats, compile_=True
                )
                label = f"{name}+c"
                print(
                    f"{label:<8} {preset:<6} {compiled:>10.1f} {model:>11.1f} {peak:>9.0f} "
                    f"(compile: true; eager / compiled {full[name] / compiled:.2f})"
                )
        if "focus" in full and "dreamer" in full:
            print(
                f"FOCUS / Dreamer ({preset}): update time {full['focus'] / full['dreamer']:.2f}, "
                f"FLOPs {gflop['focus'] / gflop['dreamer']:.2f}"
            )


if __name__ == "__main__":
    main()
