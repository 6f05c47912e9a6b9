rule explore:
    """The explore stage of one (env, agent or control, seed). Only summary.json is declared:
    the run directory's checkpoints stay when a job is killed, and a rerun resumes from them."""
    wildcard_constraints:
        agent="|".join(AGENT_NAMES + CONTROL_NAMES),
    input:
        RUN_CONFIG,
        "config/envs.yaml",
        agent_configs,
        TRAIN_CODE,
    output:
        run_dir("explore", "{env}", "{agent}", "seed{seed}", "summary.json"),
    params:
        run_dir=lambda wildcards: run_dir("explore", wildcards.env, wildcards.agent, f"seed{wildcards.seed}"),
        profile=PROFILE,
    log:
        f"{RESULTS}/logs/explore/{{env}}_{{agent}}_seed{{seed}}.log",
    threads: TRAIN["threads"]
    resources:
        gpu=lambda wildcards: 0 if wildcards.agent in CONTROL_NAMES else TRAIN["gpus"],
        mem_mb=TRAIN["mem_mb"],
        runtime=TRAIN["runtime"],
    shell:
        "OMP_NUM_THREADS={threads} focus explore --env {wildcards.env} --agent {wildcards.agent} "
        "--seed {wildcards.seed} --profile {params.profile} --run-dir {params.run_dir} > {log} 2>&1"
