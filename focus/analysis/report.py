"""REPORT.md: the paper's numbers beside ours, the scale of our run, every gap explained, and
each agent against the random control."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from focus.analysis import published
from focus.analysis.scope import Scope


def _ours(row: pd.Series) -> str:
    if row["status"] == "ok":
        return f"{row['mean']:.2f} ± {row['std']:.2f} (n={int(row['seeds'])})"
    if row["status"] == "not applicable":
        return "-"
    return f"n/a: {row['status']}"


def _paper(value: float, agent: str) -> str:
    if agent == published.CONTROL:
        return "—"  # ours alone: the paper has no such row
    return "-" if math.isnan(value) else f"{value:g}"


def _versus_control(agent: pd.Series, control: pd.Series) -> str:
    """The agent's mean minus the control's, and whether it exceeds the spread over seeds."""
    if agent["status"] == "not applicable":
        return "-"
    if agent["status"] != "ok" or control["status"] != "ok":
        return "n/a: " + (agent["status"] if agent["status"] != "ok" else "no control run")
    difference = agent["mean"] - control["mean"]
    if min(agent["seeds"], control["seeds"]) < 2:
        return f"{difference:+.3f}, one seed: no spread"
    spread = agent["std"] + control["std"]
    if difference > spread:
        return f"{difference:+.3f} > spread {spread:.3f}: above"
    return f"{difference:+.3f} ≤ spread {spread:.3f}: not above"


def _against_control(scope: Scope, table2: pd.DataFrame) -> list[str]:
    lines = ["", "## Against the random control", ""]
    if published.CONTROL not in scope.controls:
        return [*lines, "No random control in this pipeline config."]
    agents = [a for a in published.AGENTS if a in scope.agents]
    lines += [
        "Per env and metric (Table 2): each agent's mean minus the random control's, on the "
        "same env, seeds and budget, and whether the agent is **above** the control by more "
        "than the spread over seeds (the two standard deviations added). With one seed there "
        "is no spread to compare, and the cell says so.",
        "",
        "| env | metric | " + " | ".join(published.AGENT_LABELS[a] for a in agents) + " |",
        "|---|---|" + "---|" * len(agents),
    ]
    cells = table2.set_index(["env", "agent", "metric"])
    for env in scope.envs:
        for metric in published.TABLE2_METRICS:
            control = cells.loc[(env, published.CONTROL, metric)]
            verdicts = [_versus_control(cells.loc[(env, a, metric)], control) for a in agents]
            lines.append(f"| {published.TABLE2_ENVS[env]} | {metric} | {' | '.join(verdicts)} |")
    return lines


def _frames(runs: pd.DataFrame, stage: str) -> str:
    frames = sorted(set(runs[runs.stage == stage].frames)) if not runs.empty else []
    return ", ".join(map(str, frames)) or "none"


def render(
    scope: Scope,
    runs: pd.DataFrame,
    table1: pd.DataFrame,
    table2: pd.DataFrame,
    recon: pd.DataFrame,
    probe_lines: list[str],
    figures: list[Path],
    out_dir: Path,
) -> str:
    lines = [
        "# FOCUS reproduction report",
        "",
        f"**Scale: budget `{scope.budget}`.** {scope.scale}",
        "",
        f"- envs: {', '.join(scope.envs)}; agents: {', '.join(scope.agents)}; "
        f"controls: {', '.join(scope.controls) or 'none'}; "
        f"seeds: {', '.join(map(str, scope.seeds))}",
        f"- frames per run: explore {_frames(runs, 'explore')}; adapt {_frames(runs, 'adapt')}; "
        f"dense {_frames(runs, 'dense')}",
        f"- finished runs: {len(runs)}",
        "",
        "The paper's numbers are means over 3 seeds of 2M-frame exploration runs; ours are mean ± "
        "standard deviation over the seeds of this pipeline config (n = seeds). "
        f"{published.AGENT_LABELS[published.CONTROL]} is uniform random actions on the same "
        "envs, seeds and budget; the paper has no such row (—).",
        "",
        "## Table 1: sparse rewards found during exploration (episodes)",
        "",
        "| agent | task | paper | ours |",
        "|---|---|---|---|",
    ]
    for row in table1.itertuples():
        label = published.AGENT_LABELS[row.agent]
        lines.append(
            f"| {label} | {row.column} | {_paper(row.paper, row.agent)} | "
            f"{_ours(pd.Series(row._asdict()))} |"
        )
    lines += [
        "",
        "## Table 2: exploration metrics (per episode, averaged over the stage)",
        "",
        "| env | agent | metric | paper | ours |",
        "|---|---|---|---|---|",
    ]
    for row in table2.itertuples():
        env = published.TABLE2_ENVS[row.env]
        label = published.AGENT_LABELS[row.agent]
        ours = _ours(pd.Series(row._asdict()))
        lines.append(
            f"| {env} | {label} | {row.metric} | {_paper(row.paper, row.agent)} | {ours} |"
        )
    lines += _against_control(scope, table2)
    lines += [
        "",
        "## World-model probe: do FOCUS's masks follow moving objects?",
        "",
        "Not in the paper: FOCUS and Dreamer world models trained on identical batches of "
        "scripted interaction episodes (objects pushed, lifted, reached for), scored on "
        "held-out episodes against baselines that ignore motion.",
        "",
        *probe_lines,
        "",
        "## Reconstructions: per-object masked error on scripted interactions",
        "",
    ]
    if recon.empty:
        lines.append("No reconstruction runs in this pipeline config.")
    else:
        rgb = recon[recon["metric"] == "rgb_mse"]
        wide = rgb.pivot_table(index=["env", "object", "split"], columns="model", values="value")
        lines += [
            "Exploration runs' posterior reconstructions of the probe's held-out episodes "
            "(RGB MSE over the object's pixels, images in [-0.5, 0.5]); `moved` = frames where "
            "the object has moved; the mean training image is the no-model baseline.",
            "",
            "| env | object | frames | FOCUS | Dreamer | mean image |",
            "|---|---|---|---|---|---|",
        ]
        for (env, obj, split), row in wide.iterrows():
            lines.append(
                f"| {env} | {obj} | {split} | {row.get('focus', math.nan):.4f} | "
                f"{row.get('dreamer', math.nan):.4f} | {row.get('mean_image', math.nan):.4f} |"
            )
        lines += [
            "",
            "The paper shows reconstructions only as pictures; lower is better, and FOCUS is "
            "expected to be lower on the objects.",
        ]
    lines += ["", "## Figures", ""]
    for path in figures:
        if path.suffix == ".png":
            relative = path.relative_to(out_dir) if path.is_relative_to(out_dir) else path
            lines.append(f"- [{path.stem}]({relative}) ([pdf]({relative.with_suffix('.pdf')}))")
    lines += [
        "",
        "Tables: [Table 1](tables/table1_sparse_found.md), "
        "[Table 2](tables/table2_exploration.md) (also CSV and LaTeX).",
        "",
    ]
    return "\n".join(lines)
