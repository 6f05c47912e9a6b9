"""The ci pipeline through a real SLURM cluster and workflow/profiles/slurm, as a cluster user
runs it (docs/cluster.md): every rule its own SLURM job; a training job requeued and another
cancelled mid-run, each resuming from its checkpoint; the orchestrator itself killed -9 and
run again; then compared, table cell for table cell, with the same config run locally (the
session's `ci_pipeline`, which tests/test_workflow.py goes on in). Runs wherever a SLURM
controller answers (`scripts/local_slurm.sh start`, which .ci/run does); skipped otherwise,
each test with the one-line reason."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from helpers import pipeline_config

from benchmarks import slurm_jobs
from focus.files.rundir import RunDirectory

ROOT = Path(__file__).resolve().parents[1]
EXPLORE = "text/explore/rs_lift/{agent}/seed0"
TRAINING = [
    f"text/{stage}/rs_lift/{agent}/seed0"
    for stage in ("explore", "dense")
    for agent in ("focus", "dreamer")
]
CSVS = ("episodes.csv", "eval.csv", "train.csv")


def _no_cluster() -> str | None:
    """Why no SLURM cluster can take jobs here, or None."""
    if shutil.which("sbatch") is None:
        return "no sbatch on this machine: scripts/local_slurm.sh start makes a local cluster"
    try:  # at collection, where pytest-timeout does not reach: a controller may not answer
        # `scontrol ping` says at once that a configured controller is down, where sinfo
        # retries for 9 s (measured, Slurm 22.05) on each xdist worker before it fails.
        ping = subprocess.run(["scontrol", "ping"], capture_output=True, text=True, timeout=30)
        if ping.returncode != 0:
            said = (ping.stdout or ping.stderr).strip().splitlines()[:1] or ["no answer"]
            return f"no SLURM controller is up ({said[0]}): scripts/local_slurm.sh start"
        answer = subprocess.run(
            ["sinfo", "-h", "-o", "%a %T"], capture_output=True, text=True, timeout=30
        )
    except (OSError, subprocess.TimeoutExpired) as err:
        return f"no SLURM controller answers ({err}): scripts/local_slurm.sh start"
    if answer.returncode != 0 or not re.search(r"^up (idle|mixed|allocated)", answer.stdout, re.M):
        said = (answer.stderr or answer.stdout).strip().splitlines()[-1:] or ["no node up"]
        return f"no SLURM controller takes jobs ({said[0]}): scripts/local_slurm.sh start"
    return None


# Decided at collection, not in a fixture: a skip raised while fixtures are set up comes after
# the session-scoped ones, and `ci_pipeline` would run (or be waited for) for nothing.
NO_CLUSTER = _no_cluster()
pytestmark = [pytest.mark.slow, pytest.mark.skipif(NO_CLUSTER is not None, reason=str(NO_CLUSTER))]


def _env(orchestrator: Path) -> dict[str, str]:
    # The orchestrator's snakemake first; the jobs' `focus` from the project's environment.
    path = f"{orchestrator}:{Path(sys.executable).parent}:{os.environ['PATH']}"
    return {**os.environ, "PATH": path}


def _command(orchestrator: Path, where: Path, *extra: str) -> list[str]:
    return [
        str(orchestrator / "snakemake"),
        *slurm_jobs.PROFILES,
        "--configfile",
        "config/ci.yaml",
        "--config",
        f"results={where / 'results'}",
        f"reports={where / 'reports'}",
        *extra,
    ]


def _descendants(pid: int) -> set[int]:
    """The processes below `pid` now (the sbatch, sacct or squeue calls of an orchestrator)."""
    parent_of: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:  # "pid (comm) state ppid ...": comm may hold spaces and parentheses
            parent_of[int(stat.parent.name)] = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parent_of.items() if parent in frontier}
        found |= frontier
    return found


def _kill_between_calls(process: subprocess.Popen) -> None:
    """SIGKILL to the orchestrator, then waits for the calls it had under way (an sbatch may
    be submitting a job it has not logged yet). Stopped first, it starts no call after the
    list is taken."""
    process.send_signal(signal.SIGSTOP)
    calls = _descendants(process.pid)
    process.send_signal(signal.SIGKILL)
    process.wait()
    deadline = time.monotonic() + 120
    while any(Path(f"/proc/{pid}").exists() for pid in calls) and time.monotonic() < deadline:
        time.sleep(0.1)


@pytest.fixture(scope="module")
def slurm_run(orchestrator, tmp_path_factory) -> dict:
    """The ci pipeline submitted through the SLURM profile. Mid-run, explore FOCUS is requeued
    (`scontrol requeue`) and explore Dreamer cancelled (`scancel`: the profile's retry
    resubmits it); then, while jobs run, Snakemake is killed -9. Its jobs finish on their own;
    `--unlock` and the same command finish the pipeline."""
    where = tmp_path_factory.mktemp("slurm")
    env = _env(orchestrator)
    first = where / "first.log"
    started = time.monotonic()
    with first.open("w") as log:
        process = subprocess.Popen(
            _command(orchestrator, where), stdout=log, stderr=subprocess.STDOUT, cwd=ROOT, env=env
        )
    actions = {
        EXPLORE.format(agent="focus"): ["scontrol", "requeue"],
        EXPLORE.format(agent="dreamer"): ["scancel"],
    }
    interrupted = slurm_jobs.interrupt_mid_run(where / "results", actions, timeout=600)
    assert len(interrupted) == len(actions), f"interrupted only {interrupted} of {list(actions)}"
    while not re.search(
        r"^Job \d+ has been submitted .*rule_(dense|adapt)/", first.read_text(), re.M
    ):
        assert process.poll() is None, first.read_text()[-3000:]
        time.sleep(0.2)
    _kill_between_calls(process)
    run_id = re.search(r"^SLURM run ID: (\S+)$", first.read_text(), re.M).group(1)
    deadline = time.monotonic() + 600
    while slurm_jobs.queued(run_id) and time.monotonic() < deadline:
        time.sleep(1)
    assert not slurm_jobs.queued(run_id), "the killed orchestrator's jobs never ended"
    command = _command(orchestrator, where)
    unlock = subprocess.run([*command, "--unlock"], cwd=ROOT, env=env, capture_output=True)
    assert unlock.returncode == 0, unlock.stderr[-2000:]
    second = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    (where / "second.log").write_text(second.stdout + second.stderr)  # kept for a post-mortem
    assert second.returncode == 0, second.stdout[-3000:] + second.stderr[-3000:]
    print(f"ci pipeline through SLURM, with the interruptions: {time.monotonic() - started:.0f} s")
    return {
        "where": where,
        "interrupted": interrupted,
        "logs": [first.read_text(), second.stdout + second.stderr],
    }


def _reason(log: str, output: Path) -> str:
    """Why a Snakemake log ran the job writing `output` ("" when it did not run it)."""
    found = re.search(
        rf"output: [^\n]*{re.escape(str(output))}[^\n]*\n(?:    .*\n)*?    reason: (.*)", log
    )
    return found.group(1) if found else ""


@pytest.mark.timeout(3000)  # the pipeline twice on a slow 2-core host, beside the suite
def test_every_rule_is_a_slurm_job_that_completed(slurm_run):
    submitted: dict[str, list[str]] = {}
    for log in slurm_run["logs"]:
        for rule, jobs in slurm_jobs.submitted(log).items():
            submitted.setdefault(rule, []).extend(jobs)
    # Every rule of the DAG but the local one (scope), each as SLURM jobs of its own
    assert {
        "envcheck",
        "explore",
        "adapt",
        "dense",
        "probe_data",
        "probe",
        "recon",
        "aggregate",
        "figures",
        "report",
    } <= set(submitted), sorted(submitted)
    assert "scope" not in submitted
    states = slurm_jobs.states([job for jobs in submitted.values() for job in jobs])
    requeued = slurm_run["interrupted"][EXPLORE.format(agent="focus")]
    cancelled = slurm_run["interrupted"][EXPLORE.format(agent="dreamer")]
    assert states[requeued] == "COMPLETED"  # the same job, run again after its requeue
    assert states[cancelled].startswith("CANCELLED")
    # The jobs of the final run all completed; the killed run's went on to completion alone
    final = slurm_jobs.submitted(slurm_run["logs"][1])
    assert all(states[job] == "COMPLETED" for jobs in final.values() for job in jobs), states
    assert (slurm_run["where"] / "reports" / "REPORT.md").stat().st_size > 0


@pytest.mark.timeout(3000)  # the pipeline twice on a slow 2-core host, beside the suite
def test_requeued_and_cancelled_runs_resume_and_nothing_trains_twice(slurm_run, ci_pipeline):
    results = slurm_run["where"] / "results"
    for run in TRAINING:
        sessions = json.loads((results / run / "sessions.json").read_text())["sessions"]
        began = [s["began_at_frame"] for s in sessions]
        rerun = _reason(slurm_run["logs"][1], results / run / "summary.json")  # why, if so
        if run in slurm_run["interrupted"]:
            assert len(began) == 2 and began[0] == 0 < began[1], (run, began, rerun)  # resumed
        else:
            assert began == [0], (run, began, rerun)  # trained once, orchestrator killed or not
        for name in CSVS:  # the interrupted runs' logs equal an uninterrupted run's
            assert (results / run / name).read_text() == (
                ci_pipeline / "results" / run / name
            ).read_text(), (run, name)


@pytest.mark.timeout(3000)  # the pipeline twice on a slow 2-core host, beside the suite
def test_the_slurm_run_reports_the_same_cells_as_a_local_run(slurm_run, ci_pipeline):
    for table in ("table1_sparse_found", "table2_exploration"):
        cluster = pd.read_csv(slurm_run["where"] / "reports" / "text" / "data" / f"{table}.csv")
        local = pd.read_csv(ci_pipeline / "reports" / "text" / "data" / f"{table}.csv")
        pd.testing.assert_frame_equal(cluster, local)


def test_a_request_beyond_the_node_and_a_failing_job_say_so_in_snakemake_log(
    orchestrator, tmp_path
):
    """sbatch refuses a job larger than the partition (EnforcePartLimits) and Snakemake's log
    gives sbatch's reason; a job that fails (its run directory held by another process) is
    named in Snakemake's log with its state, and its rule's log ends in the stage's one-line
    error."""

    def failing(where: Path, target: Path, *extra: str) -> str:
        """Snakemake's log of a run for `target` that must fail."""
        command = [*_command(orchestrator, where, *extra, "--retries", "0"), str(target)]
        result = subprocess.run(
            command, cwd=ROOT, env=_env(orchestrator), capture_output=True, text=True
        )
        assert result.returncode != 0, result.stdout[-2000:]
        return result.stdout + result.stderr

    card = tmp_path / "big" / "results" / "envcheck" / "rs_lift" / "card.json"
    log = failing(tmp_path / "big", card, "--set-resources", "envcheck:mem_mb=100000000")
    assert "sbatch: error: Memory specification can not be satisfied" in log, log[-3000:]
    run_dir = tmp_path / "held" / "results" / "text" / "explore" / "rs_lift" / "random" / "seed0"
    run_dir.mkdir(parents=True)
    with RunDirectory(run_dir):
        log = failing(tmp_path / "held", run_dir / "summary.json")
    assert "Error in rule explore" in log and "SLURM status is: 'FAILED'" in log, log[-3000:]
    rule_log = (
        tmp_path / "held" / "results" / "logs" / "text" / "explore" / "rs_lift_random_seed0.log"
    )
    last = rule_log.read_text().strip().splitlines()[-1]
    assert last.startswith(f"focus: error: {run_dir} is in use by process {os.getpid()} "), last


