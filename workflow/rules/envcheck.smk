rule envcheck:
    """Env data check: shapes, visible objects, speed; a card per env."""
    input:
        "config/envs.yaml",
    output:
        card=f"{RESULTS}/envcheck/{{env}}/card.json",
        image=f"{RESULTS}/envcheck/{{env}}/card.png",
    log:
        f"{RESULTS}/logs/envcheck/{{env}}.log",
    shell:
        "focus check-env {wildcards.env} --out $(dirname {output.card}) > {log} 2>&1"
