"""The env pool on the real rs_lift env: what its workers return, and how they fail."""

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import processes_gone

from focus.envs import make_env
from focus.envs.pool import SPIN_SECONDS, EnvPool, LocalEnvs
from focus.errors import EnvWorkerError

pytestmark = pytest.mark.slow


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


SHORT = {"episode_steps": 4}


def _assert_same(a, b):
    """Two `Stepped` results (or reset pairs) hold identical arrays and values."""
    obs_a, obs_b = a[0], b[0]
    assert obs_a.keys() == obs_b.keys()
    for key in obs_a:
        assert obs_a[key].dtype == obs_b[key].dtype
        np.testing.assert_array_equal(obs_a[key], obs_b[key], err_msg=key)
    for part_a, part_b in zip(a[1:-1], b[1:-1], strict=True):
        assert part_a == part_b
    for info_a, info_b in zip(a[-1], b[-1], strict=True):
        assert info_a.keys() == info_b.keys()
        for key in info_a:
            np.testing.assert_array_equal(np.asarray(info_a[key]), np.asarray(info_b[key]), key)


def test_pool_steps_exactly_like_envs_in_this_process_and_reports_a_killed_worker(monkeypatch):
    rng = np.random.default_rng(0)
    calls = []
    local = LocalEnvs([make_env("rs_lift", **SHORT) for _ in range(2)])
    pool = EnvPool("rs_lift", 2, SHORT)
    pids = pool.pids
    try:
        assert pool.observation_space == local.observation_space
        assert (pool.tasks, pool.movable) == (local.tasks, local.movable)
        for seeds in ([11, 12], [13, 14]):  # two episodes: the second after a reset
            _assert_same(pool.reset(seeds), local.reset(seeds))
            for t in range(4):
                actions = rng.uniform(-1, 1, (2, 4)).astype(np.float32)
                pool.send(actions)
                local.send(actions)
                # The caller's work runs once a core is free: with 1 core once both workers
                # have answered, with 2 after the first, with 3 before either; always once.
                cores = 1 + t % 3
                monkeypatch.setattr("focus.envs.pool._cores", lambda cores=cores: cores)
                got = pool.receive(lambda t=t: calls.append(("pool", t, len(pool._replies))))
                expected = local.receive(lambda t=t: calls.append(("local", t, 0)))
                _assert_same(got, expected)
                assert got.ends == [t == 3] * 2
                (_, _, answered), last = calls[-2], calls[-1]
                assert calls[-2][:2] == ("pool", t) and last == ("local", t, 0)
                assert answered in {1: {2}, 2: {1, 2}, 3: {0}}[cores]
        assert len(calls) == 16
        # Work that fails once a worker has answered leaves the replies to a later receive.
        monkeypatch.setattr("focus.envs.pool._cores", lambda: 2)
        pool.reset([1, 2])
        local.reset([1, 2])
        actions = rng.uniform(-1, 1, (2, 4)).astype(np.float32)
        pool.send(actions)
        local.send(actions)
        with pytest.raises(ZeroDivisionError):
            pool.receive(lambda: 1 / 0)
        with pytest.raises(AssertionError, match="still waiting"):
            pool.reset([1, 2])
        _assert_same(pool.receive(), local.receive())
        # A batch smaller than the pool addresses its first envs.
        obs, infos = pool.reset([5])
        assert obs["rgb"].shape == (1, 64, 64, 3) and len(infos) == 1
        os.kill(pids[1], signal.SIGKILL)
        with pytest.raises(EnvWorkerError, match=r"env worker 1 .* was killed by SIGKILL"):
            pool.reset([1, 2])
    finally:
        pool.close()
        local.close()
    assert processes_gone(pids)


def test_worker_errors_come_back_with_their_traceback():
    pool = EnvPool("rs_lift", 1, SHORT)
    pids = pool.pids
    try:
        pool.reset([0])
        pool.send(np.array([["not a number"] * 4]))
        with pytest.raises(EnvWorkerError, match=r"(?s)env worker 0 .*Traceback.*ValueError"):
            pool.receive()
    finally:
        pool.close()
    assert processes_gone(pids)


def test_a_worker_holds_its_env_and_no_more():
    """An rs_lift worker loads no torch and, after stepping, holds under the issue's 0.5 GB of
    anonymous memory (its own, however many processes share its libraries): 410 MB here,
    630 MB before it freed robosuite's unused robot model and MuJoCo's compiler state. Idle,
    it stops waiting awake after its spin: an idle pool leaves the cores to others."""
    pool = EnvPool("rs_lift", 1, SHORT)
    (pid,) = pool.pids
    try:
        pool.reset([0])
        for _ in range(4):
            pool.send(np.zeros((1, 4), np.float32))
            pool.receive()
        before = _cpu_seconds(pid)
        time.sleep(0.5)
        assert _cpu_seconds(pid) - before < SPIN_SECONDS + 0.05  # two 10 ms clock ticks, slack
        assert "libtorch" not in Path(f"/proc/{pid}/maps").read_text()
        rollup = dict(
            line.split()[:2]
            for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines()[1:]
        )
        assert int(rollup["Anonymous:"]) / 1024 < 500
    finally:
        pool.close()
