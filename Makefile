# Everything a fresh machine needs: `make demo` and `make test` each set up .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup test test-all demo bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m ''

demo: $(STAMP)
	mkdir -p out
	$(BIN)/pfplan plan tasks/block_corner_2d.yaml -o out/block_corner_2d.plan.json --figure out/block_corner_2d.graphs.png

bench: $(STAMP)
	$(BIN)/python bench/plan_2d.py

clean:
	rm -rf $(VENV) out .pytest_cache
