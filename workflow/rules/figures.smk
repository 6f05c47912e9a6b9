FIGURES = ["dense_tasks", "adaptation", "exploration_over_time"]


rule figures:
    """The paper's figures, PNG and PDF: mean ± standard error over seeds against frames."""
    input:
        scope=rules.scope.output[0],
        data=rules.aggregate.output.data,
        recon=expand(f"{RESULTS}/recon/{{env}}/recon.png", env=config["recon"]["envs"]),
        probe=expand(
            f"{RESULTS}/probe/{{env}}/{{name}}.png",
            env=config["probe"]["envs"],
            name=["curves", "grid"],
        ),
        code=ANALYSIS_CODE,
    output:
        curves=report(
            expand(f"{REPORTS}/figures/{{name}}.{{ext}}", name=FIGURES, ext=["png", "pdf"]),
            caption="../report/figures.rst",
            category="Figures",
        ),
        recon=report(
            expand(
                f"{REPORTS}/figures/reconstructions_{{env}}.{{ext}}",
                env=config["recon"]["envs"],
                ext=["png", "pdf"],
            ),
            caption="../report/reconstructions.rst",
            category="Figures",
        ),
        probe=report(
            expand(
                f"{REPORTS}/figures/probe_{{name}}_{{env}}.{{ext}}",
                env=config["probe"]["envs"],
                name=["curves", "grid"],
                ext=["png", "pdf"],
            ),
            caption="../report/probe.rst",
            category="Probe",
        ),
    params:
        results=lambda wildcards, input: os.path.dirname(input.scope),
        reports=lambda wildcards, output: os.path.dirname(os.path.dirname(output[0])),
    log:
        f"{RESULTS}/logs/figures.log",
    shell:
        "focus figures --results {params.results} --config {input.scope} --out {params.reports} > {log} 2>&1"
