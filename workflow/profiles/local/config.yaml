# Local profile: all cores of this machine, the project's own environment.
#   snakemake --profile workflow/profiles/local
cores: all
rerun-incomplete: true
keep-going: false
printshellcmds: true
