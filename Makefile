# Everything a fresh machine needs: `make demo` and `make test` each set up .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup test test-all demo bench clean clean-cache

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,dask]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m ''

# the main job on a shipped task: plan it, simulate the plan (5 trials), record a replay
demo: $(STAMP)
	mkdir -p out
	$(BIN)/pfplan plan tasks/peg_hole_2d.yaml -o out/peg_hole_2d.plan.json --figure out/peg_hole_2d.graphs.png
	$(BIN)/pfplan simulate tasks/peg_hole_2d.yaml --plan out/peg_hole_2d.plan.json --mode damping --trials 5 \
		--seed 1 --json out/peg_hole_2d.results.json --record out/peg_hole_2d.replay.html
	@echo "demo: open out/peg_hole_2d.replay.html in a browser (self-contained, works offline)"

bench: $(STAMP)
	$(BIN)/python bench/plan_2d.py
	$(BIN)/python bench/sim_trials.py --trials 100 --seed 1
	$(BIN)/python bench/push.py --trials 100 --push 20 --seed 1

clean:
	rm -rf $(VENV) out .pytest_cache

# the analysis cache of pfplan (PFPLAN_CACHE, else XDG_CACHE_HOME/pfplan, else ~/.cache/pfplan)
clean-cache:
	rm -rf "$${PFPLAN_CACHE:-$${XDG_CACHE_HOME:-$$HOME/.cache}/pfplan}"
