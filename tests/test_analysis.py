"""Analysis on synthetic run directories with known numbers: aggregation, tables, report."""

import json
import math
import subprocess
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
import yaml
from helpers import pipeline_config

from focus.analysis import published, stages
from focus.analysis.figures import AGENT_COLOURS
from focus.analysis.scope import load_scope

METRICS = ["contact", "pos_disp", "ang_disp"] + [
    f"place_{a}" for a in ("up", "far", "close", "left", "right")
]


def _run(root: Path, stage: str, env: str, agent: str, seed: int, rows: list[dict], task=None):
    parts = [stage, env, *([task] if stage == "adapt" else []), agent, f"seed{seed}"]
    run_dir = root.joinpath(*parts)
    run_dir.mkdir(parents=True)
    pd.DataFrame(rows).to_csv(run_dir / "episodes.csv", index=False)
    evals = [{"frame": r["frame"], "return": r["return"]} for r in rows]
    pd.DataFrame(evals).to_csv(run_dir / "eval.csv", index=False)
    summary = {"stage": stage, "env": env, "agent": agent, "seed": seed, "task": task or "push"}
    summary.update(frames=rows[-1]["frame"], budget="test")
    (run_dir / "summary.json").write_text(json.dumps(summary))


def _episode(frame: int, found: float, contact: float, ret: float = 0.0) -> dict:
    row = {"episode": frame // 250, "frame": frame, "return": ret}
    row.update(dict.fromkeys(METRICS, 0.0))
    row.update(contact=contact, pos_disp=2 * contact, sparse_push=found, sparse_found_push=found)
    return row


def _scope(tmp_path: Path, seeds: list[int]):
    config = pipeline_config("ci.yaml")
    config.update(envs=["rs_lift"], agents=["focus", "dreamer"], seeds=seeds)
    scope_file = tmp_path / "scope.yaml"
    scope_file.write_text(yaml.safe_dump(config))
    return load_scope(scope_file)


def _control_pixels(png: Path) -> int:
    """Pixels of exactly the control's colour (markers and legend; text antialiasing on white
    makes only greys)."""
    rgb = np.round(plt.imread(png)[..., :3] * 255).astype(int)
    colour = [int(AGENT_COLOURS[published.CONTROL][i : i + 2], 16) for i in (1, 3, 5)]
    return int((rgb == colour).all(-1).sum())


@pytest.fixture
def synthetic(tmp_path):
    results = tmp_path / "results"
    # FOCUS on rs_lift: seed 0 finds the push reward in 2 episodes, seed 1 in 4.
    _run(results, "explore", "rs_lift", "focus", 0, [_episode(250, 1, 0.1), _episode(500, 1, 0.3)])
    _run(
        results,
        "explore",
        "rs_lift",
        "focus",
        1,
        [_episode(frame, 1, 0.2) for frame in (250, 500, 750, 1000)],
    )
    _run(results, "explore", "rs_lift", "dreamer", 0, [_episode(250, 0, 0.0)])
    _run(
        results,
        "dense",
        "rs_lift",
        "focus",
        0,
        [_episode(250, 0, 0, 1.0), _episode(500, 0, 0, 3.0)],
    )
    _run(
        results,
        "dense",
        "rs_lift",
        "focus",
        1,
        [_episode(250, 0, 0, 3.0), _episode(500, 0, 0, 5.0)],
    )
    # The offline world models' summary, of another kind, beside the training runs.
    offline = results / "offline" / "colour"
    offline.mkdir(parents=True)
    summary = {"dataset": str(results / "recordings" / "rs_stack"), "source": "colour", "seed": 0}
    (offline / "summary.json").write_text(json.dumps(summary | {"updates": 300}))
    return results, _scope(tmp_path, [0, 1]), tmp_path / "reports"


def test_tables_have_exact_means_spreads_and_paper_cells(synthetic):
    results, scope, out = synthetic
    stages.run_aggregate(results, scope, out)
    runs = pd.read_csv(out / "data" / "runs.csv")
    assert sorted(runs.stage) == ["dense", "dense", "explore", "explore", "explore"]
    t1 = pd.read_csv(out / "tables" / "table1_sparse_found.csv")
    cell = t1[(t1.agent == "focus") & (t1.column == "RedCube Push")].iloc[0]
    assert cell["mean"] == 3.0 and cell["std"] == pytest.approx(math.sqrt(2.0))
    assert cell["seeds"] == 2 and cell["paper"] == 0.67 and cell["status"] == "ok"
    dreamer = t1[(t1.agent == "dreamer") & (t1.column == "RedCube Push")].iloc[0]
    assert dreamer["mean"] == 0.0 and dreamer["seeds"] == 1
    p2e = t1[(t1.agent == "p2e") & (t1.column == "RedCube Push")].iloc[0]
    assert p2e["status"] == "agent not planned"
    faucet = t1[(t1.agent == "focus") & (t1.column == "Faucet Turn")].iloc[0]
    assert "needs its downloaded assets" in faucet["status"]
    t2 = pd.read_csv(out / "tables" / "table2_exploration.csv")
    contact = t2[(t2.env == "rs_lift") & (t2.agent == "focus") & (t2.metric == "contact")].iloc[0]
    assert contact["mean"] == pytest.approx(0.2)  # seed means 0.2 and 0.2
    assert contact["std"] == pytest.approx(0.0) and contact["paper"] == 0.04
    pos = t2[(t2.env == "rs_lift") & (t2.agent == "focus") & (t2.metric == "pos_disp")].iloc[0]
    assert pos["mean"] == pytest.approx(0.4)
    faucet_pos = t2[(t2.env == "ms_faucet") & (t2.metric == "pos_disp")]
    assert faucet_pos.status.eq("not applicable").all()
    markdown = (out / "tables" / "table1_sparse_found.md").read_text()
    assert "| FOCUS | 3.00 ± 1.41 |" in markdown
    assert r"3.00 $\pm$ 1.41" in (out / "tables" / "table1_sparse_found.tex").read_text()
    curves = pd.read_csv(out / "data" / "curves_dense.csv")
    last = curves[(curves.agent == "focus") & (curves.frame == 500)].iloc[0]
    assert last["mean"] == 4.0 and last["se"] == pytest.approx(1.0)  # std sqrt(2) / sqrt(2)


def test_figures_and_report(synthetic):
    results, scope, out = synthetic
    stages.run_aggregate(results, scope, out)
    made = stages.run_figures(results, scope, out)
    assert {p.name for p in made} >= {"dense_tasks.png", "dense_tasks.pdf", "adaptation.pdf"}
    report = stages.run_report(results, scope, out).read_text()
    assert "CI SCALE" in report
    assert "| FOCUS | RedCube Push | 0.67 | 3.00 ± 1.41 (n=2) |" in report
    assert "| APT | RedCube Push | 0 | n/a: agent not planned |" in report
    assert "[dense_tasks](figures/dense_tasks.png)" in report
    assert _control_pixels(out / "figures" / "exploration_over_time.png") == 0  # no control runs


def test_analysis_imports_no_torch_and_no_simulator():
    code = (
        "import sys, focus.analysis.stages, focus.analysis.figures;"
        "bad = {'torch', 'robosuite', 'mani_skill', 'mujoco', 'sapien'} & set(sys.modules);"
        "assert not bad, bad"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_the_random_control_in_tables_figure_and_report(tmp_path):
    """FOCUS is above the control by more than the spread over seeds, Dreamer is not."""
    results = tmp_path / "results"
    contact = {"focus": (0.2, 0.2), "dreamer": (0.1, 0.2), published.CONTROL: (0.05, 0.15)}
    for agent, values in contact.items():
        for seed, value in enumerate(values):
            _run(results, "explore", "rs_lift", agent, seed, [_episode(250, 0, value)])
    out = tmp_path / "reports"
    scope = _scope(tmp_path, [0, 1])
    stages.run_aggregate(results, scope, out)
    t2 = pd.read_csv(out / "tables" / "table2_exploration.csv")
    control = t2[(t2.env == "rs_lift") & (t2.agent == published.CONTROL)].set_index("metric")
    assert control.loc["contact", "mean"] == pytest.approx(0.1)
    assert control.loc["contact", "std"] == pytest.approx(math.sqrt(0.005))
    assert control["paper"].isna().all() and control.loc["contact", "seeds"] == 2
    t1 = pd.read_csv(out / "tables" / "table1_sparse_found.csv")
    found = t1[(t1.agent == published.CONTROL) & (t1.column == "RedCube Push")].iloc[0]
    assert found["mean"] == 0.0 and found["status"] == "ok" and math.isnan(found["paper"])
    assert (
        "| Red cube | Random (our control) | 0.10 ± 0.07 | 0.20 ± 0.14 |"
        in (out / "tables" / "table2_exploration.md").read_text()
    )
    latex = (out / "tables" / "table1_sparse_found.tex").read_text()
    assert r"Random (our control) & 0.00 $\pm$ 0.00 &" in latex
    stages.run_figures(results, scope, out)
    assert _control_pixels(out / "figures" / "exploration_over_time.png") > 50
    report = stages.run_report(results, scope, out).read_text()
    assert "| Red cube | Random (our control) | contact | — | 0.10 ± 0.07 (n=2) |" in report
    assert "| Random (our control) | RedCube Push | — | 0.00 ± 0.00 (n=2) |" in report
    assert (
        "| Red cube | contact | +0.100 > spread 0.071: above | +0.050 ≤ spread 0.141: not above |"
        in report
    )
    assert (
        "| Red cube | pos_disp | +0.200 > spread 0.141: above | +0.100 ≤ spread 0.283: not above |"
        in report
    )
    # One seed each: no spread to compare.
    one = tmp_path / "one_seed"
    for agent, values in contact.items():
        _run(one / "results", "explore", "rs_lift", agent, 0, [_episode(250, 0, values[0])])
    scope = _scope(one, [0])
    stages.run_aggregate(one / "results", scope, one / "reports")
    stages.run_figures(one / "results", scope, one / "reports")
    report = stages.run_report(one / "results", scope, one / "reports").read_text()
    assert (
        "| Red cube | contact | +0.150, one seed: no spread | +0.050, one seed: no spread |"
        in report
    )
