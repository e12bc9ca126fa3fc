# Everything installs itself on a fresh machine: system library, virtualenv, package.
VENV   ?= .venv
PYTHON ?= python3
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed

PIP     = -m pip install --quiet --disable-pip-version-check

.PHONY: demo test test-fast lint docs test-latest lock bench samples clean fuzz sim-study

# The tested versions (constraints.txt), so a fresh machine runs what the tests ran with.
$(STAMP): pyproject.toml constraints.txt
	@bash scripts/system-deps.sh
	$(PYTHON) -m venv $(VENV)
	$(PY) $(PIP) -c constraints.txt -e '.[test,lint,sim]'
	@touch $(STAMP)

demo: $(STAMP)
	@mkdir -p out/demo
	$(VENV)/bin/topgrasp detect data/samples/seed_world_banana.ply -o out/demo/seed_world_banana.grasps.json \
		--viz out/demo/seed_world_banana.png

test: $(STAMP)
	$(PY) -m pytest -q

# The unit tests alone: the acceptance tests (tests/acceptance/, marked slow) take minutes.
test-fast: $(STAMP)
	$(PY) -m pytest -q -m "not slow"

# Style and bugs (ruff), types (mypy), the package's layers (lint-imports); configured in
# pyproject.toml.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports

# docs/stages.md from the stages' own documentation (a test fails when it is out of date).
docs: $(STAMP)
	$(PY) -m topgrasp.stagedocs docs/stages.md

# The same tests against the newest releases of every dependency, in a venv of their own.
test-latest:
	@bash scripts/system-deps.sh
	$(PYTHON) -m venv .venv-latest
	.venv-latest/bin/python $(PIP) --upgrade -e '.[test,lint,sim]'
	.venv-latest/bin/python -m pytest -q

# Pin what test-latest installed (run it first).
lock:
	{ sed -n '1,2p' constraints.txt; .venv-latest/bin/python -m pip freeze --exclude-editable; } \
		> constraints.txt.new && mv constraints.txt.new constraints.txt

bench: $(STAMP)
	$(PY) bench/run.py

# The physics study of the README (issue 14): 23 layouts of every failure-mode kind, each
# kept grasp and the best rejects of each geometric check tried in MuJoCo (~20 min).
SIM_STUDY ?= out/sim-study
sim-study: $(STAMP)
	$(VENV)/bin/topgrasp synth --suite failure-modes --seeds 23 -o $(SIM_STUDY)/scenes -q
	$(PY) scripts/sim_study.py $(SIM_STUDY)/scenes -o $(SIM_STUDY)/study.json

samples: $(STAMP)
	$(VENV)/bin/topgrasp synth -o data/samples

# Coverage-guided fuzzing (atheris) of every reader of a user's file, FUZZ_SECONDS each;
# `make -j2 fuzz` runs two at a time. Inputs it finds go to fuzz/work/TARGET, crashes (any
# error but topgrasp's own, a warning, > 2 GB, > 30 s) to fuzz/crashes/ (both git-ignored).
FUZZ_SECONDS ?= 600
FUZZ_TARGETS  = ply pcd grasps config stage

fuzz: $(addprefix fuzz-,$(FUZZ_TARGETS))

fuzz-%: $(STAMP)
	@mkdir -p fuzz/work/$* fuzz/crashes
	$(PY) fuzz/run.py $* -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 -timeout=30 \
		-artifact_prefix=fuzz/crashes/$*- fuzz/work/$* fuzz/corpus/$*

clean:
	rm -rf $(VENV) .venv-latest out bench/results fuzz/work fuzz/crashes
