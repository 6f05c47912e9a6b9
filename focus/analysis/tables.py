"""Tables 1 and 2 in the paper's layout (agents x tasks; envs x agents x metrics), each as
CSV (tidy, with the paper's number beside ours), Markdown and LaTeX. The random control is
one more row, with no paper number."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from focus.analysis import published
from focus.analysis.aggregate import over_seeds
from focus.analysis.scope import Scope

NOT_APPLICABLE = "-"


def _cell(mean: float, std: float) -> str:
    return f"{mean:.2f} ± {std:.2f}"


def _lookup(stats: pd.DataFrame, **keys) -> pd.Series | None:
    if stats.empty:
        return None
    mask = pd.Series(True, index=stats.index)
    for key, value in keys.items():
        mask &= stats[key] == value
    rows = stats[mask]
    return None if rows.empty else rows.iloc[0]


def table1(found: pd.DataFrame, scope: Scope) -> pd.DataFrame:
    """Tidy Table 1: agent, env, task, column, mean, std, seeds, paper, status."""
    stats = over_seeds(found, ["env", "task", "agent"], ["found"]) if not found.empty else found
    rows = []
    for agent in published.ROWS:
        for (env, task), column in published.TABLE1_TASKS.items():
            row = {"agent": agent, "env": env, "task": task, "column": column}
            row["paper"] = published.table1(agent, env, task)
            hit = _lookup(stats, env=env, task=task, agent=agent)
            if env not in scope.envs:
                status, mean, std, seeds = scope.missing_env(env), math.nan, math.nan, 0
            elif agent not in scope.explorers:
                status, mean, std, seeds = "agent not planned", math.nan, math.nan, 0
            elif hit is None:
                status, mean, std, seeds = "no finished run", math.nan, math.nan, 0
            else:
                status = "ok"
                mean, std, seeds = hit["found_mean"], hit["found_std"], int(hit["seeds"])
            rows.append({**row, "mean": mean, "std": std, "seeds": seeds, "status": status})
    return pd.DataFrame(rows)


def table2(metrics: pd.DataFrame, scope: Scope) -> pd.DataFrame:
    """Tidy Table 2: env, agent, metric, mean, std, seeds, paper, status."""
    values = list(published.TABLE2_METRICS)
    stats = over_seeds(metrics, ["env", "agent"], values) if not metrics.empty else metrics
    rows = []
    for env in published.TABLE2_ENVS:
        for agent in published.ROWS:
            hit = _lookup(stats, env=env, agent=agent)
            for metric in values:
                paper = published.table2(env, agent, metric)
                row = {"env": env, "agent": agent, "metric": metric, "paper": paper}
                mean = std = math.nan
                seeds = 0
                if not published.applicable(env, metric):
                    status = "not applicable"
                elif env not in scope.envs:
                    status = scope.missing_env(env)
                elif agent not in scope.explorers:
                    status = "agent not planned"
                elif hit is None:
                    status = "no finished run"
                else:
                    status = "ok"
                    mean, std = hit[f"{metric}_mean"], hit[f"{metric}_std"]
                    seeds = int(hit["seeds"])
                rows.append({**row, "mean": mean, "std": std, "seeds": seeds, "status": status})
    return pd.DataFrame(rows)


def _display(row: pd.Series) -> str:
    if row["status"] == "ok":
        return _cell(row["mean"], row["std"])
    return NOT_APPLICABLE if row["status"] == "not applicable" else "n/a"


def table1_layout(tidy: pd.DataFrame) -> pd.DataFrame:
    """Agents x tasks, 'mean ± std' (ours)."""
    layout = tidy.assign(cell=tidy.apply(_display, axis=1))
    wide = layout.pivot(index="agent", columns="column", values="cell")
    wide = wide.loc[list(published.ROWS), list(published.TABLE1_TASKS.values())]
    wide.index = [published.AGENT_LABELS[a] for a in wide.index]
    wide.index.name = "agent"
    return wide


def table2_layout(tidy: pd.DataFrame) -> pd.DataFrame:
    """(env, agent) x metrics, 'mean ± std' (ours)."""
    layout = tidy.assign(cell=tidy.apply(_display, axis=1))
    wide = layout.pivot(index=["env", "agent"], columns="metric", values="cell")
    order = [(e, a) for e in published.TABLE2_ENVS for a in published.ROWS]
    wide = wide.loc[order, list(published.TABLE2_METRICS)]
    wide.index = pd.MultiIndex.from_tuples(
        [(published.TABLE2_ENVS[e], published.AGENT_LABELS[a]) for e, a in wide.index],
        names=["env", "agent"],
    )
    return wide


def _markdown(wide: pd.DataFrame) -> str:
    index_names = [n or "" for n in wide.index.names]
    header = [*index_names, *map(str, wide.columns)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for key, row in wide.iterrows():
        keys = key if isinstance(key, tuple) else (key,)
        lines.append("| " + " | ".join([*map(str, keys), *map(str, row.tolist())]) + " |")
    return "\n".join(lines) + "\n"


def _latex(wide: pd.DataFrame, caption: str) -> str:
    def esc(text: str) -> str:
        return str(text).replace("_", r"\_").replace("±", r"$\pm$").replace("&", r"\&")

    levels = wide.index.nlevels
    spec = "l" * levels + "r" * len(wide.columns)
    header = [*(n or "" for n in wide.index.names), *wide.columns]
    lines = [
        r"\begin{table}[t]",
        r"\centering",
        rf"\caption{{{esc(caption)}}}",
        rf"\begin{{tabular}}{{{spec}}}",
        r"\toprule",
        " & ".join(esc(h) for h in header) + r" \\",
        r"\midrule",
    ]
    for key, row in wide.iterrows():
        keys = key if isinstance(key, tuple) else (key,)
        lines.append(" & ".join(esc(c) for c in [*keys, *row.tolist()]) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(lines)


def write_table(tidy: pd.DataFrame, wide: pd.DataFrame, stem: Path, caption: str) -> None:
    stem.parent.mkdir(parents=True, exist_ok=True)
    tidy.to_csv(stem.with_suffix(".csv"), index=False)
    stem.with_suffix(".md").write_text(f"{caption}\n\n{_markdown(wide)}")
    stem.with_suffix(".tex").write_text(_latex(wide, caption))
