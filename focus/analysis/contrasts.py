"""Table 2's claims as verdicts, for REPORT.md: each agent against the random control, FOCUS
against each other agent (the paper's difference beside ours), and, per metric, whether our
agents come in the paper's order. A difference counts only where its interval
(focus.analysis.intervals: the difference of the means, a stratified bootstrap over runs)
excludes 0. Where the rule the report used before, the spread over seeds (the two rows'
standard deviations added), gives another verdict, the cell says so beside it."""

from __future__ import annotations

import itertools
import math

import pandas as pd

from focus.analysis import intervals, published, tables
from focus.analysis.scope import Scope

FOCUS = intervals.FOCUS
_EQUAL = intervals.EQUAL  # means closer than this are equal


def _known(row: pd.Series) -> bool:
    return row["status"] == "ok" and not math.isnan(row["mean"])


def _beyond(row: pd.Series, other: pd.Series) -> bool | None:
    """The two-sd rule: whether the means differ by more than the spread; None with fewer
    than 2 seeds."""
    if min(row["seeds"], other["seeds"]) < 2:
        return None
    return abs(row["mean"] - other["mean"]) > row["std"] + other["std"]


def _excludes_zero(comparison: pd.Series) -> bool | None:
    """Whether the difference's interval excludes 0; None without an interval (one seed)."""
    if math.isnan(comparison["difference_low"]):
        return None
    return comparison["difference_low"] > 0 or comparison["difference_high"] < 0


def _spread_rule(row: pd.Series, other: pd.Series) -> str:
    """The two-sd rule's verdict: above, below or within the spread."""
    difference, spread = row["mean"] - other["mean"], row["std"] + other["std"]
    return "above" if difference > spread else "below" if difference < -spread else "within"


def versus(
    row: pd.Series, other: pd.Series, comparison: pd.Series | None, seeds: int, paper: str = ""
) -> str:
    """`row`'s mean minus `other`'s with its interval, and **above** or **below** where the
    interval excludes 0 (`seeds`: the pipeline config's; a cell with fewer says so); the
    two-sd rule's verdict where it differs, the probability of improvement where
    `comparison` has one with an interval, and `paper`, the paper's difference, in the
    parentheses."""
    if row["status"] == "not applicable":
        return "-"
    if comparison is None or not (_known(row) and _known(other)):
        return "n/a"
    difference = comparison["difference"]
    low, high = comparison["difference_low"], comparison["difference_high"]
    text = tables.interval(difference, low, high, signed=True)
    notes = []
    excludes = _excludes_zero(comparison)
    if excludes is None:
        if seeds > 1:
            notes.append("one seed: no interval")
    else:
        verdict = "above" if low > 0 else "below" if high < 0 else "within"
        text += f" **{verdict}**" if excludes else ": the interval includes no difference"
        if _spread_rule(row, other) != verdict:
            notes.append(f"two-sd rule: {_spread_rule(row, other)}")
    if excludes is not None and not math.isnan(comparison["improvement"]):
        notes.append(
            "P "
            + tables.interval(
                comparison["improvement"],
                comparison["improvement_low"],
                comparison["improvement_high"],
            )
        )
    notes += [paper] if paper else []
    return text + (f" ({'; '.join(notes)})" if notes else "")


def _interval_sentence(scope: Scope) -> str:
    if len(scope.seeds) < 2:
        return "no interval can be given with one seed, so no verdict"
    stats = scope.statistics
    return (
        f"its {stats.confidence:.0%} interval (stratified bootstrap over runs, "
        f"{stats.resamples} resamples, seed {stats.seed}): **above** or **below** where it "
        "excludes 0; where the two-sd rule (the difference against the two standard "
        "deviations added, this report's rule before) says otherwise, the cell gives its verdict"
    )


def _header(first: str) -> list[str]:
    return [
        f"| env | {first} | " + " | ".join(published.TABLE2_METRICS) + " |",
        "|---|---|" + "---|" * len(published.TABLE2_METRICS),
    ]


def _comparison(comparisons: pd.DataFrame, env: str, metric: str, a: str, b: str):
    """The interval estimates of `a` minus `b` (a before b among the explorers); None where
    one of them has no run."""
    key = (env, metric, a, b)
    return comparisons.loc[key] if key in comparisons.index else None


def _indexed(comparisons: pd.DataFrame) -> pd.DataFrame:
    return comparisons.set_index(["env", "metric", "agent", "other"])


def against_control(scope: Scope, table2: pd.DataFrame, comparisons: pd.DataFrame) -> list[str]:
    """Each agent's mean minus the random control's, per env and metric."""
    lines = ["", "### Against the random control", ""]
    if published.CONTROL not in scope.controls:
        return [*lines, "No random control in this pipeline config."]
    lines += [
        "Each agent's mean minus the control's (Table 2's metrics, same envs, seeds and "
        f"budget), and {_interval_sentence(scope)}.",
        "",
        *_header("agent"),
    ]
    cells, pairs = table2.set_index(["env", "agent", "metric"]), _indexed(comparisons)
    agents = [a for a in published.AGENTS if a in scope.agents]
    for env in tables.envs_run(scope):
        for k, agent in enumerate(agents):
            verdicts = [
                versus(
                    cells.loc[(env, agent, m)],
                    cells.loc[(env, published.CONTROL, m)],
                    _comparison(pairs, env, m, agent, published.CONTROL),
                    len(scope.seeds),
                )
                for m in published.TABLE2_METRICS
            ]
            agent_label = published.AGENT_LABELS[agent]
            lines.append(
                f"| {tables.env_label(env, k == 0)} | {agent_label} | {' | '.join(verdicts)} |"
            )
    return lines


