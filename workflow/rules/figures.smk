rule figures:
    """The paper's figures and the probe's, the reconstructions' and the offline world
    models', PNG and PDF, of the stages the config runs; each kind has the caption REPORT.md
    gives it."""
    input:
        scope=rules.scope.output[0],
        data=rules.aggregate.output.data,
        recon=expand(
            f"{RESULTS}/{{protocol}}/recon/{{env}}/recon.png",
            protocol=PROTOCOLS,
            env=config["recon"]["envs"],
        ),
        probe=expand(
            f"{RESULTS}/{{protocol}}/probe/{{env}}/{{name}}.png",
            protocol=PROTOCOLS,
            env=config["probe"]["envs"],
            name=["curves", "grid"],
        ),
        offline=offline_targets(),
        code=ANALYSIS_CODE,
    output:
        exploration=report(
            figure_files(["exploration_over_time"]),
            caption="../report/exploration_over_time.rst",
            category="Figures",
        ),
        intervals=report(
            figure_files([f"intervals_{env}" for env in config["envs"]]),
            caption="../report/intervals.rst",
            category="Figures",
        ),
        profiles=report(
            figure_files(["performance_profiles"]),
            caption="../report/performance_profiles.rst",
            category="Figures",
        ),
        adaptation=report(
            figure_files(["adaptation"] if adapt_targets() else []),
            caption="../report/adaptation.rst",
            category="Figures",
        ),
        dense=report(
            figure_files(["dense_tasks"] if dense_targets() else []),
            caption="../report/dense_tasks.rst",
            category="Figures",
        ),
        recon=report(
            figure_files([f"reconstructions_{env}" for env in config["recon"]["envs"]]),
            caption="../report/reconstructions.rst",
            category="Reconstructions",
        ),
        probe_curves=report(
            figure_files([f"probe_curves_{env}" for env in config["probe"]["envs"]]),
            caption="../report/probe_curves.rst",
            category="Probe",
        ),
        probe_grid=report(
            figure_files([f"probe_grid_{env}" for env in config["probe"]["envs"]]),
            caption="../report/probe_grid.rst",
            category="Probe",
        ),
        offline=report(
            figure_files(OFFLINE_FIGURES), caption="../report/offline.rst", category="Offline"
        ),
    params:
        results=lambda wildcards, input: os.path.dirname(input.scope),
        reports=lambda wildcards, output: Path(output[0]).parents[2],  # reports/<protocol>/x/
    log:
        f"{RESULTS}/logs/figures.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures.tsv"
    shell:
        "focus figures --results {params.results} --config {input.scope} --out {params.reports} > {log} 2>&1"
