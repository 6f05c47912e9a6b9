VENV ?= .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= $(MUJOCO_GL)

.PHONY: setup test lint reproduce bench

setup:
	VENV=$(abspath $(VENV)) scripts/install.sh all

test: setup
	$(PY) -m pytest

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/snakefmt --check Snakefile workflow/
	PATH=$(abspath $(VENV))/bin:$$PATH snakemake --lint

reproduce: setup
	PATH=$(abspath $(VENV))/bin:$$PATH snakemake --cores all

bench: setup
	$(PY) benchmarks/bench_envs.py