PAPER_NODE = pipeline_config("paper.yaml")["node"]
# The rehearsal cut down (benchmarks/rehearsal.py runs it whole): one env, one seed, under
# `text`, FOCUS and the control, every training stage, at the paper's job shape.
CUT_DOWN = """\
envs: [rs_lift]
protocols: [text]
agents: [focus]
adapt: {envs: [rs_lift]}
dense: {envs: [rs_lift], agents: [focus]}
probe: {envs: []}
recon: {envs: []}
"""


@pytest.mark.timeout(1800)
@pytest.mark.skipif(
    NO_CLUSTER is not None or any(v < PAPER_NODE[k] for k, v in slurm_jobs.node_shape().items()),
    reason="the local node is not of the paper's class: scripts/local_slurm.sh start --node "
    "config/paper.yaml (as .ci/run does)",
)
def test_the_rehearsal_cut_down_runs_every_job_at_the_paper_shape(orchestrator, tmp_path):
    """Each training job asks SLURM for the paper node's 16 cores (10 env and 4 evaluation
    workers, the loop and the learner; the control 11) and its GPU, is accepted, starts and
    ends COMPLETED, and the report is written."""
    overlay = tmp_path / "cut_down.yaml"
    overlay.write_text(CUT_DOWN)
    command = [
        str(orchestrator / "snakemake"),
        *slurm_jobs.PROFILES,
        "--configfile",
        "config/paper.yaml",
        "config/rehearsal.yaml",
        str(overlay),
        "--config",
        f"results={tmp_path / 'results'}",
        f"reports={tmp_path / 'reports'}",
    ]
    result = subprocess.run(
        command, cwd=ROOT, env=_env(orchestrator), capture_output=True, text=True
    )
    log = result.stdout + result.stderr
    assert result.returncode == 0, log[-3000:]
    jobs = slurm_jobs.submitted(log)
    assert {rule: len(ids) for rule, ids in jobs.items()} == {
        "envcheck": 1,
        "explore": 2,
        "adapt": 1,
        "dense": 1,
        "aggregate": 1,
        "figures": 1,
        "report": 1,
    }
    rows = slurm_jobs.accounting(job for ids in jobs.values() for job in ids)
    assert {row["state"] for row in rows.values()} == {"COMPLETED"}, rows
    shapes = sorted(
        (int(rows[j]["alloccpus"]), "gres/gpu=1" in rows[j]["alloctres"])
        for j in jobs["explore"] + jobs["adapt"] + jobs["dense"]
    )
    assert shapes == [(11, False), (16, True), (16, True), (16, True)]
    assert (tmp_path / "reports" / "REPORT.md").stat().st_size > 0
