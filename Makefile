# Two commands work on a fresh clone: `make figures` and `make test`. Both create .venv
# (from python3.11 or python3) and install requirements.txt into it when it is missing or
# older than requirements.txt / pyproject.toml.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: figures studies test test-random lint format lab app book student student-book course bench peer freeze clean

# The interpreters the project supports (pyproject.toml's requires-python), checked in one
# line before anything is created; a .venv made by another Python than $(PYTHON) is rebuilt.
SUPPORTED := 3.11 3.12 3.13
VERSION = import sys; print("%d.%d" % sys.version_info[:2])
CHECK = import sys; v = "%d.%d" % sys.version_info[:2]; sys.exit(0 if v in "$(SUPPORTED)".split() else

$(STAMP): requirements.txt pyproject.toml
	@$(PYTHON) -c '$(CHECK) f"make: {sys.executable} is Python {v}; formation-lab needs Python 3.11, 3.12 or 3.13: make PYTHON=/path/to/python3.11")' 2>&1 || { test -n "$(PYTHON)" || echo "make: no python3 found; formation-lab needs Python 3.11, 3.12 or 3.13"; exit 1; }
	@if test -x $(PY) && [ "$$($(PY) -c '$(VERSION)' 2>/dev/null)" != "$$($(PYTHON) -c '$(VERSION)')" ]; then echo "rebuilding $(VENV): it was made by another Python"; rm -rf $(VENV); fi
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	@if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then \
		git config filter.nbstripout.clean "$(abspath $(VENV))/bin/nbstripout"; \
		git config filter.nbstripout.smudge cat; \
		git config diff.ipynb.textconv "$(abspath $(VENV))/bin/nbstripout -t"; \
	fi  # strip notebook outputs on commit (.gitattributes)
	$(PY) -c "import formation_lib.simulation as s; s.warm_up()"  # compile the model once (cached)
	@touch $(STAMP)

# STYLE=paper: the same figures one IEEE column wide (a tall one both), PDF only, into figures/paper/
STYLE ?= screen
FIGURES_OUT = $(if $(filter screen,$(STYLE)),figures,figures/$(STYLE))

figures: $(STAMP)  ## all paper and study figures into figures/, logs and tables into data/, the tables into README.md
	$(PY) -m formation_lib figures --style $(STYLE) --out $(FIGURES_OUT) --data data
	$(PY) -m formation_lib.studies figures --style $(STYLE) --out $(FIGURES_OUT) --data data
	$(PY) -m formation_lib.course.includes README.md

studies: $(STAMP)  ## only the studies beyond the paper
	$(PY) -m formation_lib.studies figures --style $(STYLE) --out $(FIGURES_OUT) --data data

# The suite runs on every core (pytest-xdist), a test file to a worker: the files that build
# something once for their tests (the book, a compiled copy of the package) build it once.
test: $(STAMP) lint  ## the whole suite
	$(PY) -m pytest -n auto --dist loadfile

# Hypothesis marks its tests `hypothesis`; the dev profile (tests/conftest.py) draws fresh
# examples each run, prints a failure's reproducer and replays it from .hypothesis/ until fixed.
test-random: $(STAMP)  ## the property tests with fresh random examples (make test's are derandomised in CI)
	HYPOTHESIS_PROFILE=dev $(PY) -m pytest -m hypothesis -q tests

lint: $(STAMP)
	$(VENV)/bin/ruff check formation_lib tests benchmarks
	$(VENV)/bin/ruff format --check formation_lib tests benchmarks

format: $(STAMP)
	$(VENV)/bin/ruff format formation_lib tests benchmarks
	$(VENV)/bin/ruff check --fix formation_lib tests benchmarks

PORT ?=
ARGS ?=
# STUDENT=1: the student edition, written into build/student first (make student)
STUDENT ?=
lab: $(STAMP)  ## JupyterLab on notebooks/ (make lab PORT=9000 ARGS=--no-browser; STUDENT=1: on build/student)
	$(if $(STUDENT),$(PY) -m formation_lib.course.student --out build/student)
	$(VENV)/bin/jupyter lab --notebook-dir=$(if $(STUDENT),build/student,notebooks) $(if $(PORT),--port=$(PORT)) $(ARGS)

app: $(STAMP)  ## notebooks/05_interactive.ipynb alone as a web app (Voila, nothing from a CDN; make app PORT=9000)
	$(PY) -m formation_lib.view.app notebooks/05_interactive.ipynb $(if $(PORT),--port=$(PORT)) $(ARGS)

book: $(STAMP)  ## the notebooks executed and built into a static HTML book in build/book
	$(PY) -m formation_lib.course.book --out build/book

student: $(STAMP)  ## the student edition of the notebooks, solutions removed, in build/student
	$(PY) -m formation_lib.course.student --out build/student

student-book: $(STAMP)  ## the student edition as a static HTML book (no solutions) in build/student-book
	$(PY) -m formation_lib.course.book --student --out build/student-book

# The course for nbgrader: build/course/source/<chapter>/ and its release version (nbgrader
# generate_assignment) in build/course/release/; a teacher runs nbgrader in build/course.
course: $(STAMP)  ## the nbgrader course folder, source and release versions, in build/course
	$(PY) -m formation_lib.course.nbgrader_course --out build/course --release

PEER := .venv-peer/bin/python
PEER_X := .venv-peer-x/bin/python
bench: $(STAMP)  ## performance figures P1-P6, F and the IR-SIM peers into benchmarks/results.json (not part of test)
	$(PY) benchmarks/run.py $(if $(wildcard $(PEER)),--peer-python $(PEER)) $(if $(wildcard $(PEER_X)),--peer-x-python $(PEER_X))

# irsim-x installs as the same package, irsim, so each peer has an environment of its own
peer:  ## IR-SIM 2.12 and irsim-x 1.1.4 (C++ lidar), the benchmark's optional peers
	test -x $(PEER) || $(PYTHON) -m venv .venv-peer
	$(PEER) -m pip install --quiet ir-sim==2.12.0
	test -x $(PEER_X) || $(PYTHON) -m venv .venv-peer-x
	$(PEER_X) -m pip install --quiet irsim-x==1.1.4

freeze: $(STAMP)
	@{ sed -n '1,2p' requirements.txt; echo "-e ."; $(PY) -m pip freeze --exclude-editable | grep -v '^formation'; } > requirements.tmp
	@mv requirements.tmp requirements.txt

clean:
	rm -rf $(VENV) .venv-peer .venv-peer-x .pytest_cache .ruff_cache build
