"""The three analysis stages of the pipeline: aggregate, figures, report. Each protocol's
results (`results/<protocol>/`) give that protocol's data, tables and figures
(`reports/<protocol>/`); REPORT.md has a section per protocol."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd

from focus.analysis import aggregate, figures, intervals, probe, published, report, tables
from focus.analysis.captions import CAPTIONS
from focus.analysis.scope import Scope
from focus.protocols import load_protocol

TABLE1_STEM = Path("tables") / "table1_sparse_found"
TABLE2_STEM = Path("tables") / "table2_exploration"
PROBE_STEM = Path("tables") / "probe"
OFFLINE_STEM = Path("tables") / "offline"
TABLE1_TIDY = Path("data") / "table1_sparse_found.csv"
TABLE2_TIDY = Path("data") / "table2_exploration.csv"
INTERVALS_STEM = Path("tables") / "table2_intervals"
INTERVALS_TIDY = Path("data") / "intervals.csv"
COMPARISONS = Path("data") / "comparisons.csv"
PROFILES = Path("data") / "profiles.csv"
EXPLORATION_CURVE_METRICS = ("contact", "pos_disp", "ang_disp")
DENSE_TASK_NAMES = {"rs_lift": "Lift Cube", "rs_stack": "Stack Cube", "ms_faucet": "Turn Faucet"}


def run_aggregate(results: Path, scope: Scope, out: Path) -> None:
    """For every protocol of the scope, `_aggregate` of its results into `out/<protocol>/`."""
    for protocol in scope.protocols:
        _aggregate(results / protocol, scope, out / protocol, protocol)


def _aggregate(results: Path, scope: Scope, out: Path, protocol: str) -> None:
    """Tidy data under `out/data/` and Tables 1 and 2 under `out/tables/`, of the runs,
    probes and reconstructions the scope plans only."""
    data = out / "data"
    data.mkdir(parents=True, exist_ok=True)
    runs = aggregate.find_runs(results)
    planned = [scope.covers(r.stage, r.env, r.agent, r.seed) for r in runs.itertuples()]
    runs = runs[pd.Series(planned, index=runs.index, dtype=bool)]
    runs.to_csv(data / "runs.csv", index=False)
    explore = aggregate.episodes(runs, "explore")
    found = aggregate.sparse_found(explore)
    metrics = aggregate.exploration_metrics(explore)
    found.to_csv(data / "sparse_found.csv", index=False)
    metrics.to_csv(data / "exploration_metrics.csv", index=False)
    aggregate.curves(aggregate.evaluations(runs, "dense"), ["env", "agent"], "return").to_csv(
        data / "curves_dense.csv", index=False
    )
    adapt_curves = aggregate.curves(
        aggregate.evaluations(runs, "adapt"), ["env", "task", "agent"], "return"
    )
    adapt_curves.to_csv(data / "curves_adapt.csv", index=False)
    exploration = []
    if not explore.empty:
        running = aggregate.running_means(explore, EXPLORATION_CURVE_METRICS)
        for metric in EXPLORATION_CURVE_METRICS:
            curve = aggregate.curves(running, ["env", "agent"], metric)
            exploration.append(curve.assign(metric=metric))
    columns = ["env", "agent", "frame", "mean", "se", "seeds", "metric"]
    curves = (
        pd.concat(exploration, ignore_index=True) if exploration else pd.DataFrame(columns=columns)
    )
    curves.to_csv(data / "curves_exploration.csv", index=False)
    recon = aggregate.recon_errors(results)
    recon[recon.env.isin(scope.recon_envs)].to_csv(data / "recon_errors.csv", index=False)
    probe_metrics, probe_runs = probe.probe_metrics(results), probe.probe_runs(results)
    probe_metrics = probe_metrics[probe_metrics.env.isin(scope.probe_envs)]
    probe_runs = probe_runs[probe_runs.env.isin(scope.probe_envs)]
    probe_metrics.to_csv(data / "probe_metrics.csv", index=False)
    probe_runs.to_csv(data / "probe_runs.csv", index=False)
    probe_table = probe.probe_table(probe_metrics)
    (out / PROBE_STEM).parent.mkdir(parents=True, exist_ok=True)
    probe_table.to_csv(out / PROBE_STEM.with_suffix(".csv"), index=False)
    (out / PROBE_STEM.with_suffix(".md")).write_text(
        "\n".join(probe.markdown(probe_table, probe_runs)) + "\n"
    )
    source = scope.offline_source
    offline_metrics = probe.offline_metrics(results, source)
    offline_runs = probe.offline_runs(results, source)
    offline_metrics.to_csv(data / "offline_metrics.csv", index=False)
    offline_table = probe.probe_table(offline_metrics)
    offline_table.to_csv(out / OFFLINE_STEM.with_suffix(".csv"), index=False)
    (out / OFFLINE_STEM.with_suffix(".md")).write_text(
        "\n".join(probe.offline_markdown(offline_table, offline_runs)) + "\n"
    )
    notes = tables.not_run(scope)
    t1 = tables.table1(found, scope)
    tables.write_table(
        t1,
        tables.table1_layout(t1, scope),
        out / TABLE1_STEM,
        out / TABLE1_TIDY,
        f"{CAPTIONS['table1']} Budget {scope.budget}, protocol {protocol}.",
        notes,
    )
    t2 = tables.table2(metrics, scope)
    tables.write_table(
        t2,
        tables.table2_layout(t2, scope),
        out / TABLE2_STEM,
        out / TABLE2_TIDY,
        f"{CAPTIONS['table2']} Budget {scope.budget}, protocol {protocol}.",
        notes,
    )
    write_intervals(metrics, scope, out, protocol, notes)


def write_intervals(
    metrics: pd.DataFrame, scope: Scope, out: Path, protocol: str, notes: list[str]
) -> None:
    """The interval estimates of the runs' Table 2 metrics (focus.analysis.intervals): each
    explorer's mean and IQM (data/intervals.csv and Table 2's interval table), every pair's
    difference and FOCUS's probabilities of improvement (data/comparisons.csv), the
    performance profiles (data/profiles.csv)."""
    envs = tables.envs_run(scope)
    explorers = [a for a in published.ROWS if a in scope.explorers]
    stats = scope.statistics
    estimates = intervals.estimates(metrics, envs, explorers, stats)
    tables.write_table(
        estimates,
        tables.intervals_layout(estimates, scope),
        out / INTERVALS_STEM,
        out / INTERVALS_TIDY,
        f"{CAPTIONS['table2_intervals']} Budget {scope.budget}, protocol {protocol}; "
        f"{stats.resamples} resamples, seed {stats.seed}.",
        notes,
    )
    intervals.comparisons(metrics, envs, explorers, stats).to_csv(out / COMPARISONS, index=False)
    intervals.profiles(metrics, envs, explorers, stats).to_csv(out / PROFILES, index=False)


def _read(path: Path) -> pd.DataFrame:
    return pd.read_csv(path) if path.exists() and path.stat().st_size > 0 else pd.DataFrame()


def run_figures(results: Path, scope: Scope, out: Path) -> list[Path]:
    """Every protocol's figures, under `out/<protocol>/figures/`; the adaptation and dense
    figures only where the pipeline config runs that stage."""
    made: list[Path] = []
    for protocol in scope.protocols:
        made += _figures(results / protocol, scope, out / protocol, protocol)
    return made


def _figures(results: Path, scope: Scope, out: Path, protocol: str) -> list[Path]:
    data, folder = out / "data", out / "figures"
    if folder.exists():  # no figure left from a stage no longer run
        shutil.rmtree(folder)
    made: list[Path] = []
    if dense_envs := scope.stage_envs("dense"):
        dense = _read(data / "curves_dense.csv")
        panels = [(env,) for env in dense_envs]
        made += figures.curve_panels(
            dense,
            ["env"],
            panels,
            [f"{DENSE_TASK_NAMES.get(e, e)} ({e})" for (e,) in panels],
            "evaluation return",
            f"Dense tasks: FOCUS vs Dreamer ({scope.budget}, {protocol})",
            folder / "dense_tasks",
        )
    if scope.stage_envs("adapt"):
        adapt = _read(data / "curves_adapt.csv")
        adapt_panels = (
            sorted({(r.env, r.task) for r in adapt.itertuples()}) if not adapt.empty else []
        )
        made += figures.curve_panels(
            adapt,
            ["env", "task"],
            adapt_panels,
            [f"{e} {t}" for e, t in adapt_panels],
            "evaluation return (sparse)",
            f"Adaptation ({scope.budget}, {protocol})",
            folder / "adaptation",
        )
    exploration = _read(data / "curves_exploration.csv")
    explore_panels = [(env, m) for env in scope.envs for m in EXPLORATION_CURVE_METRICS]
    made += figures.curve_panels(
        exploration,
        ["env", "metric"],
        explore_panels,
        [f"{e}: {m}" for e, m in explore_panels],
        "mean per episode so far",
        f"Exploration metrics over time ({scope.budget}, {protocol})",
        folder / "exploration_over_time",
        fit_after=0.1,
    )
    estimates = _read(out / INTERVALS_TIDY)
    for env in tables.envs_run(scope):
        if not estimates.empty and (estimates["env"] == env).any():
            made += figures.interval_panels(
                estimates[estimates["env"] == env],
                f"Interval estimates: {env} ({scope.budget}, {protocol})",
                folder / f"intervals_{env}",
            )
    profiles = _read(out / PROFILES)
    if not profiles.empty:
        made += figures.profile_panels(
            profiles,
            f"Performance profiles over the envs ({scope.budget}, {protocol})",
            folder / "performance_profiles",
        )
    for env in scope.recon_envs:
        source = Path(results) / "recon" / env / "recon.png"
        if source.exists():
            made += figures.copy_png(source, folder / f"reconstructions_{env}")
    for env in scope.probe_envs:
        for name in ("curves", "grid"):
            source = Path(results) / "probe" / env / f"{name}.png"
            if source.exists():
                made += figures.copy_png(source, folder / f"probe_{name}_{env}")
    if scope.offline_source:
        run = Path(results) / "offline" / scope.offline_source
        for name, stem in (("curves", "offline_curves"), ("recon", "offline_recon")):
            if (run / f"{name}.png").exists():
                made += figures.copy_png(run / f"{name}.png", folder / stem)
    return made


def _report_inputs(scope: Scope, out: Path, protocol: str) -> report.Inputs:
    """What REPORT.md's section of `protocol` reads, from `out/<protocol>/`."""
    own = out / protocol
    return report.Inputs(
        protocol=load_protocol(protocol),
        runs=_read(own / "data" / "runs.csv"),
        table1=pd.read_csv(own / TABLE1_TIDY),
        table2=pd.read_csv(own / TABLE2_TIDY),
        intervals=pd.read_csv(own / INTERVALS_TIDY),
        comparisons=pd.read_csv(own / COMPARISONS),
        recon=_read(own / "data" / "recon_errors.csv"),
        probe=probe.markdown(
            _read(own / PROBE_STEM.with_suffix(".csv")),
            _read(own / "data" / "probe_runs.csv"),
        ),
        offline=(own / OFFLINE_STEM.with_suffix(".md")).read_text().splitlines(),
        figures=sorted((own / "figures").glob("*.png")),
    )


def run_report(results: Path, scope: Scope, out: Path) -> Path:
    sections = [_report_inputs(scope, out, protocol) for protocol in scope.protocols]
    text = report.render(scope, sections, out)
    path = out / "REPORT.md"
    path.write_text(text)
    return path
