"""Test session setup: generated ManiSkill assets in a temporary MS_ASSET_DIR, and a model
cache of the session's own (FOCUS_MODEL_CACHE), shared by its xdist workers and the jobs
they start, so that the suite compiles each MuJoCo model once and leaves nothing behind.

ManiSkill reads MS_ASSET_DIR once, when it is first imported, so the directory is made and
exported here, before any test can import it.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import ms_assets
from helpers import ROOT, snakemake

_ASSET_ROOT = Path(tempfile.mkdtemp(prefix="focus-ms-assets-"))
# focus.envs.model_cache.CACHE_ENV, not imported here: it imports MuJoCo, which reads
# MUJOCO_GL once, when imported, and pytest_configure sets that first.
_MODEL_CACHE = "FOCUS_MODEL_CACHE"


def pytest_configure(config: pytest.Config) -> None:
    workers = os.environ.get("PYTEST_XDIST_WORKER_COUNT")
    if workers:  # a pytest-xdist worker (make test): the workers share the cores, one each
        threads = str(max(1, len(os.sched_getaffinity(0)) // int(workers)))
        os.environ.setdefault("OMP_NUM_THREADS", threads)  # read when torch is first imported
        os.environ.setdefault("MKL_NUM_THREADS", threads)
    else:  # the session itself (its xdist workers, started later, inherit the variable)
        os.environ[_MODEL_CACHE] = tempfile.mkdtemp(prefix="focus-model-cache-")
    ms_assets.write_all(_ASSET_ROOT / "data")
    os.environ["MS_ASSET_DIR"] = str(_ASSET_ROOT)
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


def pytest_unconfigure(config: pytest.Config) -> None:
    shutil.rmtree(_ASSET_ROOT, ignore_errors=True)
    if not os.environ.get("PYTEST_XDIST_WORKER_COUNT"):
        shutil.rmtree(os.environ[_MODEL_CACHE], ignore_errors=True)


# `make test` runs the suite on pytest-xdist workers, each module whole on one worker, handed
# out in collection order: the longest modules first, so that none of them starts last and
# runs on while the other workers idle, and the short ones fill the end. Measured, seconds of
# one worker on 2 cores (2026-12-23, AMD EPYC): the SLURM module, where a cluster runs, about
# 420 (its pipeline through the cluster, then compared with the pipeline test's); then 248,
# 230, 158, 84, 81, 70, 69, 67, 58, 33, 25, 15, 12 in this order; every other module < 6.
LONGEST_FIRST = (
    "test_slurm.py",
    "test_workflow.py",
    "test_runtime.py",
    "test_agents.py",
    "test_reruns.py",
    "test_maniskill_envs.py",
    "test_protocols.py",
    "test_robosuite_envs.py",
    "test_analysis.py",
    "test_probe.py",
    "test_offline.py",
    "test_cli.py",
    "test_container.py",
    "test_pool.py",
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: order kept within


@pytest.fixture(scope="session")
def ms_asset_root() -> Path:
    return _ASSET_ROOT


def _once_per_session(tmp_path_factory, name: str, make: Callable[[Path], str | None]) -> Path:
    """`make(folder)` once per test session, in a folder the xdist workers share: the first
    to ask runs it under a file lock, the others wait and find it done. `make` returns None,
    or why the tests needing it skip (said once, remembered for the other workers)."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the session's folder, above each worker's own
    where, done = root / name, root / f"{name}.done"
    with (root / f"{name}.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            shutil.rmtree(where, ignore_errors=True)  # a failed attempt's
            where.mkdir()
            done.write_text(make(where) or "")
    reason = done.read_text()
    if reason:
        print(reason)
        pytest.skip(reason)
    return where


@pytest.fixture(scope="session")
def ci_pipeline(tmp_path_factory) -> Path:
    """config/ci.yaml's whole DAG run locally (`snakemake --cores 2`) once per test session.
    tests/test_workflow.py goes on in it (only code-protocol runs and dry runs; the text
    protocol's files stay as they are), tests/test_slurm.py compares the cluster's run of the
    same config with it."""

    def run(where: Path) -> None:
        snakemake(
            "--configfile",
            "config/ci.yaml",
            "--config",
            f"results={where / 'results'}",
            f"reports={where / 'reports'}",
        )

    return _once_per_session(tmp_path_factory, "ci_pipeline", run)


@pytest.fixture(scope="session")
def stack_recording(tmp_path_factory) -> Path:
    """rs_stack recorded once per test session as robot data (robomimic HDF5, no masks; the
    `ci` budget's sizes), for the tests of the offline path. Each xdist worker gets a copy
    of its own, since the tests write masks into it."""
    from focus.offline.record import record_robot_dataset
    from focus.runner.config import load_run_config

    def record(where: Path) -> None:
        record_robot_dataset("rs_stack", load_run_config("ci").offline.record, where, 0, {})

    recorded = _once_per_session(tmp_path_factory, "stack_recording", record)
    out = tmp_path_factory.mktemp("recording") / "rs_stack"
    shutil.copytree(recorded, out)
    return out


@pytest.fixture(scope="session")
def orchestrator(tmp_path_factory) -> Path:
    """The checkout's orchestrator environment, `.venv-orchestrator` (Snakemake + the SLURM
    executor plugin, requirements/orchestrator.txt), for tests/test_container.py and
    tests/test_slurm.py. `make setup` builds it; `scripts/install.sh orchestrator`, run here
    once per session, builds it afresh only where it is missing or that file has changed."""

    def install(where: Path) -> str | None:
        result = subprocess.run(
            [str(ROOT / "scripts" / "install.sh"), "orchestrator"],
            capture_output=True,
            text=True,
            check=False,
        )
        if result.returncode != 0:
            return f"cannot install the orchestrator environment: {result.stderr[-500:]}"
        return None

    _once_per_session(tmp_path_factory, "orchestrator", install)
    return ROOT / ".venv-orchestrator" / "bin"
