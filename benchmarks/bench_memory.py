"""Memory at the paper's model size, per agent: its parameter count, the resident memory of a
process that built it and ran one update on the CPU, and its checkpoint: the bytes of the file
a run writes (`focus.files.checkpoint.save` of a run's state), split into weights, optimiser
state and the rest (counters, random generators, the replay's index), and how many such files
a paper run keeps per stage. Each agent in a fresh process, so that its peak is its own.

    .venv/bin/python -m benchmarks.bench_memory [--agents focus dreamer p2e apt]
        [--preset paper] [--json docs/cost/memory.json]
"""

from __future__ import annotations

import argparse
import io
import json
import resource
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

from benchmarks.first_contact import host

ROOT = Path(__file__).resolve().parents[1]
AGENTS = ("focus", "dreamer", "p2e", "apt")
OBJECTS = 2  # rs_stack's cubes: the most objects of a robosuite env
WEIGHTS = ("wm", "task", "expl", "extras")
OPTIMISERS = ("model_opt", "task_opt", "expl_opt")


def _resident_mb() -> float:
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * resource.getpagesize() / 2**20


def _bytes(state: object) -> int:
    import torch

    buffer = io.BytesIO()
    torch.save(state, buffer)
    return buffer.tell()


def measure(agent_name: str, preset: str) -> dict:
    """One agent, in this process: built, one update, its checkpoint written and measured."""
    import numpy as np
    import torch

    from benchmarks.bench_update import random_batch, spaces
    from focus.agents import load_agent_config, make_agent
    from focus.files import checkpoint

    before = _resident_mb()
    cfg = load_agent_config(agent_name, preset)
    obs, act = spaces(OBJECTS)
    agent = make_agent(agent_name, obs, act, cfg)
    built = _resident_mb()
    batch = random_batch(cfg.batch_size, cfg.batch_length, OBJECTS)
    started = time.perf_counter()
    agent.update({key: batch[key] for key in agent.batch_keys})
    seconds = time.perf_counter() - started
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    modules = [m for m in vars(agent).values() if isinstance(m, torch.nn.Module)]
    extras = getattr(agent, "exploration", None)
    if extras is not None:
        modules += [m for m in vars(extras).values() if isinstance(m, torch.nn.Module)]
    parameters = {id(p): p.numel() for m in modules for p in m.parameters()}
    state = {
        "agent": agent.state_dict(),
        "numpy_rng": np.random.default_rng(0).bit_generator.state,
        "torch_rng": torch.get_rng_state(),
        "replay_last_id": 0,
    }
    with tempfile.TemporaryDirectory() as folder:
        written = checkpoint.save(Path(folder), state).stat().st_size
    agent_state = state["agent"]
    weights = sum(_bytes(agent_state[k]) for k in WEIGHTS if k in agent_state)
    optimisers = sum(_bytes(agent_state[k]) for k in OPTIMISERS if k in agent_state)
    return {
        "agent": agent_name,
        "preset": preset,
        "parameters": sum(parameters.values()),
        "batch": [cfg.batch_size, cfg.batch_length],
        "rss_start_mb": round(before),
        "rss_built_mb": round(built),
        "rss_peak_one_update_mb": round(peak),
        "update_s_cpu": round(seconds, 1),
        "torch_threads": torch.get_num_threads(),
        "checkpoint_bytes": written,
        "checkpoint_weights_bytes": weights,
        "checkpoint_optimiser_bytes": optimisers,
        "checkpoint_other_bytes": written - weights - optimisers,
    }


def checkpoints_kept(budget: str) -> dict[str, int]:
    """Files a run of each stage keeps at the end: `last` and `previous` (the rolling pair),
    and one per milestone within its frames."""
    from focus.runner.config import load_run_config

    run = load_run_config(budget)
    stages = {"explore": run.explore, "adapt": run.adapt, "dense": run.dense}
    return {
        stage: 2 + sum(m <= frames.frames for m in run.milestones)
        for stage, frames in stages.items()
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", nargs="+", default=list(AGENTS))
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--budget", default="paper", help="whose checkpoint counts")
    parser.add_argument("--json", type=Path, default=ROOT / "docs" / "cost" / "memory.json")
    parser.add_argument("--one", help=argparse.SUPPRESS)  # the child process: one agent
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(args.one, args.preset)))
        return
    rows = []
    print(
        f"{'agent':<8} {'parameters':>11} {'RSS built MB':>13} {'peak MB':>8} {'update s':>9} "
        f"{'checkpoint MB':>14} {'weights':>8} {'optimiser':>10}"
    )
    for name in args.agents:
        child = subprocess.run(
            [
                sys.executable,
                "-m",
                "benchmarks.bench_memory",
                "--one",
                name,
                "--preset",
                args.preset,
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        )
        row = json.loads(child.stdout.strip().splitlines()[-1])
        rows.append(row)
        print(
            f"{name:<8} {row['parameters']:>11,} {row['rss_built_mb']:>13} "
            f"{row['rss_peak_one_update_mb']:>8} {row['update_s_cpu']:>9} "
            f"{row['checkpoint_bytes'] / 1e6:>14.1f} {row['checkpoint_weights_bytes'] / 1e6:>8.1f} "
            f"{row['checkpoint_optimiser_bytes'] / 1e6:>10.1f}",
            flush=True,
        )
    kept = checkpoints_kept(args.budget)
    print(f"checkpoints a {args.budget} run keeps: {kept}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(
        json.dumps(
            {
                "date": datetime.now(UTC).isoformat(timespec="seconds"),
                "machine": host(),
                "command": "python -m benchmarks.bench_memory " + " ".join(sys.argv[1:]),
                "device": "cpu",
                "agents": rows,
                "checkpoints_kept": {"budget": args.budget, **kept},
            },
            indent=1,
        )
        + "\n"
    )


if __name__ == "__main__":
    main()
