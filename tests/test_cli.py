"""The `focus` command: asset checks, error messages, simulator logs (its env data check
cards: tests/test_maniskill_envs.py and the ci pipeline test)."""

import os
import subprocess
import sys

import pytest

from focus.cli import main


def _focus(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "focus.cli", *args],
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        check=False,
    )


def test_unknown_env_is_a_clean_error(tmp_path):
    result = _focus("check-env", "rs_nope", "--out", str(tmp_path / "card"))
    assert result.returncode == 1
    assert "valid envs: rs_lift, rs_stack, ms_faucet, ms_banana, ms_can" in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "card").exists()


def test_a_mujoco_gl_that_cannot_render_is_a_one_line_error(tmp_path):
    result = _focus("check-env", "rs_lift", "--out", str(tmp_path), env={"MUJOCO_GL": "bogus"})
    assert result.returncode == 1
    assert result.stderr.strip().splitlines()[-1] == (
        "focus: error: MUJOCO_GL='bogus': the robosuite envs render with one of "
        "egl, osmesa, glfw, glx (egl, the default, needs no display)"
    ), result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    assert not any(tmp_path.iterdir())


def test_assets_check_reports_ok_and_missing(tmp_path, capsys):
    assert main(["assets", "check"]) == 0
    assert "ms_banana: ok" in capsys.readouterr().out
    result = _focus("assets", "check", env={"MS_ASSET_DIR": str(tmp_path)})
    assert result.returncode == 1
    assert "ms_faucet: missing" in result.stdout and "focus assets download" in result.stderr


@pytest.mark.slow
def test_simulator_messages_only_with_verbose(tmp_path):
    """An exploration job's log (stdout and stderr) holds its progress lines and, unless asked
    for, none of robosuite's INFO or WARNING messages."""
    job = ["explore", "--env", "rs_lift", "--agent", "random", "--budget", "ci"]
    job += ["--set", "explore.frames=50"]
    quiet = _focus(*job, "--run-dir", str(tmp_path / "quiet"), env={"FOCUS_VERBOSE": ""})
    verbose = _focus("--verbose", *job, "--run-dir", str(tmp_path / "verbose"))
    for result in (quiet, verbose):
        assert result.returncode == 0, result.stderr[-2000:]
        assert "explore rs_lift random seed0 50/50 frames" in result.stderr
    log = quiet.stdout + quiet.stderr
    assert "[robosuite WARNING]" not in log and "[robosuite INFO]" not in log
    log = verbose.stdout + verbose.stderr
    assert "[robosuite WARNING] No private macro file found!" in log
    assert "[robosuite INFO] Loading controller configuration" in log


def test_robosuite_env_does_not_import_maniskill():
    code = (
        "import sys; from focus.envs import make_env; e = make_env('rs_lift', episode_steps=2);"
        "e.reset(seed=0); e.close();"
        "assert 'mani_skill' not in sys.modules and 'sapien' not in sys.modules, 'imported';"
        "import focus.envs.tasks, focus.envs.metrics"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    code = "import sys, focus.envs, focus.cli; assert 'robosuite' not in sys.modules"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
