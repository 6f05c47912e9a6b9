"""Table 2's claims as verdicts, for REPORT.md: each agent against the random control, FOCUS
against each other agent (the paper's difference beside ours), and, per metric, whether our
agents come in the paper's order. A difference counts only where it exceeds the spread over
seeds: the two rows' standard deviations added."""

from __future__ import annotations

import itertools

import pandas as pd

from focus.analysis import published
from focus.analysis.scope import Scope

FOCUS = "focus"


def versus(row: pd.Series, other: pd.Series, seeds: int) -> str:
    """`row`'s mean minus `other`'s, and whether it is **above** or **below** by more than the
    spread (`seeds`: the pipeline config's; a cell with fewer says so)."""
    if row["status"] == "not applicable":
        return "-"
    if row["status"] != "ok" or other["status"] != "ok":
        return "n/a"
    difference = row["mean"] - other["mean"]
    if min(row["seeds"], other["seeds"]) < 2:
        return f"{difference:+.3f}" + (" (one seed)" if seeds > 1 else "")
    spread = row["std"] + other["std"]
    if difference > spread:
        return f"{difference:+.3f} > {spread:.3f} **above**"
    if difference < -spread:
        return f"{difference:+.3f} < -{spread:.3f} **below**"
    return f"{difference:+.3f} ≤ {spread:.3f}"


def _spread_sentence(scope: Scope, what: str) -> str:
    if len(scope.seeds) < 2:
        return "no spread to compare with: one seed, so no verdict"
    return f"the spread it must exceed to be {what} (the two standard deviations added)"


def _header(first: str) -> list[str]:
    return [
        f"| env | {first} | " + " | ".join(published.TABLE2_METRICS) + " |",
        "|---|---|" + "---|" * len(published.TABLE2_METRICS),
    ]


def _envs(scope: Scope) -> list[str]:
    return [e for e in published.TABLE2_ENVS if e in scope.envs]


def against_control(scope: Scope, table2: pd.DataFrame) -> list[str]:
    """Each agent's mean minus the random control's, per env and metric."""
    lines = ["", "### Against the random control", ""]
    if published.CONTROL not in scope.controls:
        return [*lines, "No random control in this pipeline config."]
    lines += [
        "Each agent's mean minus the control's (Table 2's metrics, same envs, seeds and "
        f"budget), and {_spread_sentence(scope, '**above**')}.",
        "",
        *_header("agent"),
    ]
    cells = table2.set_index(["env", "agent", "metric"])
    agents = [a for a in published.AGENTS if a in scope.agents]
    for env in _envs(scope):
        for k, agent in enumerate(agents):
            verdicts = [
                versus(
                    cells.loc[(env, agent, m)],
                    cells.loc[(env, published.CONTROL, m)],
                    len(scope.seeds),
                )
                for m in published.TABLE2_METRICS
            ]
            label = published.TABLE2_ENVS[env] if k == 0 else ""
            lines.append(f"| {label} | {published.AGENT_LABELS[agent]} | {' | '.join(verdicts)} |")
    return lines


def _paper_difference(env: str, other: str, metric: str) -> str:
    gap = published.table2(env, FOCUS, metric) - published.table2(env, other, metric)
    return f" (paper {gap:+.2f})"


def focus_against_agents(scope: Scope, table2: pd.DataFrame) -> list[str]:
    """FOCUS's mean minus each other agent's, the paper's difference in parentheses."""
    others = [a for a in published.AGENTS if a in scope.agents and a != FOCUS]
    if FOCUS not in scope.agents or not others:
        return []
    lines = [
        "",
        "### FOCUS against each other agent",
        "",
        "FOCUS's mean minus the other agent's (against the control: the table above), and "
        f"{_spread_sentence(scope, '**above** or **below**')}; in parentheses the paper's "
        "FOCUS minus the paper's agent (Table 2 rounds to two decimals).",
        "",
        *_header("against"),
    ]
    cells = table2.set_index(["env", "agent", "metric"])
    for env in _envs(scope):
        for k, other in enumerate(others):
            verdicts = []
            for metric in published.TABLE2_METRICS:
                verdict = versus(
                    cells.loc[(env, FOCUS, metric)],
                    cells.loc[(env, other, metric)],
                    len(scope.seeds),
                )
                paper = _paper_difference(env, other, metric) if verdict != "-" else ""
                verdicts.append(verdict + paper)
            label = published.TABLE2_ENVS[env] if k == 0 else ""
            lines.append(f"| {label} | {published.AGENT_LABELS[other]} | {' | '.join(verdicts)} |")
    return lines


def _order(values: dict[str, float]) -> str:
    """Agents from highest to lowest, `=` between equal values."""
    ranked = sorted(values, key=lambda a: -values[a])
    text = published.AGENT_LABELS[ranked[0]]
    for before, agent in itertools.pairwise(ranked):
        sign = "=" if values[agent] == values[before] else ">"
        text += f" {sign} {published.AGENT_LABELS[agent]}"
    return text


def order_against_paper(scope: Scope, table2: pd.DataFrame) -> list[str]:
    """Per env and metric: our agents from highest mean to lowest, the paper's order, and how
    many of the pairs the paper orders (unequal values) we order the same way."""
    agents = [a for a in published.AGENTS if a in scope.agents]
    if len(agents) < 2:
        return []
    lines = [
        "",
        "### Agents in the paper's order?",
        "",
        "Per metric, our agents from the highest mean to the lowest and the paper's order; of "
        "the pairs of agents the paper's Table 2 gives unequal values, how many our means order "
        "the same way, and how many of those by more than the spread.",
        "",
        "| env | metric | ours | paper | pairs as in the paper |",
        "|---|---|---|---|---|",
    ]
    ok = table2[table2["status"] == "ok"].set_index(["env", "agent", "metric"])
    for env in _envs(scope):
        first = True
        for metric in published.TABLE2_METRICS:
            if not published.applicable(env, metric):
                continue
            ran = [a for a in agents if (env, a, metric) in ok.index]
            if len(ran) < 2:
                continue
            ours = {a: float(ok.loc[(env, a, metric), "mean"]) for a in ran}
            paper = {a: published.table2(env, a, metric) for a in ran}
            ordered = same = beyond = 0
            spread_known = all(ok.loc[(env, a, metric), "seeds"] > 1 for a in ran)
            for a, b in itertools.combinations(ran, 2):
                if paper[a] == paper[b]:
                    continue
                ordered += 1
                if (ours[a] - ours[b]) * (paper[a] - paper[b]) > 0:
                    same += 1
                    spread = ok.loc[(env, a, metric), "std"] + ok.loc[(env, b, metric), "std"]
                    beyond += abs(ours[a] - ours[b]) > spread
            spread = f"{beyond} beyond the spread" if spread_known else "one seed: no spread"
            pairs = f"{same} of {ordered}, {spread}" if ordered else "the paper's are all equal"

            label = published.TABLE2_ENVS[env] if first else ""
            first = False
            lines.append(f"| {label} | {metric} | {_order(ours)} | {_order(paper)} | {pairs} |")
    return lines


def lines(scope: Scope, table2: pd.DataFrame) -> list[str]:
    """The three verdict tables of one protocol's Table 2 (tidy form, tables.table2)."""
    return [
        *against_control(scope, table2),
        *focus_against_agents(scope, table2),
        *order_against_paper(scope, table2),
    ]
