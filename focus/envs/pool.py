"""Batches of E envs stepped in lockstep: `LocalEnvs` in this process, `EnvPool` in E worker
processes that own one env each and write their images into shared memory (only the
vectors (proprio, object positions), reward and info are pickled per step).

Both take one action per env (`send`) and then return what the envs did (`receive`), so a
caller can work while a pool's workers step: `receive(meanwhile)` runs `meanwhile` once, when
a core is free (the pool: as soon as fewer of its workers are still stepping than this process
has cores; on 2 cores with E = 2, once the first has answered, so that the caller's work does
not slow a worker down while both step, and every step of a lockstep batch waits for its
slowest worker). Observations come back batched, one array per key with row i for env i;
`reset(seeds)` and `send(actions)` address envs 0..n-1, n <= E.

A worker that has answered polls for its next command for up to `SPIN_SECONDS`, calling
`sched_yield` between polls, before it sleeps, where the pool's workers are no more than this
process's cores. The wait between two steps (for the slowest env of the batch, for the
caller's acting) is a few ms; an env in a process that slept 4 ms between its steps used
3-14% more CPU per step than back to back (robosuite, a 2-core VM), and the pool at E = 2
stepped 3-9% faster with the spin than without (medians, in three of four runs side by side).
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import multiprocessing as mp
import os
import pickle
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any, NamedTuple, Protocol

import gymnasium as gym
import numpy as np

from focus.envs.base import VECTOR_KEYS, ObjectCentricEnv, image_spaces
from focus.envs.config import EnvConfig, load_env_config
from focus.envs.registry import make_env
from focus.errors import EnvWorkerError, FocusError

Batch = dict[str, np.ndarray]
REPLY_TIMEOUT = 600.0  # seconds a worker may take to build its env or answer a command
_PR_SET_PDEATHSIG = 1  # prctl(2)
_CLOSE_TIMEOUT = 10.0  # seconds the workers get to close their envs before they are killed
SPIN_SECONDS = 0.005  # how long a worker waits awake for its next command (module docstring)


class Stepped(NamedTuple):
    """What n envs returned for one step each: `ends` is terminated or truncated."""

    obs: Batch
    rewards: list[float]
    ends: list[bool]
    infos: list[dict[str, Any]]


class EnvBatch(Protocol):
    num: int
    config: EnvConfig
    observation_space: gym.spaces.Dict
    action_space: gym.spaces.Box
    tasks: list[str]
    movable: bool

    def reset(self, seeds: Sequence[int]) -> tuple[Batch, list[dict[str, Any]]]: ...

    def send(self, actions: np.ndarray) -> None: ...

    def receive(self, meanwhile: Callable[[], None] | None = None) -> Stepped: ...

    def close(self) -> None: ...


def _stack(observations: Sequence[Mapping[str, np.ndarray]]) -> Batch:
    return {key: np.stack([obs[key] for obs in observations]) for key in observations[0]}


class LocalEnvs:
    """Envs of this process; `receive` steps them one after the other."""

    def __init__(self, envs: Sequence[ObjectCentricEnv]) -> None:
        self._envs = list(envs)
        first = self._envs[0]
        self.num = len(self._envs)
        self.config = first.config
        self.observation_space, self.action_space = first.observation_space, first.action_space
        self.tasks, self.movable = first.tasks, first.movable
        self._actions: np.ndarray | None = None

    def reset(self, seeds: Sequence[int]) -> tuple[Batch, list[dict[str, Any]]]:
        envs = self._envs[: len(seeds)]
        results = [env.reset(seed=seed) for env, seed in zip(envs, seeds, strict=True)]
        return _stack([obs for obs, _ in results]), [info for _, info in results]

    def send(self, actions: np.ndarray) -> None:
        self._actions = actions

    def receive(self, meanwhile: Callable[[], None] | None = None) -> Stepped:
        actions = self._actions
        assert actions is not None, "receive() without send()"
        if meanwhile is not None:
            meanwhile()
        results = [env.step(a) for env, a in zip(self._envs[: len(actions)], actions, strict=True)]
        self._actions = None
        return Stepped(
            _stack([r[0] for r in results]),
            [float(r[1]) for r in results],
            [bool(r[2] or r[3]) for r in results],
            [r[4] for r in results],
        )

    def close(self) -> None:
        for env in self._envs:
            env.close()


# A worker is one simulator on one core: its math libraries get one thread, and Mesa's CPU
# rasterisers (llvmpipe, lavapipe) none of their own (0: draw in the calling thread; the same
# images, see `single_threaded_cpu_rasteriser`), even where this process sets other values.
_ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
_ONE_THREAD["LP_NUM_THREADS"] = "0"


@contextlib.contextmanager
def one_thread_each() -> Iterator[None]:
    """Workers started in this block run single-threaded (`_ONE_THREAD`): E workers with a
    thread per core each would oversubscribe the node."""
    saved = {name: os.environ.get(name) for name in _ONE_THREAD}
    os.environ.update(_ONE_THREAD)
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name)
            else:
                os.environ[name] = value


def _cores() -> int:
    """The cores this process may run on (a batch job's share of the node)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _views(buffers: Mapping[str, Any], spaces: Mapping[str, gym.spaces.Box], num: int) -> Batch:
    return {
        key: np.frombuffer(buffers[key], dtype=space.dtype).reshape(num, *space.shape)
        for key, space in spaces.items()
    }


def _next_command(conn: Connection, spin: float) -> tuple[str, Any]:
    """The parent's next command: for up to `spin` seconds polled, yielding the core between
    polls, then read asleep."""
    if spin > 0:
        deadline = time.perf_counter() + spin
        while not conn.poll(0) and time.perf_counter() < deadline:
            os.sched_yield()
    return conn.recv()


def _serve(
    index: int,
    num: int,
    name: str,
    overrides: dict[str, Any],
    conn: Connection,
    buffers: dict[str, Any],
    spin: float,
) -> None:
    """Worker `index` of `num`: builds env `name`, then answers reset/step/close commands
    (polling for up to `spin` seconds after each answer) until closed or until the parent
    goes away (its end of the pipe closes)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the group; the parent closes us
    _die_with_parent()
    faulthandler.enable()  # a simulator crash prints the Python stack to the run's stderr
    env = None
    try:
        env = make_env(name, **overrides)
        _return_freed_memory()
        images = {k: v[index] for k, v in _views(buffers, image_spaces(env.config), num).items()}
        conn.send(("ok", (env.observation_space, env.action_space, env.movable)))
        while True:
            command, argument = _next_command(conn, spin)
            if command == "close":
                return
            if command == "reset":
                obs, info = env.reset(seed=argument)
                reply: tuple = ({k: obs[k] for k in VECTOR_KEYS}, info)
            else:
                obs, reward, terminated, truncated, info = env.step(argument)
                vectors = {k: obs[k] for k in VECTOR_KEYS}
                reply = (vectors, float(reward), bool(terminated or truncated), info)
            for key, view in images.items():
                view[...] = obs[key]
            conn.send(("ok", reply))
    except (EOFError, BrokenPipeError, ConnectionResetError):
        return  # the parent is gone: nobody to answer
    except BaseException as err:
        _report(conn, err)
    finally:
        if env is not None:
            env.close()


def _return_freed_memory() -> None:
    """Hands the heap that building the env freed back to the system (glibc keeps it
    otherwise): 100-200 MB a worker for robosuite and ManiSkill."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).malloc_trim(0)


def _die_with_parent() -> None:
    """On Linux, the kernel kills this worker when the thread that started it ends, even in
    the middle of a simulator call that never returns (elsewhere the closed pipe does it)."""
    if not sys.platform.startswith("linux"):
        return
    ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    parent = mp.parent_process()
    if parent is not None and os.getppid() != parent.pid:
        os._exit(1)  # the parent was gone before the request took effect


def _report(conn: Connection, err: BaseException) -> None:
    """Sends the error back: a `FocusError` as itself (its message is for users), anything
    else as its traceback."""
    error = err if isinstance(err, FocusError) else None
    try:
        pickle.dumps(error)
    except Exception:
        error = None
    with contextlib.suppress(OSError):
        conn.send(("error", (error, traceback.format_exc())))


class EnvPool:
    """E worker processes (spawned, so no simulator or CUDA state is forked), one env each.

    A worker that crashes, is killed or stops answering raises `EnvWorkerError` in the
    parent (with the worker's traceback where it has one); `close()` stops every worker, and
    a worker whose parent dies exits at its next read of the pipe."""

    def __init__(
        self,
        name: str,
        num: int,
        overrides: Mapping[str, Any] | None = None,
        timeout: float = REPLY_TIMEOUT,
    ) -> None:
        overrides = dict(overrides or {})
        self.name, self.num, self._timeout = name, num, timeout
        self.config = load_env_config(name, overrides)  # config errors surface here, at once
        self.tasks = list(self.config.tasks)
        spaces = image_spaces(self.config)
        context = mp.get_context("spawn")
        spin = SPIN_SECONDS if num <= _cores() else 0.0  # more would spin on each other's cores
        buffers = {
            key: context.RawArray("B", num * int(np.prod(space.shape)) * space.dtype.itemsize)
            for key, space in spaces.items()
        }
        self._images = _views(buffers, spaces, num)
        self._conns: list[Connection] = []
        self._procs: list[mp.process.BaseProcess] = []
        self._pending = 0  # workers the last command went to, until all their replies are read
        self._replies: dict[int, Any] = {}  # the replies to it read so far
        try:
            for index in range(num):
                parent, child = context.Pipe()
                proc = context.Process(
                    target=_serve,
                    args=(index, num, name, overrides, child, buffers, spin),
                    name=f"focus-env-{name}-{index}",
                    daemon=True,
                )
                with one_thread_each():
                    proc.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(proc)
            self._pending = num  # each worker answers once its env is built
            specs = self._gather(None)
        except BaseException:
            self.close()
            raise
        self.observation_space, self.action_space, self.movable = specs[0]

    @property
    def pids(self) -> list[int]:
        return [proc.pid for proc in self._procs]

    def reset(self, seeds: Sequence[int]) -> tuple[Batch, list[dict[str, Any]]]:
        self._command("reset", list(seeds))
        replies = self._gather(None)
        return self._observations([r[0] for r in replies]), [r[1] for r in replies]

    def send(self, actions: np.ndarray) -> None:
        self._command("step", list(actions))

    def receive(self, meanwhile: Callable[[], None] | None = None) -> Stepped:
        replies = self._gather(meanwhile)
        return Stepped(
            self._observations([r[0] for r in replies]),
            [r[1] for r in replies],
            [r[2] for r in replies],
            [r[3] for r in replies],
        )

    def _command(self, command: str, arguments: list[Any]) -> None:
        assert self._pending == 0, "a command is still waiting for its replies"
        if len(arguments) > self.num:
            raise ValueError(f"{len(arguments)} {command} arguments for {self.num} envs")
        for index, argument in enumerate(arguments):
            try:
                self._conns[index].send((command, argument))
            except OSError:
                raise EnvWorkerError(self._death(index)) from None
        self._pending = len(arguments)

    def _gather(self, meanwhile: Callable[[], None] | None) -> list[Any]:
        """The replies to the last command, in env order, read as they come; `meanwhile`
        runs once fewer workers than this process's cores are still stepping. Until all have
        been read the command stays pending (should `meanwhile` raise, a later `receive`
        reads the rest, and a new command is refused)."""
        replies = self._replies
        while len(replies) < self._pending:
            if meanwhile is not None and self._pending - len(replies) < _cores():
                meanwhile()
                meanwhile = None
            ends: dict[Any, int] = {}
            for index in range(self._pending):
                if index not in replies:
                    ends[self._conns[index]] = ends[self._procs[index].sentinel] = index
            ready = wait(list(ends), self._timeout)
            if not ready:
                index = min(ends.values())
                raise EnvWorkerError(
                    f"env worker {index} ({self.name}, pid {self._procs[index].pid}) did not "
                    f"answer within {self._timeout:.0f} s"
                )
            for index in sorted({ends[end] for end in ready}):
                replies[index] = self._read(index, self._conns[index] in ready)
        if meanwhile is not None:
            meanwhile()
        self._replies, pending, self._pending = {}, self._pending, 0
        return [replies[i] for i in range(pending)]

    def _observations(self, vectors: list[dict[str, np.ndarray]]) -> Batch:
        n = len(vectors)
        obs = {key: view[:n].copy() for key, view in self._images.items()}
        obs.update({key: np.stack([v[key] for v in vectors]) for key in VECTOR_KEYS})
        return obs

    def _read(self, index: int, readable: bool) -> Any:
        """Worker `index`'s reply; raises the error it sent, or why it died (not `readable`)."""
        if readable:  # read what it sent even when it has exited since
            try:
                status, payload = self._conns[index].recv()
            except (EOFError, OSError):
                raise EnvWorkerError(self._death(index)) from None
            if status == "ok":
                return payload
            error, trace = payload
            if error is not None:
                raise error
            raise EnvWorkerError(f"env worker {index} ({self.name}) failed:\n{trace.rstrip()}")
        raise EnvWorkerError(self._death(index))

    def _death(self, index: int) -> str:
        proc = self._procs[index]
        proc.join(timeout=5.0)
        code = proc.exitcode
        how = (
            "is still running but its pipe is closed"
            if code is None
            else f"was killed by {signal.Signals(-code).name}"
            if code < 0
            else f"exited with code {code}"
        )
        return f"env worker {index} ({self.name}, pid {proc.pid}) {how}"

    def close(self) -> None:
        """Stops every worker: asks, waits, then kills what is left. Safe to call twice."""
        for conn, proc in zip(self._conns, self._procs, strict=True):
            if proc.is_alive():
                with contextlib.suppress(OSError):
                    conn.send(("close", None))
        deadline = time.monotonic() + _CLOSE_TIMEOUT
        for proc in self._procs:
            proc.join(timeout=max(deadline - time.monotonic(), 0.0))
        for proc in self._procs:
            if proc.is_alive():
                proc.kill()
                proc.join()
        for conn in self._conns:
            conn.close()
        self._conns, self._procs, self._pending, self._replies = [], [], 0, {}
