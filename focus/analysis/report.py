"""REPORT.md: the paper's numbers beside ours, the scale of our run, and every gap explained."""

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


def _paper(value: float) -> str:
    return "-" if math.isnan(value) else f"{value:g}"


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
        f"**Scale: profile `{scope.profile}`.** {scope.scale}",
        "",
        f"- envs: {', '.join(scope.envs)}; agents: {', '.join(scope.agents)}; "
        f"seeds: {', '.join(map(str, scope.seeds))}",
        f"- frames per run: explore {_frames(runs, 'explore')}; adapt {_frames(runs, 'adapt')}; "
        f"dense {_frames(runs, 'dense')}",
        f"- finished runs: {len(runs)}",
        "",
        "The paper's numbers are means over 3 seeds of 2M-frame exploration runs; ours are mean ± "
        "standard deviation over the seeds of this profile (n = seeds).",
        "",
        "## Table 1: sparse rewards found during exploration (episodes)",
        "",
        "| agent | task | paper | ours |",
        "|---|---|---|---|",
    ]
    for row in table1.itertuples():
        label = published.AGENT_LABELS[row.agent]
        lines.append(
            f"| {label} | {row.column} | {_paper(row.paper)} | {_ours(pd.Series(row._asdict()))} |"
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
        lines.append(f"| {env} | {label} | {row.metric} | {_paper(row.paper)} | {ours} |")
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
        lines.append("No reconstruction runs in this profile.")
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
