"""Tables 1 and 2: the tidy form (every cell of the paper's table, the paper's number beside
ours, and why a cell is empty) for tools, and the paper's layout (agents x tasks; a block per
env, agents x metrics) of what ran, cells `ours ± sd (paper)`, in Markdown and LaTeX. The
random control is one more row, with no paper number (—). Beside Table 2, its interval table:
the same blocks, each agent's mean and IQM over runs with their intervals
(focus.analysis.intervals)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from focus.analysis import published
from focus.analysis.aggregate import over_seeds
from focus.analysis.scope import Scope

NOT_APPLICABLE = "-"
# LaTeX's special characters (notes come from the pipeline config: any text), and ours.
_LATEX = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "±": r"$\pm$",
    "—": "---",
    "`": "",
}


def _cell(mean: float, std: float) -> str:
    return f"{mean:.2f} ± {std:.2f}"


def decimals(scale: float) -> int:
    """Three decimals, more where `scale` is below 0.01, so that it shows two digits (at most
    six)."""
    if not 0 < scale < 0.01:
        return 3
    return min(6, 1 - math.floor(math.log10(scale)))


def interval(value: float, low: float, high: float, signed: bool = False) -> str:
    """`value [low, high]` to the decimals that show the interval's width (or the value's,
    where the interval has none); `value` alone where there is no interval (NaN ends)."""
    sign = "+" if signed else ""
    if math.isnan(low):
        return f"{value:{sign}.{decimals(abs(value))}f}"
    places = decimals(high - low or abs(value))
    return f"{value:{sign}.{places}f} [{low:{sign}.{places}f}, {high:{sign}.{places}f}]"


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


def cell(row: pd.Series) -> str:
    """`ours ± sd (paper)`: ours over the seeds, the paper's number (— where it has none)."""
    if row["status"] == "not applicable":
        return NOT_APPLICABLE
    paper = "—" if math.isnan(row["paper"]) else f"{row['paper']:g}"
    ours = _cell(row["mean"], row["std"]) if row["status"] == "ok" else "n/a"
    return f"{ours} ({paper})"


def envs_run(scope: Scope) -> list[str]:
    """The envs of Table 2 that this pipeline runs, in the paper's order."""
    return [e for e in published.TABLE2_ENVS if e in scope.envs]


def env_label(env: str, first: bool) -> str:
    """The env's name on its block's first row only, as in the paper's layout."""
    return published.TABLE2_ENVS[env] if first else ""


def _rows(scope: Scope) -> list[str]:
    return [a for a in published.ROWS if a in scope.explorers]


def _ran(tidy: pd.DataFrame, scope: Scope) -> pd.DataFrame:
    """The tidy rows of the envs and explorers that ran, each with its display cell."""
    ran = tidy[tidy["env"].isin(scope.envs) & tidy["agent"].isin(scope.explorers)]
    return ran.assign(cell=ran.apply(cell, axis=1))


def table1_layout(tidy: pd.DataFrame, scope: Scope) -> pd.DataFrame:
    """Agents (and the control) x the tasks of the envs that ran, `ours ± sd (paper)`."""
    layout = _ran(tidy, scope)
    wide = layout.pivot(index="agent", columns="column", values="cell")
    columns = [c for (env, _), c in published.TABLE1_TASKS.items() if env in scope.envs]
    wide = wide.loc[_rows(scope), columns]
    wide.index = [published.AGENT_LABELS[a] for a in wide.index]
    wide.index.name = "agent"
    return wide


def table2_layout(tidy: pd.DataFrame, scope: Scope) -> pd.DataFrame:
    """The paper's layout: a block per env that ran, a row per agent (and the control), a
    column per metric; `ours ± sd (paper)`; the env named on its block's first row."""
    layout = _ran(tidy, scope)
    wide = layout.pivot(index=["env", "agent"], columns="metric", values="cell")
    envs = envs_run(scope)
    wide = wide.loc[[(e, a) for e in envs for a in _rows(scope)], list(published.TABLE2_METRICS)]
    wide.index = pd.MultiIndex.from_tuples(
        [
            (env_label(e, k == 0), published.AGENT_LABELS[a])
            for e in envs
            for k, a in enumerate(_rows(scope))
        ],
        names=["env", "agent"],
    )
    return wide


