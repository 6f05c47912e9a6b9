# Shared names: paths, the profile's run settings, and the inputs each stage depends on.
import glob
import os
import sys
from pathlib import Path

import yaml

sys.path.insert(0, workflow.basedir)
from focus.runner.rundir import training_code  # standard library only

RESULTS = config["results"]
REPORTS = config["reports"]
PROFILE = config["profile"]
RUN_CONFIG = f"config/runs/{PROFILE}.yaml"
AGENT_PRESET = yaml.safe_load(open(RUN_CONFIG))["agent_preset"]
PROBE_PRESET = yaml.safe_load(open(RUN_CONFIG))["probe"]["preset"]
ENV_TASKS = {
    name: list(block["tasks"])
    for name, block in yaml.safe_load(open("config/envs.yaml"))["envs"].items()
}
SEEDS = config["seeds"]
# The names a profile may use, from the schema that validates it.
NAMES = yaml.safe_load(open("workflow/schemas/config.schema.yaml"))["definitions"]
AGENT_NAMES = NAMES["agent"]["enum"]
CONTROL_NAMES = NAMES["control"]["enum"]
TRAIN = config["resources"]["train"]
LIGHT = config["resources"]["light"]

# The code a stage runs: touching it reruns that stage and what follows, nothing else.
# TRAIN_CODE is the list a run directory's fingerprint covers (focus/runner/rundir.py), so a
# job Snakemake reruns after an edit also finds its old run directory stale, and retrains.
ENV_CODE = sorted(glob.glob("focus/envs/*.py"))
TRAIN_CODE = [
    os.path.relpath(path, workflow.basedir)
    for path in training_code(Path(workflow.basedir) / "focus")
]
ANALYSIS_CODE = sorted(glob.glob("focus/analysis/*.py"))
PROBE_DATA_CODE = [
    "focus/probe/__init__.py",
    "focus/probe/dataset.py",
    "focus/data/replay.py",
    "focus/runner/config.py",
]
PROBE_CODE = sorted(glob.glob("focus/probe/*.py"))
PROBE_AGENT_CONFIGS = [
    "config/agents/base.yaml",
    "config/agents/focus.yaml",
    "config/agents/dreamer.yaml",
    f"config/agents/{PROBE_PRESET}.yaml",
]


def agent_configs(wildcards):
    """The config files that resolve one agent's hyperparameters (none for a control)."""
    if wildcards.agent in CONTROL_NAMES:
        return []
    return [
        "config/agents/base.yaml",
        f"config/agents/{wildcards.agent}.yaml",
        f"config/agents/{AGENT_PRESET}.yaml",
    ]


def run_dir(stage, *parts):
    return "/".join([RESULTS, stage, *parts])


def adapt_targets():
    return [
        run_dir("adapt", env, task, agent, f"seed{seed}", "summary.json")
        for env in config["envs"]
        for task in ENV_TASKS[env]
        for agent in config["agents"]
        for seed in SEEDS
    ]


def explore_targets():
    return expand(
        run_dir("explore", "{env}", "{agent}", "seed{seed}", "summary.json"),
        env=config["envs"],
        agent=config["agents"] + config["controls"],
        seed=SEEDS,
    )


def dense_targets():
    return expand(
        run_dir("dense", "{env}", "{agent}", "seed{seed}", "summary.json"),
        env=config["dense"]["envs"],
        agent=config["dense"]["agents"],
        seed=SEEDS,
    )


def probe_targets():
    return expand(f"{RESULTS}/probe/{{env}}/probe.json", env=config["probe"]["envs"])


def recon_targets():
    return expand(f"{RESULTS}/recon/{{env}}/recon_error.csv", env=config["recon"]["envs"])


wildcard_constraints:
    env="|".join(ENV_TASKS),
    agent="|".join(AGENT_NAMES),
    seed=r"\d+",
    task="push|lift|turn",
