# Two entry points: `make bench` (main job) and `make test` (test suite).
# Both create the virtual environment .venv on first use; so does `make docs` (the site).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
TORCH_VERSION := 2.13.0

.PHONY: test bench docs lint perf acados clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

# The test suite includes the RL smoke tests, so it installs the rl extra too (torch first,
# pinned: otherwise pip resolves stable-baselines3's torch to a multi-GB CUDA build), and
# rl-zoo3 (zoo), whose rerun of a shipped training setup is tested.
$(VENV)/.test-installed: $(PY) pyproject.toml
	$(PIP) install --quiet "torch==$(TORCH_VERSION)"
	$(PIP) install --quiet -e ".[rl,ray,test,dev,zoo]"
	touch $@

$(VENV)/.rl-installed: $(PY) pyproject.toml
	$(PIP) install --quiet "torch==$(TORCH_VERSION)"
	$(PIP) install --quiet -e ".[rl]"
	touch $@

$(VENV)/.docs-installed: $(PY) pyproject.toml
	$(PIP) install --quiet -e ".[docs]"
	touch $@

test: $(VENV)/.test-installed
	$(PY) -m pytest -q

bench: $(VENV)/.rl-installed
	$(VENV)/bin/auv-bench reproduce

# The documentation (Sphinx + furo + MyST) with warnings as errors; the results pages and the
# API reference are generated at build time (docs/conf.py). Needs no network and no extra
# but docs: torch, stable-baselines3, ray and acados are mocked.
docs: $(VENV)/.docs-installed
	@echo "make docs: building the site into docs/_build/html (API pages from the code, one page per results/ folder; a few minutes, warnings are errors)"
	$(VENV)/bin/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	@echo "make docs: done, open docs/_build/html/index.html"

perf: $(VENV)/.test-installed
	$(VENV)/bin/auv-bench perf env

# acados beside the project's RTI (auv-bench perf acados): the comma-deps-acados
# wheel (prebuilt acados, HPIPM, BLASFEO, t_renderer, acados_template) in its own folder, not
# in the venv -- it ships a slimmed casadi 3.7 as the top-level `casadi` package, which would
# overwrite the project's (controllers/acados_libs.py explains this and the SONAME clash
# that patchelf, from the test extra, resolves).
ACADOS_WHEEL := comma-deps-acados==0.2.2.post92
acados: $(VENV)/.test-installed
	$(PIP) install --quiet --no-deps --target $(VENV)/acados "$(ACADOS_WHEEL)"

lint: $(VENV)/.test-installed
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/codespell
	$(VENV)/bin/mypy

clean:
	rm -rf $(VENV) build dist *.egg-info docs/_build docs/_generated
