"""Loop throughput: the serial loop against the env pool with overlap, side by side in one
process, and a projection of one paper exploration run's wall time.

1. The env pool alone (uniform actions, no learning): one env in this process, then the
   pool at E = 1, 2, ..., and for each E > 1 E free processes (one env each, stepping on
   their own: what E envs can do on this machine without lockstep or a parent); frames/s,
   speed-up over the one env (the median, and the range, of each repeat's ratio to the one
   env of that repeat; the repeats run the batches in alternate order), memory per worker
   (PSS and private MB, from /proc) and the workers' CPU use (1.00: a worker never sleeps;
   its wait awake for its next command, `SPIN_SECONDS`, counts as use).
2. The training loop (`focus explore` of --agent on --env, with --budget's schedule and
   --preset agents, --frames per run): the serial loop (envs {num: 1, overlap: false}, the
   loop as it was) and the pool with overlap at E = 1, 2, ... (evaluations on the budget's
   `eval_workers`, at least one, of their own); end-to-end frames/s and
   updates/s over the run (start-up excluded), the same frames/s without the evaluations'
   time, the shares of its wall time, and the speed-ups over the serial loop.
3. A PROJECTION, not a measurement: one exploration run of the paper budget on a node of
   --cores cores, for each env measured in 1, from the rates measured above (the env's step
   time, the pool's CPU per env step, the act and bookkeeping times of the largest E, an
   eval step's time besides simulation, the time to copy and to save a paper-size
   checkpoint) and --t-update seconds per paper-size update: with overlap the learner's
   updates run beside the loop's acting, stepping and sampling, evaluations beside training
   and checkpoint writes beside both; serially, everything adds up.

    python benchmarks/bench_loop.py [--env rs_lift] [--ms-env ms_banana] [--agent focus]
        [--preset small] [--budget quick] [--frames 2000] [--envs 1 2] [--cores 16]
        [--t-update 0.1] [--repeats 1] [--pool-only]

With --repeats R every measurement is taken R times, the configurations interleaved (so a
change in the machine's load hits all of them), and the median is shown.

--pool-only measures part 1 alone.

ManiSkill envs need assets (`focus assets download`, or MS_ASSET_DIR pointing at generated
ones); a ManiSkill env whose assets are missing is skipped.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import multiprocessing as mp
import os
import signal
import tempfile
import time
from dataclasses import replace
from multiprocessing.connection import Connection
from pathlib import Path
from typing import NamedTuple

import numpy as np

from focus.envs import make_env
from focus.envs.config import load_env_config
from focus.envs.driver import run_episodes
from focus.envs.pool import REPLY_TIMEOUT, EnvBatch, EnvPool, LocalEnvs, one_thread_each
from focus.errors import ConfigError, EnvWorkerError, MissingAssetsError
from focus.runner.config import check_rounds, load_run_config

# torch and the runner are imported where they are used: the pool's spawned workers import
# this module again, and should carry only what an env needs.

PARTS = ("step", "act", "sample", "update", "replay", "eval", "checkpoint", "logging")


def memory_mb(pid: int) -> tuple[float, float]:
    """(PSS, private) MB of process `pid`."""
    values = {}
    for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines()[1:]:
        key, value, *_ = line.split()
        values[key.rstrip(":")] = int(value) / 1024
    return values["Pss"], values["Private_Clean"] + values["Private_Dirty"]


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of process `pid` so far (all its threads)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Rates(NamedTuple):
    frames: float  # frames/s of all envs
    parent: float  # this process's CPU seconds per env step (the pool's and driver's cost)
    busy: float  # the workers' CPU use over the wall time, per worker (NaN in-process)


def random_rates(envs: EnvBatch, steps: int) -> Rates:
    """Whole episodes of uniform actions on all E envs, through the driver (its bookkeeping
    while the envs step). Env i gets the same seeds and actions in every batch and repeat,
    so batches differ only in how they step (a ManiSkill step's cost depends on the robot's
    pose: 30-45 ms here)."""
    config = envs.config
    rounds = max(1, round(steps / config.episode_steps))
    envs.reset(list(range(envs.num)))  # warm-up: the first reset builds render state
    rngs = [np.random.default_rng(i) for i in range(envs.num)]

    def act(obs: dict, infos: list) -> np.ndarray:
        return np.stack([rng.uniform(-1, 1, 4) for rng in rngs]).astype(np.float32)

    pids = envs.pids if isinstance(envs, EnvPool) else []
    workers = [cpu_seconds(pid) for pid in pids]
    start, cpu = time.perf_counter(), time.process_time()
    for r in range(rounds):
        run_episodes(envs, [r * envs.num + i for i in range(envs.num)], act, overlap=True)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    busy = sum(cpu_seconds(pid) for pid in pids) - sum(workers)
    env_steps = rounds * envs.num * config.episode_steps
    return Rates(
        env_steps * config.action_repeat / wall,
        cpu / env_steps,
        busy / (wall * len(pids)) if pids else math.nan,
    )


def _run_freely(name: str, index: int, num: int, conn: Connection) -> None:
    """Process `index` of a `FreeEnvs`: builds env `name`; then, for each number of episodes
    it receives, runs them with the seeds and uniform actions `random_rates` gives env
    `index`, and sends back when it started and ended (the monotonic clock is the machine's)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent closes us
    env = make_env(name)
    env.reset(seed=index)  # the first reset builds render state
    conn.send("ready")
    while episodes := conn.recv():
        rng = np.random.default_rng(index)
        start = time.perf_counter()
        for r in range(episodes):
            env.reset(seed=r * num + index)
            for _ in range(env.config.episode_steps):
                env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        conn.send((start, time.perf_counter()))
    env.close()


class FreeEnvs:
    """E envs in E processes that step on their own, with no pool, no lockstep and no parent
    in the way: what E envs can do on this machine at all (they still share its cores,
    caches and memory bandwidth), against which the lockstep pool is measured."""

    def __init__(self, name: str, num: int) -> None:
        context = mp.get_context("spawn")
        self.num, self.config = num, load_env_config(name)
        self._conns: list[Connection] = []
        self._procs: list[mp.process.BaseProcess] = []
        try:
            for index in range(num):
                parent, child = context.Pipe()
                proc = context.Process(
                    target=_run_freely, args=(name, index, num, child), daemon=True
                )
                with one_thread_each():
                    proc.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(proc)
            self._replies()  # each has built its env
        except BaseException:
            self.close()
            raise

    def _replies(self) -> list:
        replies = []
        for index, conn in enumerate(self._conns):
            if not conn.poll(REPLY_TIMEOUT):
                raise EnvWorkerError(f"free env process {index} did not answer")
            replies.append(conn.recv())  # EOFError where it died
        return replies

    def rates(self, steps: int) -> Rates:
        """All E envs run `steps` agent steps (whole episodes, as `random_rates`) at once:
        their frames over the time from the first start to the last end."""
        episodes = max(1, round(steps / self.config.episode_steps))
        for conn in self._conns:
            conn.send(episodes)
        spans = self._replies()
        frames = self.num * episodes * self.config.episode_steps * self.config.action_repeat
        wall = max(end for _, end in spans) - min(start for start, _ in spans)
        return Rates(frames / wall, math.nan, math.nan)

    def close(self) -> None:
        for conn in self._conns:
            with contextlib.suppress(OSError):
                conn.send(0)
        for proc in self._procs:
            proc.join(timeout=10.0)
            if proc.is_alive():
                proc.kill()
                proc.join()


def median_index(values: list[float]) -> int:
    return int(np.argsort(values)[len(values) // 2])


def bench_pool(
    name: str, counts: list[int], steps: int, repeats: int
) -> tuple[float, float] | None:
    """Prints the pool-alone table of env `name` (the median of `repeats` interleaved
    measurements); returns one env's seconds per agent step in this process and this
    process's CPU seconds per env step with the largest pool."""
    try:
        batches: dict[str, EnvBatch | FreeEnvs] = {"1 in-process": LocalEnvs([make_env(name)])}
    except MissingAssetsError:
        print(f"{name}: skipped, ManiSkill assets missing (focus assets download)")
        return None
    try:
        for num in counts:
            batches[f"pool E={num}"] = EnvPool(name, num)
        if max(counts) > 1:  # the bound for the largest pool (more would double the memory)
            batches[f"{max(counts)} free processes"] = FreeEnvs(name, max(counts))
        measured: dict[str, list[Rates]] = {label: [] for label in batches}
        # Interleaved, so that a change of load hits every batch, in alternate order, so that
        # a steady drift of the machine's speed favours no batch over the repeats.
        for repeat in range(repeats):
            for label, envs in list(batches.items())[:: 1 if repeat % 2 == 0 else -1]:
                free = isinstance(envs, FreeEnvs)
                measured[label].append(envs.rates(steps) if free else random_rates(envs, steps))
        memory = {
            label: [memory_mb(pid) for pid in envs.pids]
            for label, envs in batches.items()
            if isinstance(envs, EnvPool)
        }
    finally:
        for envs in batches.values():
            envs.close()
    rates = {}
    for label, values in measured.items():
        rates[label] = values[median_index([r.frames for r in values])]
    single = rates["1 in-process"].frames
    # Each repeat's speed-up against the one env of the same repeat.
    singles = measured["1 in-process"]
    ratios = {
        label: [r.frames / one.frames for r, one in zip(values, singles, strict=True)]
        for label, values in measured.items()
    }
    print(f"\n{name}, uniform actions, no learning ({steps} agent steps per env):")
    print(
        f"{'envs':<16} {'frames/s':>9} {'speed-up':>9} {'range':>11} {'PSS MB/worker':>14} "
        f"{'private MB':>11} {'parent CPU ms/env step':>23} {'worker CPU use':>15}"
    )
    for label, (rate, parent, busy) in rates.items():
        spread = f"{min(ratios[label]):.2f}-{max(ratios[label]):.2f}"
        row = f"{label:<16} {rate:>9.1f} {float(np.median(ratios[label])):>9.2f} {spread:>11}"
        if label in memory:
            pss, private = (float(np.mean(c)) for c in zip(*memory[label], strict=True))
            row += f" {pss:>14.0f} {private:>11.0f} {parent * 1000:>23.2f} {busy:>15.2f}"
        print(row)
    return load_env_config(name).action_repeat / single, rates[f"pool E={max(counts)}"].parent


def bench_loop(args: argparse.Namespace, counts: list[int]) -> list[dict]:
    """Prints the loop table (per mode the run of median frames/s among `args.repeats`,
    interleaved); returns those runs' summaries with their mode and E."""
    import torch

    from focus.runner.loop import RunSpec, run_stage

    print(
        f"\nloop: explore {args.env} {args.agent}, budget {args.budget} schedule, "
        f"{args.preset} preset, {args.frames} frames per run, device "
        f"{'cuda' if torch.cuda.is_available() else 'cpu'} ({torch.get_num_threads()} threads), "
        f"median of {args.repeats}"
    )
    modes = [("serial", 1, False)] + [("pool+overlap", num, True) for num in counts]
    measured: dict[tuple, list[dict]] = {mode: [] for mode in modes}
    # With overlap, evaluations on workers of their own (the budget's count, at least one).
    eval_workers = max(load_run_config(args.budget).envs.eval_workers, 1)
    for _ in range(args.repeats):
        for mode, num, overlap in modes:
            overrides = {
                "explore": {"frames": args.frames},
                "agent_preset": args.preset,
                "envs": {"num": num, "overlap": overlap, "eval_workers": eval_workers * overlap},
            }
            with tempfile.TemporaryDirectory() as run_dir:
                spec = RunSpec("explore", args.env, args.agent, 0, Path(run_dir), args.budget)
                summary = run_stage(replace(spec, run_overrides=overrides))
            wall = summary["wall_seconds_last_session"]
            eval_seconds = summary["wall_seconds_by_part"].get("eval", 0.0)
            summary.update(mode=mode, num=num, load=os.getloadavg()[0])
            summary.update(rate=summary["frames"] / wall)
            summary.update(training=summary["frames"] / (wall - eval_seconds))
            measured[(mode, num, overlap)].append(summary)
    shares = " ".join(f"{p:>6}" for p in PARTS)
    print(
        f"{'mode':<18} {'frames/s':>9} {'updates/s':>10} {'speed-up':>9} "
        f"{'w/o eval':>9} {'speed-up':>9} {'load':>5}  % of wall: {shares}"
    )
    runs = []
    for values in measured.values():
        run = values[median_index([v["rate"] for v in values])]
        runs.append(run)
        wall, parts = run["wall_seconds_last_session"], run["wall_seconds_by_part"]
        shares = " ".join(f"{100 * parts.get(p, 0.0) / wall:>6.1f}" for p in PARTS)
        label = run["mode"] if run["mode"] == "serial" else f"{run['mode']} E={run['num']}"
        print(
            f"{label:<18} {run['rate']:>9.1f} {run['updates'] / wall:>10.2f} "
            f"{run['rate'] / runs[0]['rate']:>9.2f} {run['training']:>9.1f} "
            f"{run['training'] / runs[0]['training']:>9.2f} {run['load']:>5.1f}  "
            f"{'':>10} {shares}"
        )
    return runs


def paper_checkpoint_seconds(name: str, agent: str) -> tuple[float, float, float]:
    """(seconds to copy, seconds to save, MB) of a checkpoint of a paper-size agent for env
    `name`: its state and Adam's two moments per parameter (their size after the first
    update). The copy is what the loop waits for; a thread writes it meanwhile."""
    import torch

    from focus.agents import load_agent_config, make_agent
    from focus.files import checkpoint

    env = make_env(name)
    spaces = env.observation_space, env.action_space
    env.close()
    model = make_agent(agent, *spaces, load_agent_config(agent, "paper", {"device": "cpu"}))
    state = model.state_dict()
    modules = [model.wm, model.task] + ([model.expl] if model.expl is not None else [])
    params = [p.detach() for m in modules for p in m.parameters()]
    state["moments"] = [torch.zeros_like(p) for p in params for _ in range(2)]
    size = sum(p.numel() * p.element_size() for p in params) * 3 / 2**20
    start = time.perf_counter()
    copied = checkpoint.detached(state)
    t_copy = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        checkpoint.save(Path(folder), copied)
        return t_copy, time.perf_counter() - start, size


def project(args: argparse.Namespace, runs: list[dict], envs: dict[str, tuple]) -> None:
    """Prints the projection of one paper exploration run (serial and pool + overlap) for
    each env in `envs` (name -> its one-env step time and the pool's CPU per env step)."""
    import torch

    paper = load_run_config("paper")
    env = load_env_config(args.env)
    repeat, steps_per_episode = env.action_repeat, env.episode_steps
    frames, num = paper.explore.frames, paper.envs.num
    updates = (frames - paper.seed_frames + repeat) // paper.train_every
    evals = frames // paper.eval_every
    eval_num = min(paper.envs.eval_workers, paper.eval_episodes)  # their own workers
    t_copy, t_save, ckpt_mb = paper_checkpoint_seconds(args.env, args.agent)
    checkpoints = frames // paper.checkpoint_every + len(paper.milestones)
    pool = {run["num"]: run for run in runs if run["mode"] != "serial"}
    largest, serial = pool[max(pool)], runs[0]

    def per_step(run: dict) -> tuple[float, float, float]:
        """Seconds per step of its E envs: act; bookkeeping (replay, logs) per env; and
        sampling a batch, per update."""
        parts, n = run["wall_seconds_by_part"], run["num"]
        steps = run["frames"] / (n * repeat)
        book = (parts.get("replay", 0.0) + parts.get("logging", 0.0)) / (steps * n)
        return parts.get("act", 0.0) / steps, book, parts.get("sample", 0.0) / run["updates"]

    t_act, t_book, t_sample = per_step(largest)
    t_act_1, t_book_1, t_sample_1 = per_step(serial)
    # An evaluation step of the serial run, less the simulation: acting and bookkeeping. Its
    # episodes have the measured budget's length, which may differ from the paper run's.
    measured = load_run_config(args.budget)
    measured_steps = load_env_config(args.env, measured.env_overrides).episode_steps
    eval_episodes = serial["evaluations"] * measured.eval_episodes
    t_eval = serial["wall_seconds_by_part"]["eval"] / (eval_episodes * measured_steps)
    t_eval_rest = max(t_eval - envs[args.env][0], 0.0)
    u = num * repeat / paper.train_every  # updates per step of the E envs
    round_frames = num * repeat * steps_per_episode
    with_eval = round_frames / paper.eval_every  # share of rounds beside an evaluation
    print(
        f"\nPROJECTION (not a measurement): one paper exploration run of {args.agent}: "
        f"{frames} frames, {updates} updates at t_update = {args.t_update} s (given), "
        f"{evals} evaluations of {paper.eval_episodes} episodes on {eval_num} workers of "
        f"their own, {checkpoints} checkpoints; a node of {args.cores} cores, E = {num} "
        f"(paper budget)."
    )
    print(
        f"  measured here: act {t_act * 1000:.1f} ms per step of E={largest['num']} "
        f"({args.preset} preset, {'cuda' if torch.cuda.is_available() else 'cpu'}), "
        f"{t_act_1 * 1000:.1f} ms serially; bookkeeping {t_book * 1000:.2f} ms per env step; "
        f"sampling {t_sample * 1000:.1f} ms per batch; an eval step {t_eval * 1000:.1f} ms "
        f"on {args.env} ({t_eval_rest * 1000:.1f} ms besides simulation); a paper-size "
        f"checkpoint ({ckpt_mb:.0f} MB) copied in {t_copy:.2f} s, saved in {t_save:.2f} s"
    )
    print(
        "  model: with overlap the loop's thread acts, steps the envs and samples batches "
        "while the learner's thread updates, at most one update ahead of the policy: a step "
        "of E envs costs max(u * t_update, (u - 1)+ * t_update + act + simulation + "
        "bookkeeping + u * sampling), u updates per step; evaluations run on their own "
        "workers beside training (simulation slowed where workers outnumber cores - 1); "
        "the loop waits only for each checkpoint's copy. Serially every part adds up."
    )
    cores = max(args.cores - 1, 1)  # one core for the learner
    for name, (t_sim, t_pool) in envs.items():

        def loop(workers: int, t_sim: float = t_sim, t_pool: float = t_pool) -> float:
            """The loop thread's own work per step: act, simulation, bookkeeping, sampling."""
            sim = t_sim * max(1.0, workers / cores)
            return t_act + sim + num * (t_book + t_pool) + u * t_sample

        def step(workers: int) -> float:
            return max(u * args.t_update, max(u - 1.0, 0.0) * args.t_update + loop(workers))

        steps = frames / (num * repeat)
        step_s = (1 - with_eval) * step(num) + with_eval * step(num + eval_num)
        pool_s = steps * step_s + checkpoints * t_copy
        eval_step = t_sim + t_eval_rest
        serial_s = (
            frames / repeat * (t_act_1 + t_sim + t_book_1)
            + updates * (args.t_update + t_sample_1)
            + evals * paper.eval_episodes * steps_per_episode * eval_step
            + checkpoints * (t_copy + t_save)
        )
        print(
            f"  {name}: one env {t_sim * 1000:.1f} ms per agent step, the pool "
            f"{t_pool * 1000:.2f} ms of this process's CPU per env step.\n"
            f"    serial loop (E=1, no overlap): {serial_s / 3600:.1f} h (simulation "
            f"{frames / repeat * t_sim / 3600:.1f} h + updates "
            f"{updates * args.t_update / 3600:.1f} h + the rest)\n"
            f"    pool E={num} with overlap: {pool_s / 3600:.2f} h (updates alone "
            f"{updates * args.t_update / 3600:.2f} h; per step the loop's thread works "
            f"{loop(num) * 1000:.0f} ms, the learner {u * args.t_update * 1000:.0f} ms)"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="rs_lift")
    parser.add_argument("--ms-env", default="ms_banana", help="a ManiSkill env for the pool")
    parser.add_argument("--agent", default="focus")
    parser.add_argument("--preset", default="small")
    parser.add_argument("--budget", default="quick", help="the schedule (train ratio, evals)")
    parser.add_argument("--frames", type=int, default=2000, help="frames per loop run")
    parser.add_argument("--pool-steps", type=int, default=500, help="agent steps per env")
    parser.add_argument("--envs", type=int, nargs="+", help="E values (default 1..cores)")
    parser.add_argument("--cores", type=int, default=16, help="cores of the projected node")
    parser.add_argument("--t-update", type=float, default=0.1, help="s per paper-size update")
    parser.add_argument("--repeats", type=int, default=1, help="interleaved repeats (median)")
    parser.add_argument("--pool-only", action="store_true", help="the env pool table alone")
    args = parser.parse_args()
    counts = args.envs or list(range(1, (os.cpu_count() or 1) + 1))
    print(f"cores here: {os.cpu_count()}; load average {os.getloadavg()}")
    envs = {}
    for name in (args.env, args.ms_env):
        if name and (rates := bench_pool(name, counts, args.pool_steps, args.repeats)):
            envs[name] = rates
    if args.pool_only:
        print(f"load average at the end {os.getloadavg()}")
        return
    run_config = load_run_config(args.budget)
    allowed = []
    for num in counts:
        try:
            check_rounds(
                load_run_config(args.budget, {"envs": {"num": num, "overlap": True}}),
                load_env_config(args.env, run_config.env_overrides),
            )
            allowed.append(num)
        except ConfigError as err:
            print(f"loop E={num} skipped: {err}")
    runs = bench_loop(args, allowed)
    project(args, runs, envs)
    print(f"load average at the end {os.getloadavg()}")


if __name__ == "__main__":
    main()
