# ucpr_gym — two commands work on a fresh machine (Python 3.11, pip, gcc): `make demo`, `make test`.
# Everything installs into a local virtual environment ($(VENV)).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check -q
# CPU-only PyTorch that lies on this machine's disk; installed before anything that needs torch,
# so pip never pulls a multi-GB CUDA build.
TORCH_SPEC ?= torch==2.13.0
# The exact ruff of the `dev` extra (keep both pins equal: tests/test_repository.py checks it),
# so `ruff format` never drifts between machines.
RUFF_SPEC ?= ruff==0.17.7
# The layer contracts of pyproject.toml ([tool.importlinter]), pinned like ruff (same test).
IMPORT_LINTER_SPEC ?= import-linter==2.18
DEMO_DIR ?= runs/demo
# `make demo DEMO_STEPS=20000` trains for fewer (or more) steps than the demo config's 1M
# (configs/agents/ppo_ucpr_demo.yaml, batched backend); DEMO_EPISODES sets the evaluation
# episodes per policy (default 20).
DEMO_STEPS ?=
DEMO_EPISODES ?=
DEMO_ARGS = $(if $(DEMO_STEPS),-n $(DEMO_STEPS)) $(if $(DEMO_EPISODES),--episodes $(DEMO_EPISODES))

.PHONY: help venv test test-slow lint docs demo bench clean

help:
	@echo "make demo   - set up and run the main job (writes $(DEMO_DIR)/; DEMO_STEPS=N to shorten)"
	@echo "make test   - set up and run the fast test suite (not 'slow')"
	@echo "make docs   - build the documentation site strictly into site/ (mkdocs)"
	@echo "make test-slow / lint / bench / clean"

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

# CPU torch first (never a CUDA build), then the package with the dev and train extras
# (tests run SB3's env checker and short training runs).
$(VENV)/.stamp-dev: pyproject.toml | $(VENV)/bin/python
	$(PIP) install "$(TORCH_SPEC)"
	$(PIP) install -e ".[dev,train]"
	touch $@

venv: $(VENV)/.stamp-dev

test: $(VENV)/.stamp-dev
	$(PY) -m pytest -q

test-slow: $(VENV)/.stamp-dev
	$(PY) -m pytest -q -m slow

# Lint needs ruff and import-linter only (no torch, no package install: lint-imports reads the
# source from this checkout). The structure rules it does not cover are tests/test_structure.py.
$(VENV)/.stamp-lint: Makefile | $(VENV)/bin/python
	$(PIP) install "$(RUFF_SPEC)" "$(IMPORT_LINTER_SPEC)"
	touch $@

lint: $(VENV)/.stamp-lint
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/lint-imports --no-cache --no-logo

# The documentation site needs the package (its env pages construct each env; no torch) and
# the `docs` extra. --strict: every link, anchor and docstring cross-reference must resolve.
$(VENV)/.stamp-docs: pyproject.toml | $(VENV)/bin/python
	$(PIP) install -e ".[docs]"
	touch $@

# The two variables silence the banners that mkdocs-material and properdocs print on every build.
docs: $(VENV)/.stamp-docs
	NO_MKDOCS_2_WARNING=1 DISABLE_MKDOCS_2_WARNING=true $(VENV)/bin/mkdocs build --strict

bench: $(VENV)/.stamp-dev
	$(PY) benchmarks/bench_planning.py
	$(PY) benchmarks/bench_sim.py
	$(PY) benchmarks/bench_env.py
	$(PY) benchmarks/baseline_table.py
	$(PY) benchmarks/bench_masts.py 20
	$(PY) benchmarks/bench_vector.py

demo: $(VENV)/.stamp-dev
	$(PY) -m agents.demo --out $(DEMO_DIR) $(DEMO_ARGS)

clean:
	rm -rf $(VENV) runs/demo site .pytest_cache .ruff_cache
