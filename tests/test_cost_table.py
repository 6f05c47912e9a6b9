"""The paper run's cost table (scripts/cost_table.py): docs/cluster.md holds what the shipped
figures give, a job's cost follows from them as computed by hand, and its jobs are the
paper plan's."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import cost_table  # noqa: E402


@pytest.fixture(scope="module")
def figures() -> cost_table.Figures:
    return cost_table.Figures()


def test_the_page_holds_the_table_the_figures_give():
    result = subprocess.run(
        [sys.executable, "scripts/cost_table.py", "--check"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr


def test_operations_are_read_from_bench_updates_table(tmp_path):
    printed = tmp_path / "counts.txt"
    printed.write_text(
        "device: cpu (1 threads); objects: 2; peak MB: CUDA allocator or process RSS\n"
        "agent    preset protocol  update ms  wm step ms   peak MB    GFLOP     ops\n"
        "focus    paper  text        41234.5     30000.1    4100.2   3840.1   16412\n"
        "dreamer  paper  text         8000.0      6000.0    2000.0    950.0   11205\n"
        "focus    small  text          350.0       200.0     600.0      9.0   14000\n"
    )
    assert cost_table.update_ops(printed) == {"focus": 16412, "dreamer": 11205}


def test_an_explore_job_costs_the_longer_of_its_updates_and_its_simulation(figures):
    """FOCUS exploring rs_lift: 2M frames, an update per 10 after 4,000 seed frames, each
    `ops x launch` seconds, beside 10 workers' simulation; plus the rule's fixed cost."""
    wall, cores, gpus, peak, disk = cost_table.training_job(figures, "explore", "rs_lift", "focus")
    t_update = figures.ops["focus"] * figures.inputs["launch_seconds"]["value"]
    updates = (2_000_000 - 4_000) / 10
    simulation = 2_000_000 / (10 * 77.7)
    assert wall == pytest.approx(max(updates * t_update, simulation) + figures.fixed_s("explore"))
    assert (cores, gpus) == (16, 1)  # 10 env + 4 evaluation workers, the loop, the learner
    memory = figures.memory["focus"]
    assert peak == memory["rss_peak_one_update_mb"] + 14 * 450
    replay = 2_000_000 * figures.bytes_per_frame("rs_lift")
    assert disk == pytest.approx(replay + 7 * memory["checkpoint_bytes"])
    control = cost_table.training_job(figures, "explore", "ms_can", None)
    assert control == (2_000_000 / (10 * 46.9) + figures.fixed_s("explore"), 11, 0, 10 * 524, 0)


def test_the_table_counts_the_paper_plans_jobs(figures):
    """394 planned jobs for both protocols (tests/test_workflow.py) less the two that run in
    Snakemake's own process (scope, all); the env check and the analysis are shared."""
    per_protocol = cost_table.protocol_rows(figures)
    shared = cost_table.shared_rows(figures)
    counts = {row.stage: row.jobs for row in per_protocol + shared}
    assert counts == {
        "explore": 60,
        "explore (control)": 15,
        "adapt": 84,
        "dense": 18,
        "probe_data": 5,
        "probe": 5,
        "recon": 5,
        "envcheck": 5,
        "aggregate, figures, report": 3,
    }
    assert 2 * sum(row.jobs for row in per_protocol) + sum(row.jobs for row in shared) == 394 - 2
