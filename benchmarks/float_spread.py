"""How far one training run's logged floats move with the CPU's arithmetic paths.

Runs the command of `test_serial_loop_reproduces_the_loop_before_the_env_pool` (rs_lift,
Dreamer, ci budget, 150 frames, serial loop) once per setting, each in a fresh process, and
prints per CSV column the largest relative difference from the golden files in
`tests/data/serial_explore/`. The machine settings stand in for another CPU: torch's thread
count, its vector kernels (`ATEN_CPU_CAPABILITY`), MKL's and oneDNN's instruction sets. The
behaviour settings (an agent hyperparameter moved by 1%, weight decay off) show what a
tolerance must still catch. The test's tolerance is derived from both (`FLOAT_REL` there).

    python benchmarks/float_spread.py [--settings base threads1 ...] [--frames 150]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "serial_explore"
FILES = ("episodes", "eval", "train")
# name -> (environment variables, agent overrides)
MACHINES: dict[str, dict[str, str]] = {
    "base": {},
    "threads1": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"},
    "threads3": {"OMP_NUM_THREADS": "3", "MKL_NUM_THREADS": "3"},
    "aten_default": {"ATEN_CPU_CAPABILITY": "default"},
    "mkl_sse42": {"MKL_ENABLE_INSTRUCTIONS": "SSE4_2"},
    "onednn_sse41": {"ONEDNN_MAX_CPU_ISA": "SSE41"},
    "all_scalar": {
        "ATEN_CPU_CAPABILITY": "default",
        "MKL_ENABLE_INSTRUCTIONS": "SSE4_2",
        "ONEDNN_MAX_CPU_ISA": "SSE41",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    },
}
BEHAVIOURS: dict[str, dict] = {
    "model_lr+1%": {"model_opt": {"lr": 3.03e-4}},
    "kl_dyn-1%": {"loss": {"kl_dyn": 0.495}},
    "no_weight_decay": {"model_opt": {"weight_decay": 0.0}},
}
SETTINGS = {
    **{k: (v, {}) for k, v in MACHINES.items()},
    **{k: ({}, v) for k, v in BEHAVIOURS.items()},
}
_RUN = """
import json, sys
from focus.runner.loop import RunSpec, run_stage
overrides = {"explore": {"frames": int(sys.argv[2])}, "train_every": 10,
             "envs": {"num": 1, "overlap": False}}
run_stage(RunSpec("explore", "rs_lift", "dreamer", 0, sys.argv[1], "ci", run_overrides=overrides,
                  agent_overrides=json.loads(sys.argv[3])))
"""


def rows(path: Path) -> list[dict[str, float]]:
    with path.open(newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def relative(a: float, b: float) -> float:
    return abs(a - b) / max(abs(a), abs(b)) if a != b else 0.0


def spread(run_dir: Path) -> dict[str, float]:
    """file.column -> largest relative difference from the golden run (inf: rows differ)."""
    out: dict[str, float] = {}
    for name in FILES:
        got, want = rows(run_dir / f"{name}.csv"), rows(GOLDEN / f"{name}.csv")
        for row in got:
            row.pop("worker", None)
        if len(got) != len(want):
            out[f"{name}.rows"] = float("inf")
            continue
        for column in want[0]:
            diffs = [relative(g[column], w[column]) for g, w in zip(got, want, strict=True)]
            out[f"{name}.{column}"] = max(diffs)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    parser.add_argument("--frames", type=int, default=150)
    args = parser.parse_args()
    results = {}
    for name in args.settings:
        with tempfile.TemporaryDirectory() as tmp:
            variables, agent = SETTINGS[name]
            env = {**os.environ, **variables, "PYTHONPATH": str(ROOT)}
            command = [sys.executable, "-c", _RUN, tmp, str(args.frames), json.dumps(agent)]
            subprocess.run(command, check=True, env=env, cwd=ROOT, capture_output=True)
            results[name] = spread(Path(tmp))
        worst = max(results[name].items(), key=lambda kv: kv[1])
        print(f"{name}: worst {worst[0]} {worst[1]:.3g}", flush=True)
    columns = sorted({c for r in results.values() for c in r})
    print(f"\n{'column':36s}" + "".join(f"{n:>14s}" for n in results))
    for column in columns:
        cells = "".join(f"{results[n].get(column, float('nan')):14.3g}" for n in results)
        print(f"{column:36s}{cells}")


if __name__ == "__main__":
    main()
