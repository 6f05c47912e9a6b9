check_fits("probe_data", LIGHT["threads"], 0, LIGHT["mem_mb"])


rule probe_data:
    """The probe's interaction dataset of one env (scripted episodes that move the objects,
    train and held-out splits), recorded once and reused by the probe and the recon rule."""
    input:
        RUN_CONFIG,
        PROTOCOL_FILE,
        "config/envs.yaml",
        ENV_CODE,
        PROBE_DATA_CODE,
    output:
        f"{RESULTS}/{{protocol}}/probe/{{env}}/data/dataset.json",
    params:
        budget=BUDGET,
    log:
        f"{RESULTS}/logs/{{protocol}}/probe/{{env}}_data.log",
    benchmark:
        f"{RESULTS}/benchmarks/{{protocol}}/probe/{{env}}_data.tsv"
    threads: LIGHT["threads"]
    resources:
        mem_mb=LIGHT["mem_mb"],
        runtime=LIGHT["runtime"],
    shell:
        "OMP_NUM_THREADS={threads} focus probe-data --env {wildcards.env} "
        "--budget {params.budget} --protocol {wildcards.protocol} --out $(dirname {output}) "
        "> {log} 2>&1"


check_fits("probe", ONE_PROCESS, TRAIN["gpus"], TRAIN["mem_mb"])


rule probe:
    """FOCUS and Dreamer world models trained on identical batches of the probe data and
    scored on its held-out episodes (masks, masked RGB-D errors, baselines)."""
    input:
        data=rules.probe_data.output[0],
        run_config=RUN_CONFIG,
        protocol=PROTOCOL_FILE,
        agents=PROBE_AGENT_CONFIGS,
        code=TRAIN_CODE + PROBE_CODE,
    output:
        summary=f"{RESULTS}/{{protocol}}/probe/{{env}}/probe.json",
        metrics=f"{RESULTS}/{{protocol}}/probe/{{env}}/metrics.csv",
        curves=f"{RESULTS}/{{protocol}}/probe/{{env}}/curves.png",
        grid=f"{RESULTS}/{{protocol}}/probe/{{env}}/grid.png",
    params:
        budget=BUDGET,
    log:
        f"{RESULTS}/logs/{{protocol}}/probe/{{env}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/{{protocol}}/probe/{{env}}.tsv"
    threads: ONE_PROCESS
    resources:
        gpu=TRAIN["gpus"],
        mem_mb=TRAIN["mem_mb"],
        runtime=TRAIN["runtime"],
    shell:
        "OMP_NUM_THREADS={threads} focus probe --env {wildcards.env} --budget {params.budget} "
        "--protocol {wildcards.protocol} --data $(dirname {input.data}) "
        "--out $(dirname {output.summary}) > {log} 2>&1"
