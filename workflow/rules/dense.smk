rule dense:
    """The dense stage of one (env, agent, seed). Only summary.json is declared: the run
    directory's checkpoints stay when a job is killed, and a rerun resumes from them."""
    input:
        RUN_CONFIG,
        "config/envs.yaml",
        agent_configs,
        TRAIN_CODE,
    output:
        run_dir("dense", "{env}", "{agent}", "seed{seed}", "summary.json"),
    params:
        run_dir=lambda wildcards: run_dir("dense", wildcards.env, wildcards.agent, f"seed{wildcards.seed}"),
        profile=PROFILE,
    log:
        f"{RESULTS}/logs/dense/{{env}}_{{agent}}_seed{{seed}}.log",
    threads: TRAIN["threads"]
    resources:
        gpu=TRAIN["gpus"],
        mem_mb=TRAIN["mem_mb"],
        runtime=TRAIN["runtime"],
    shell:
        "OMP_NUM_THREADS={threads} focus dense --env {wildcards.env} --agent {wildcards.agent} "
        "--seed {wildcards.seed} --profile {params.profile} --run-dir {params.run_dir} > {log} 2>&1"
