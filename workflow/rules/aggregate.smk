rule scope:
    """The effective pipeline config, as the analysis stages read it (reruns when it changes).
    Local: a `run:` block executes in Snakemake's own process, never on a cluster node or in
    the container."""
    localrule: True
    output:
        f"{RESULTS}/pipeline_config.yaml",
    params:
        config=config,
    log:
        f"{RESULTS}/logs/scope.log",
    run:
        import yaml

        with open(output[0], "w") as f:
            yaml.safe_dump(dict(params.config), f, sort_keys=False)


rule recon:
    """Reconstructions of the probe's held-out interaction episodes by the FOCUS and Dreamer
    exploration runs (first seed), with per-object masked errors on moved frames."""
    input:
        focus=run_dir("explore", "{env}", "focus", f"seed{SEEDS[0]}", "summary.json"),
        dreamer=run_dir("explore", "{env}", "dreamer", f"seed{SEEDS[0]}", "summary.json"),
        data=rules.probe_data.output[0],
        code=TRAIN_CODE + PROBE_CODE,
    output:
        errors=f"{RESULTS}/recon/{{env}}/recon_error.csv",
        image=f"{RESULTS}/recon/{{env}}/recon.png",
    params:
        focus_run=lambda wildcards, input: input.focus.rsplit("/", 1)[0],
        dreamer_run=lambda wildcards, input: input.dreamer.rsplit("/", 1)[0],
    log:
        f"{RESULTS}/logs/recon/{{env}}.log",
    threads: LIGHT["threads"]
    resources:
        mem_mb=LIGHT["mem_mb"],
        runtime=LIGHT["runtime"],
    shell:
        "OMP_NUM_THREADS={threads} focus recon --env {wildcards.env} "
        "--focus-run {params.focus_run} --dreamer-run {params.dreamer_run} "
        "--data $(dirname {input.data}) --out $(dirname {output.errors}) > {log} 2>&1"


rule aggregate:
    """Run directories -> tidy data and Tables 1 and 2 (CSV, Markdown, LaTeX)."""
    input:
        scope=rules.scope.output[0],
        runs=explore_targets() + adapt_targets() + dense_targets(),
        recon=recon_targets(),
        probe=probe_targets(),
        code=ANALYSIS_CODE,
    output:
        data=multiext(
            f"{REPORTS}/data/",
            "runs.csv",
            "sparse_found.csv",
            "exploration_metrics.csv",
            "curves_dense.csv",
            "curves_adapt.csv",
            "curves_exploration.csv",
            "recon_errors.csv",
            "probe_metrics.csv",
            "probe_runs.csv",
        ),
        probe=multiext(f"{REPORTS}/tables/probe", ".csv", ".md"),
        table1=report(
            multiext(f"{REPORTS}/tables/table1_sparse_found", ".csv", ".md", ".tex"),
            caption="../report/table1.rst",
            category="Tables",
        ),
        table2=report(
            multiext(f"{REPORTS}/tables/table2_exploration", ".csv", ".md", ".tex"),
            caption="../report/table2.rst",
            category="Tables",
        ),
    params:
        results=lambda wildcards, input: os.path.dirname(input.scope),
        reports=lambda wildcards, output: os.path.dirname(os.path.dirname(output[0])),
    log:
        f"{RESULTS}/logs/aggregate.log",
    shell:
        "focus aggregate --results {params.results} --config {input.scope} --out {params.reports} > {log} 2>&1"
