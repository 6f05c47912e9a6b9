from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")

RESULTS = config["results"]


include: "workflow/rules/envcheck.smk"


rule all:
    default_target: True
    input:
        expand(f"{RESULTS}/envcheck/{{env}}/card.json", env=config["envs"]),
