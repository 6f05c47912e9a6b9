from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


# The project's image (Dockerfile); used when run with `--sdm apptainer`.
container: config["container"]


include: "workflow/rules/common.smk"
include: "workflow/rules/envcheck.smk"
include: "workflow/rules/dense.smk"
include: "workflow/rules/explore.smk"
include: "workflow/rules/adapt.smk"
include: "workflow/rules/aggregate.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        f"{REPORTS}/REPORT.md",
        expand(f"{RESULTS}/envcheck/{{env}}/card.json", env=config["envs"]),
