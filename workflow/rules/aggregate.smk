rule aggregate:
    """Run directories -> tidy data (data/) and Tables 1 and 2 in the paper's layout (Markdown,
    LaTeX), the probe's and the offline world models' tables: one set per protocol."""
    input:
        scope=rules.scope.output[0],
        runs=explore_targets() + adapt_targets() + dense_targets(),
        recon=recon_targets(),
        probe=probe_targets(),
        offline=offline_targets(),
        code=ANALYSIS_CODE,
    output:
        data=protocol_files(
            "data/",
            "runs.csv",
            "sparse_found.csv",
            "exploration_metrics.csv",
            "curves_dense.csv",
            "curves_adapt.csv",
            "curves_exploration.csv",
            "recon_errors.csv",
            "probe_metrics.csv",
            "probe_runs.csv",
            "offline_metrics.csv",
            "table1_sparse_found.csv",
            "table2_exploration.csv",
            "intervals.csv",
            "comparisons.csv",
            "profiles.csv",
        ),
        probe=protocol_files("tables/probe", ".csv", ".md"),
        offline=protocol_files("tables/offline", ".csv", ".md"),
        table1=report(
            protocol_files("tables/table1_sparse_found", ".md", ".tex"),
            caption="../report/table1.rst",
            category="Tables",
        ),
        table2=report(
            protocol_files("tables/table2_exploration", ".md", ".tex"),
            caption="../report/table2.rst",
            category="Tables",
        ),
        intervals=report(
            protocol_files("tables/table2_intervals", ".md", ".tex"),
            caption="../report/table2_intervals.rst",
            category="Tables",
        ),
    params:
        results=lambda wildcards, input: os.path.dirname(input.scope),
        reports=lambda wildcards, output: Path(output[0]).parents[2],  # reports/<protocol>/x/
    log:
        f"{RESULTS}/logs/aggregate.log",
    benchmark:
        f"{RESULTS}/benchmarks/aggregate.tsv"
    shell:
        "focus aggregate --results {params.results} --config {input.scope} --out {params.reports} > {log} 2>&1"
