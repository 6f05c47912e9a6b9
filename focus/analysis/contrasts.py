"""Table 2's claims as verdicts, for REPORT.md: each agent against the random control, FOCUS
against each other agent (the paper's difference beside ours), and, per metric, whether our
agents come in the paper's order. A difference counts only where it exceeds the spread over
seeds: the two rows' standard deviations added."""

from __future__ import annotations

import itertools
import math

import pandas as pd

from focus.analysis import published, tables
from focus.analysis.scope import Scope

FOCUS = "focus"
# Means closer than this are equal: what is left of summing equal per-episode values.
_EQUAL = 1e-9


def _known(row: pd.Series) -> bool:
    return row["status"] == "ok" and not math.isnan(row["mean"])


def _beyond(row: pd.Series, other: pd.Series) -> bool | None:
    """Whether the two means differ by more than the spread; None with fewer than 2 seeds."""
    if min(row["seeds"], other["seeds"]) < 2:
        return None
    return abs(row["mean"] - other["mean"]) > row["std"] + other["std"]


def _decimals(scale: float) -> int:
    """Three decimals, more where `scale` is below 0.01, so that it shows two digits (at most
    six)."""
    if not 0 < scale < 0.01:
        return 3
    return min(6, 1 - math.floor(math.log10(scale)))


def versus(row: pd.Series, other: pd.Series, seeds: int, paper: str = "") -> str:
    """`row`'s mean minus `other`'s, and whether it is **above** or **below** by more than the
    spread (`seeds`: the pipeline config's; a cell with fewer says so); `paper`, the paper's
    difference, goes in the parentheses."""
    if row["status"] == "not applicable":
        return "-"
    if not (_known(row) and _known(other)):
        return "n/a"
    difference = row["mean"] - other["mean"]
    spread = row["std"] + other["std"]
    decimals = _decimals(spread or abs(difference))
    notes = []
    if _beyond(row, other) is None:
        text = f"{difference:+.{decimals}f}"
        if seeds > 1:
            notes.append("one seed")
    elif difference > spread:
        text = f"{difference:+.{decimals}f} > {spread:.{decimals}f} **above**"
    elif difference < -spread:
        text = f"{difference:+.{decimals}f} < -{spread:.{decimals}f} **below**"
    else:
        text = f"{difference:+.{decimals}f}, within ±{spread:.{decimals}f}"
    notes += [paper] if paper else []
    return text + (f" ({'; '.join(notes)})" if notes else "")


def _spread_sentence(scope: Scope, what: str) -> str:
    if len(scope.seeds) < 2:
        return "no spread to compare with: one seed, so no verdict"
    return f"the spread it must exceed to be {what} (the two standard deviations added)"


def _header(first: str) -> list[str]:
    return [
        f"| env | {first} | " + " | ".join(published.TABLE2_METRICS) + " |",
        "|---|---|" + "---|" * len(published.TABLE2_METRICS),
    ]


def against_control(scope: Scope, table2: pd.DataFrame) -> list[str]:
    """Each agent's mean minus the random control's, per env and metric."""
    lines = ["", "### Against the random control", ""]
    if published.CONTROL not in scope.controls:
        return [*lines, "No random control in this pipeline config."]
    lines += [
        "Each agent's mean minus the control's (Table 2's metrics, same envs, seeds and "
        f"budget), and {_spread_sentence(scope, '**above** or **below**')}.",
        "",
        *_header("agent"),
    ]
    cells = table2.set_index(["env", "agent", "metric"])
    agents = [a for a in published.AGENTS if a in scope.agents]
    for env in tables.envs_run(scope):
        for k, agent in enumerate(agents):
            verdicts = [
                versus(
                    cells.loc[(env, agent, m)],
                    cells.loc[(env, published.CONTROL, m)],
                    len(scope.seeds),
                )
                for m in published.TABLE2_METRICS
            ]
            agent_label = published.AGENT_LABELS[agent]
            lines.append(
                f"| {tables.env_label(env, k == 0)} | {agent_label} | {' | '.join(verdicts)} |"
            )
    return lines