def focus_against_agents(
    scope: Scope, table2: pd.DataFrame, comparisons: pd.DataFrame
) -> list[str]:
    """FOCUS's mean minus each other agent's and the probability of improvement, the paper's
    difference in parentheses."""
    others = [a for a in published.AGENTS if a in scope.agents and a != FOCUS]
    if FOCUS not in scope.agents or not others:
        return []
    lines = [
        "",
        "### FOCUS against each other agent",
        "",
        "FOCUS's mean minus the other agent's (FOCUS against the control: the previous "
        f"table), and {_interval_sentence(scope)}; in parentheses P, the probability that a "
        "FOCUS run scores above a run of the other agent, with its interval, and the paper's "
        "FOCUS minus the paper's agent (Table 2 rounds to two decimals).",
        "",
        *_header("against"),
    ]
    cells, pairs = table2.set_index(["env", "agent", "metric"]), _indexed(comparisons)
    for env in tables.envs_run(scope):
        for k, other in enumerate(others):
            verdicts = []
            for metric in published.TABLE2_METRICS:
                gap = published.table2(env, FOCUS, metric) - published.table2(env, other, metric)
                row, against = cells.loc[(env, FOCUS, metric)], cells.loc[(env, other, metric)]
                comparison = _comparison(pairs, env, metric, FOCUS, other)
                verdicts.append(
                    versus(row, against, comparison, len(scope.seeds), f"paper {gap:+.2f}")
                )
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


def _pairs(env: str, metric: str, ran: list[str], cells: pd.DataFrame, pairs: pd.DataFrame) -> str:
    """Of the pairs the paper gives unequal values, how many ours order the same way and how
    many the other way, each with how many of them have an interval that excludes 0 (and, where
    it counts otherwise, how many the two-sd rule puts beyond the spread)."""
    ordered = 0
    counts = {"same": [0, 0, 0], "reversed": [0, 0, 0]}  # pairs, interval excludes 0, two-sd
    interval_known = True
    for a, b in itertools.combinations(ran, 2):
        paper = published.table2(env, a, metric) - published.table2(env, b, metric)
        if paper == 0:
            continue
        ordered += 1
        row, other = cells.loc[(env, a, metric)], cells.loc[(env, b, metric)]
        excludes = _excludes_zero(_comparison(pairs, env, metric, a, b))
        interval_known &= excludes is not None
        ours = row["mean"] - other["mean"]
        if abs(ours) <= _EQUAL:
            continue
        count = counts["same" if ours * paper > 0 else "reversed"]
        count[0] += 1
        count[1] += bool(excludes)
        count[2] += bool(_beyond(row, other))
    if not ordered:
        return "the paper's are all equal"
    (same, same_in, same_sd), (reversed_, reversed_in, reversed_sd) = counts.values()
    if not interval_known:
        return f"{same} of {ordered} as in the paper, {reversed_} reversed (one seed: no interval)"
    text = (
        f"{same} of {ordered} as in the paper ({same_in} whose interval excludes 0), "
        f"{reversed_} reversed ({reversed_in} whose interval excludes 0)"
    )
    if (same_sd, reversed_sd) != (same_in, reversed_in):
        text += f"; two-sd rule: {same_sd} and {reversed_sd} beyond the spread"
    return text


def order_against_paper(scope: Scope, table2: pd.DataFrame, comparisons: pd.DataFrame) -> list[str]:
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
        "many have a difference whose interval excludes 0 (and the two-sd rule's counts where "
        "they differ). The paper rounds to two decimals, so its 0.01 against 0.00 is an order "
        "within its rounding.",
        "",
        "| env | metric | ours | paper | pairs |",
        "|---|---|---|---|---|",
    ]
    cells, pairs = table2.set_index(["env", "agent", "metric"]), _indexed(comparisons)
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
            counted = _pairs(env, metric, ran, cells, pairs)
            label = tables.env_label(env, first)
            lines.append(f"| {label} | {metric} | {_order(ours)} | {paper} | {counted} |")
            first = False
    return lines


def verdicts(scope: Scope, table2: pd.DataFrame, comparisons: pd.DataFrame) -> list[str]:
    """The three verdict tables of one protocol's Table 2 (tidy form, tables.table2) and its
    comparisons (intervals.comparisons)."""
    return [
        *against_control(scope, table2, comparisons),
        *focus_against_agents(scope, table2, comparisons),
        *order_against_paper(scope, table2, comparisons),
    ]
