# Two commands work on a fresh clone: `make figures` and `make test`. Both create .venv
# (from python3.11 or python3) and install requirements.txt into it when it is missing or
# older than requirements.txt / pyproject.toml.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: figures test lint format lab app bench freeze clean

$(STAMP): requirements.txt pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	@touch $(STAMP)

figures: $(STAMP)  ## all paper figures into figures/, their logs into data/
	$(PY) -m formation_lib figures --out figures --data data

test: $(STAMP) lint  ## the whole suite
	$(PY) -m pytest

lint: $(STAMP)
	$(VENV)/bin/ruff check formation_lib tests
	$(VENV)/bin/ruff format --check formation_lib tests

format: $(STAMP)
	$(VENV)/bin/ruff format formation_lib tests
	$(VENV)/bin/ruff check --fix formation_lib tests

lab: $(STAMP)  ## JupyterLab on notebooks/ with the project's environment as kernel
	$(VENV)/bin/jupyter lab --notebook-dir=notebooks

freeze: $(STAMP)
	@{ sed -n '1,2p' requirements.txt; echo "-e ."; $(PY) -m pip freeze --exclude-editable | grep -v '^formation'; } > requirements.tmp
	@mv requirements.tmp requirements.txt

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