def intervals_layout(estimates: pd.DataFrame, scope: Scope) -> pd.DataFrame:
    """Table 2's blocks with two rows per agent (and the control), its mean and its IQM over
    runs, each `value [low, high]` (`value` alone with one seed); `-` where the env does not
    define the metric, n/a where the agent has no finished run."""
    cells = estimates.set_index(["env", "agent", "metric"])
    index, rows = [], []
    for env in envs_run(scope):
        for k, agent in enumerate(_rows(scope)):
            for name, label in (("mean", "mean"), ("iqm", "IQM")):
                row = []
                for metric in published.TABLE2_METRICS:
                    if not published.applicable(env, metric):
                        row.append(NOT_APPLICABLE)
                    elif (env, agent, metric) not in cells.index:
                        row.append("n/a")
                    else:
                        hit = cells.loc[(env, agent, metric)]
                        row.append(interval(hit[name], hit[f"{name}_low"], hit[f"{name}_high"]))
                first = k == 0 and name == "mean"
                agent_label = published.AGENT_LABELS[agent] if name == "mean" else ""
                index.append((env_label(env, first), agent_label, label))
                rows.append(row)
    return pd.DataFrame(
        rows,
        index=pd.MultiIndex.from_tuples(index, names=["env", "agent", "over runs"]),
        columns=list(published.TABLE2_METRICS),
    )


def not_run(scope: Scope) -> list[str]:
    """One sentence per env, agent or control of the paper's tables that this pipeline
    config does not run: what is missing and how to add it."""
    lines = []
    for env, label in published.TABLE2_ENVS.items():
        if env not in scope.envs:
            lines.append(f"{label} (`{env}`) did not run: {scope.missing_env(env)}")
    for agent in published.AGENTS:
        if agent not in scope.agents:
            lines.append(
                f"{published.AGENT_LABELS[agent]} did not run: add `{agent}` to `agents:` in "
                "the pipeline config."
            )
    if published.CONTROL not in scope.controls:
        lines.append(
            f"{published.AGENT_LABELS[published.CONTROL]} did not run: add "
            f"`{published.CONTROL}` to `controls:` in the pipeline config."
        )
    return lines


def markdown(wide: pd.DataFrame) -> str:
    """A table in the paper's layout as Markdown."""
    index_names = [n or "" for n in wide.index.names]
    header = [*index_names, *map(str, wide.columns)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for key, row in wide.iterrows():
        keys = key if isinstance(key, tuple) else (key,)
        lines.append("| " + " | ".join([*map(str, keys), *map(str, row.tolist())]) + " |")
    return "\n".join(lines) + "\n"


def _latex(wide: pd.DataFrame, caption: str) -> str:
    def esc(text: str) -> str:
        return "".join(_LATEX.get(char, char) for char in str(text))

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
    for number, (key, row) in enumerate(wide.iterrows()):
        keys = key if isinstance(key, tuple) else (key,)
        if number and levels > 1 and keys[0]:
            lines.append(r"\midrule")  # a new env's block
        lines.append(" & ".join(esc(c) for c in [*keys, *row.tolist()]) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(lines)


def write_table(
    tidy: pd.DataFrame,
    wide: pd.DataFrame,
    stem: Path,
    tidy_path: Path,
    caption: str,
    notes: list[str],
) -> None:
    """The tidy form (every cell of the paper's table, with its status) to `tidy_path`; the
    paper's layout, of what ran, to `stem`.md and `stem`.tex, the notes under the caption."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    tidy_path.parent.mkdir(parents=True, exist_ok=True)
    tidy.to_csv(tidy_path, index=False)
    below = "".join(f"- {line}\n" for line in notes)
    stem.with_suffix(".md").write_text(
        f"{caption}\n\n{markdown(wide)}" + (f"\n{below}" if below else "")
    )
    stem.with_suffix(".tex").write_text(_latex(wide, " ".join([caption, *notes])))
