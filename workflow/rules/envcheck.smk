check_fits("envcheck", LIGHT["threads"], 0, LIGHT["mem_mb"])


rule envcheck:
    """Env data check: shapes, visible objects, speed; a card per env, as the budget runs it."""
    input:
        RUN_CONFIG,
        "config/envs.yaml",
        ENV_CODE,
        BUDGET_CODE,
    output:
        card=f"{RESULTS}/envcheck/{{env}}/card.json",
        image=f"{RESULTS}/envcheck/{{env}}/card.png",
    params:
        budget=BUDGET,
    log:
        f"{RESULTS}/logs/envcheck/{{env}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/envcheck/{{env}}.tsv"
    threads: LIGHT["threads"]
    resources:
        mem_mb=LIGHT["mem_mb"],
        runtime=LIGHT["runtime"],
    shell:
        "OMP_NUM_THREADS={threads} focus check-env {wildcards.env} --budget {params.budget} "
        "--out $(dirname {output.card}) > {log} 2>&1"
