"""The training runtime on the real rs_lift env: run directories, adaptation, resume."""

import csv
import json
import shutil
import signal
from pathlib import Path

import pytest
import torch
from helpers import focus_process

from focus.agents.config import AGENT_NAMES, CONTROL
from focus.errors import ConfigError, FocusError
from focus.runner import checkpoint
from focus.runner.loop import RunSpec, run_stage

pytestmark = pytest.mark.slow
AGENTS = list(AGENT_NAMES)
RUN_FILES = ["config.yaml", "episodes.csv", "eval.csv", "train.csv", "summary.json"]


def _episodes(run_dir: Path) -> list[dict]:
    with (run_dir / "episodes.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _check_run_dir(run_dir: Path, frames: int) -> dict:
    for name in RUN_FILES:
        assert (run_dir / name).stat().st_size > 0, name
    assert list((run_dir / "tb").iterdir()), "TensorBoard events"
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["frames"] == frames
    rows = _episodes(run_dir)
    assert [int(r["episode"]) for r in rows] == list(range(1, len(rows) + 1))
    assert int(rows[-1]["frame"]) == frames
    for key in ("contact", "pos_disp", "ang_disp", "place_up", "place_right", "sparse_found_push"):
        assert key in rows[0]
    return summary


@pytest.fixture(scope="module")
def explored(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    dirs = {}
    for agent in AGENTS:
        run_dir = root / f"explore_{agent}"
        run_stage(RunSpec("explore", "rs_lift", agent, 0, run_dir, "ci"))
        dirs[agent] = run_dir
    return dirs


@pytest.mark.parametrize("agent", AGENTS)
def test_explore_writes_a_complete_run_directory(explored, agent):
    summary = _check_run_dir(explored[agent], 300)
    assert summary["updates"] > 0 and summary["evaluations"] == 2  # at 200 frames and at the end
    train = (explored[agent] / "train.csv").read_text()
    assert "model_loss" in train and ("expl_actor_loss" in train) == (agent != "dreamer")
    assert (explored[agent] / "checkpoints" / "frames_000000200.pt").exists()


@pytest.mark.parametrize("agent", AGENTS)
def test_adapt_continues_every_agent(explored, agent, tmp_path):
    run_dir = tmp_path / "adapt"
    summary = run_stage(
        RunSpec("adapt", "rs_lift", agent, 0, run_dir, "ci", source=explored[agent])
    )
    _check_run_dir(run_dir, 100)
    assert summary["updates"] > 0
    # The exploration replay came along: its episodes plus the new ones.
    explored_episodes = len(list((explored[agent] / "replay").glob("ep_*")))
    assert len(list((run_dir / "replay").glob("ep_*"))) == explored_episodes + summary["episodes"]
    # A finished run is left as it is.
    assert (
        run_stage(RunSpec("adapt", "rs_lift", agent, 0, run_dir, "ci", source=explored[agent]))
        == summary
    )


@pytest.mark.parametrize("agent", ["focus", "dreamer"])
def test_dense_runs(agent, tmp_path):
    run_dir = tmp_path / "dense"
    run_stage(RunSpec("dense", "rs_lift", agent, 0, run_dir, "ci"))
    _check_run_dir(run_dir, 200)
    rewards = [float(r["return"]) for r in _episodes(run_dir)]
    assert any(r > 0 for r in rewards), "the shaped reward of Lift is positive near the cube"


def test_random_control_explores_resumes_and_never_learns(tmp_path):
    run_dir = tmp_path / "random"
    summary = run_stage(RunSpec("explore", "rs_lift", CONTROL, 0, run_dir, "ci"))
    assert (summary["agent"], summary["frames"], summary["episodes"]) == (CONTROL, 300, 6)
    assert summary["updates"] == 0 and summary["evaluations"] == 2
    for name in ("config.yaml", "episodes.csv", "eval.csv"):
        assert (run_dir / name).stat().st_size > 0, name
    assert not (run_dir / "train.csv").exists() and not (run_dir / "replay").exists()
    # Resumed from its 200-frame checkpoint, it redoes the last two episodes (the same actions;
    # a fresh simulator differs from a continued one only in rounding).
    resumed = tmp_path / "resumed"
    shutil.copytree(run_dir, resumed)
    (resumed / "summary.json").unlink()
    (resumed / "checkpoints" / checkpoint.PREVIOUS).unlink()
    shutil.copyfile(
        resumed / "checkpoints" / "frames_000000200.pt", resumed / "checkpoints" / checkpoint.LAST
    )
    assert run_stage(RunSpec("explore", "rs_lift", CONTROL, 0, resumed, "ci"))["episodes"] == 6
    for name in ("episodes.csv", "eval.csv"):
        with (resumed / name).open(newline="") as a, (run_dir / name).open(newline="") as b:
            again, first = list(csv.DictReader(a)), list(csv.DictReader(b))
        assert len(again) == len(first) and again[0].keys() == first[0].keys()
        for row, expected in zip(again, first, strict=True):
            assert {k: float(v) for k, v in row.items()} == pytest.approx(
                {k: float(v) for k, v in expected.items()}, rel=1e-9, abs=1e-12
            )
    with pytest.raises(ConfigError, match="only in the explore stage"):
        run_stage(RunSpec("adapt", "rs_lift", CONTROL, 0, tmp_path / "a", "ci", source=run_dir))


def test_kill_inside_a_replay_write_then_resume_loses_and_duplicates_nothing(tmp_path):
    """Dreamer (12 episodes, a checkpoint after each) killed while the 4th episode's replay
    files are renamed into place; the rerun resumes from the 3rd episode's checkpoint."""
    run_dir = tmp_path / "killed"
    arguments = ["explore", "--env", "rs_lift", "--agent", "dreamer", "--profile", "ci"]
    arguments += ["--run-dir", str(run_dir), "--set", "explore.frames=600"]
    arguments += ["--set", "checkpoint_every=50"]
    killed = focus_process(arguments, kill_at=("ep_", 4))
    assert killed.returncode == -signal.SIGKILL
    assert len(_episodes(run_dir)) == 3 and len(list((run_dir / "replay").glob("*.tmp"))) == 1
    result = focus_process(arguments)
    assert result.returncode == 0, result.stderr[-3000:]
    _check_run_dir(run_dir, 600)
    assert len(_episodes(run_dir)) == 12
    episodes = sorted(p.name for p in (run_dir / "replay").iterdir())
    assert episodes == [f"ep_{i:08d}" for i in range(12)]


def test_adapt_refuses_a_source_of_another_agent_env_or_config(explored, tmp_path):
    run_dir = tmp_path / "adapt"
    cases = [
        (("focus", "rs_lift", {}), "is the explore run of dreamer on rs_lift; adapting focus"),
        (("dreamer", "rs_stack", {}), "needs an explore run of dreamer on rs_stack"),
        (("dreamer", "rs_lift", {"batch_size": 4}), "with another dreamer configuration"),
    ]
    for (agent, env, overrides), message in cases:
        spec = RunSpec("adapt", env, agent, 0, run_dir, "ci", source=explored["dreamer"])
        spec.agent_overrides = overrides
        with pytest.raises(FocusError, match=message):
            run_stage(spec)
    assert not run_dir.exists()


def test_truncated_last_checkpoint_falls_back_to_previous(tmp_path):
    checkpoint.save(tmp_path, {"step": torch.tensor(1)})
    checkpoint.save(tmp_path, {"step": torch.tensor(2)})
    assert int(checkpoint.load_latest(tmp_path)["step"]) == 2
    last = tmp_path / checkpoint.LAST
    last.write_bytes(last.read_bytes()[:20])
    assert int(checkpoint.load_latest(tmp_path)["step"]) == 1


def test_recon_scores_the_probes_interaction_episodes(explored, tmp_path):
    from focus.probe.dataset import record_dataset
    from focus.runner.config import load_run_config
    from focus.runner.recon import write_recon

    data = tmp_path / "data"
    record_dataset("rs_lift", load_run_config("ci").probe, data, 0, {})
    records = write_recon(
        "rs_lift", explored["focus"], explored["dreamer"], data, tmp_path / "out", columns=4
    )
    assert (tmp_path / "out" / "recon.png").stat().st_size > 10_000
    with (tmp_path / "out" / "recon_error.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(records)
    cells = {(r["model"], r["split"], r["metric"]) for r in rows}
    models = ("focus", "focus_slot", "dreamer", "mean_image")
    assert cells == {
        (m, s, c) for m in models for s in ("all", "moved") for c in ("rgb_mse", "depth_mse")
    }
    assert {r["object"] for r in rows} == {"cube"}
    assert all(0 <= float(r["value"]) < 1 for r in rows if r["value"] != "nan")
    with pytest.raises(FocusError, match="is a dreamer run on rs_lift, not focus"):
        write_recon("rs_lift", explored["dreamer"], explored["dreamer"], data, tmp_path, 4)