def focus_against_agents(scope: Scope, table2: pd.DataFrame) -> list[str]:
    """FOCUS's mean minus each other agent's, the paper's difference in parentheses."""
    others = [a for a in published.AGENTS if a in scope.agents and a != FOCUS]
    if FOCUS not in scope.agents or not others:
        return []
    lines = [
        "",
        "### FOCUS against each other agent",
        "",
        "FOCUS's mean minus the other agent's (FOCUS against the control: the previous "
        f"table), and {_spread_sentence(scope, '**above** or **below**')}; in parentheses the "
        "paper's FOCUS minus the paper's agent (Table 2 rounds to two decimals).",
        "",
        *_header("against"),
    ]
    cells = table2.set_index(["env", "agent", "metric"])
    for env in tables.envs_run(scope):
        for k, other in enumerate(others):
            verdicts = []
            for metric in published.TABLE2_METRICS:
                gap = published.table2(env, FOCUS, metric) - published.table2(env, other, metric)
                row, against = cells.loc[(env, FOCUS, metric)], cells.loc[(env, other, metric)]
                verdicts.append(versus(row, against, len(scope.seeds), f"paper {gap:+.2f}"))
            other_label = published.AGENT_LABELS[other]
            lines.append(
                f"| {tables.env_label(env, k == 0)} | {other_label} | {' | '.join(verdicts)} |"
            )
    return lines


def _order(values: dict[str, float]) -> str:
    """Agents from highest to lowest, `=` between equal values."""
    ranked = sorted(values, key=lambda a: -values[a])
    text = published.AGENT_LABELS[ranked[0]]
    for before, agent in itertools.pairwise(ranked):
        sign = "=" if abs(values[agent] - values[before]) <= _EQUAL else ">"
        text += f" {sign} {published.AGENT_LABELS[agent]}"
    return text


def _pairs(env: str, metric: str, ran: list[str], cells: pd.DataFrame) -> str:
    """Of the pairs the paper gives unequal values, how many ours order the same way and how
    many the other way, each with how many of them differ by more than the spread."""
    ordered, counts = 0, {"same": [0, 0], "reversed": [0, 0]}
    spread_known = True
    for a, b in itertools.combinations(ran, 2):
        paper = published.table2(env, a, metric) - published.table2(env, b, metric)
        if paper == 0:
            continue
        ordered += 1
        row, other = cells.loc[(env, a, metric)], cells.loc[(env, b, metric)]
        ours = row["mean"] - other["mean"]
        if abs(ours) <= _EQUAL:
            continue
        count = counts["same" if ours * paper > 0 else "reversed"]
        count[0] += 1
        beyond = _beyond(row, other)
        spread_known &= beyond is not None
        count[1] += bool(beyond)
    if not ordered:
        return "the paper's are all equal"
    (same, same_beyond), (reversed_, reversed_beyond) = counts["same"], counts["reversed"]
    if not spread_known:
        return f"{same} of {ordered} as in the paper, {reversed_} reversed (one seed: no spread)"
    return (
        f"{same} of {ordered} as in the paper ({same_beyond} beyond the spread), "
        f"{reversed_} reversed ({reversed_beyond} beyond the spread)"
    )


def order_against_paper(scope: Scope, table2: pd.DataFrame) -> list[str]:
    """Per env and metric: our agents from highest mean to lowest, the paper's order, and the
    pairs the paper orders (unequal values) that ours order the same way or the other."""
    agents = [a for a in published.AGENTS if a in scope.agents]
    if len(agents) < 2:
        return []
    lines = [
        "",
        "### Agents in the paper's order?",
        "",
        "Per metric, our agents from the highest mean to the lowest and the paper's order; of "
        "the pairs of agents the paper's Table 2 gives unequal values, how many our means order "
        "the same way and how many the other way (equal means count as neither), each with how "
        "many differ by more than the spread. The paper rounds to two decimals, so its 0.01 "
        "against 0.00 is an order within its rounding.",
        "",
        "| env | metric | ours | paper | pairs |",
        "|---|---|---|---|---|",
    ]
    cells = table2.set_index(["env", "agent", "metric"])
    for env in tables.envs_run(scope):
        first = True
        for metric in published.TABLE2_METRICS:
            if not published.applicable(env, metric):
                continue
            ran = [
                a
                for a in agents
                if (env, a, metric) in cells.index and _known(cells.loc[(env, a, metric)])
            ]
            if len(ran) < 2:
                continue
            ours = {a: float(cells.loc[(env, a, metric), "mean"]) for a in ran}
            paper = _order({a: published.table2(env, a, metric) for a in ran})
            pairs = _pairs(env, metric, ran, cells)
            label = tables.env_label(env, first)
            lines.append(f"| {label} | {metric} | {_order(ours)} | {paper} | {pairs} |")
            first = False
    return lines


def verdicts(scope: Scope, table2: pd.DataFrame) -> list[str]:
    """The three verdict tables of one protocol's Table 2 (tidy form, tables.table2)."""
    return [
        *against_control(scope, table2),
        *focus_against_agents(scope, table2),
        *order_against_paper(scope, table2),
    ]
