"""The Snakemake workflow: the dry-run plan and schema validation of profiles."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).parent / "snakemake"


def _dry_run(*args):
    return subprocess.run(
        [str(SNAKEMAKE), "-n", "--cores", "1", "--directory", str(ROOT), *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
    )


def test_default_profile_plans_one_envcheck_per_env(tmp_path):
    result = _dry_run("--config", f"results={tmp_path}")
    assert result.returncode == 0, result.stderr
    assert re.search(r"^envcheck\s+2$", result.stdout, re.MULTILINE), result.stdout
    assert re.search(r"^total\s+3$", result.stdout, re.MULTILINE), result.stdout


def test_schema_violation_names_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("profile: quick\nenvs: [rs_lift]\nresults: results\nseeds: 3\n")
    result = _dry_run("--configfile", str(bad))
    assert result.returncode != 0
    assert "seeds" in result.stderr + result.stdout
