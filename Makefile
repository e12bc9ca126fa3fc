# Everything installs itself on a fresh machine: system library, virtualenv, package.
VENV   ?= .venv
PYTHON ?= python3
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed

.PHONY: demo test bench samples clean

$(STAMP): pyproject.toml
	@bash scripts/system-deps.sh
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $(STAMP)

demo: $(STAMP)
	@mkdir -p out/demo
	$(VENV)/bin/topgrasp detect data/samples/seed_world_banana.ply -o out/demo/seed_world_banana.grasps.json \
		--viz out/demo/seed_world_banana.png

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) bench/run.py

samples: $(STAMP)
	$(VENV)/bin/topgrasp synth -o data/samples

clean:
	rm -rf $(VENV) out bench/results
