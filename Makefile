# Set-up and the two everyday commands: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test venv bench clean clean-cache fuzz docs lint

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/beekin solve puma560 --position 0.45 0.15 0.35 --seed 1
	$(BIN)/python benchmarks/solve_puma.py --runs 100
	$(BIN)/beekin compare puma560 --runs 100 --seed 1 --out compare-demo

# The viewer's browser test needs Debian's chromium; without it (no apt, no root) that test is skipped.
test: $(STAMP)
	@command -v chromium >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq chromium; } >/dev/null 2>&1 \
		|| echo "chromium not installed: the viewer's browser test will be skipped"
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -n 2

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

# The API reference, built from the docstrings of the public names (beekin.__all__) into build/api;
# any warning fails the build. beekin imports its public names on first use and pdoc reads a module's
# __dict__, so they are resolved first (`from beekin import *`), then pdoc's command line runs.
docs: $(STAMP)
	$(BIN)/python -W error -c 'from beekin import *; from pdoc.__main__ import cli; cli()' \
		--docformat google -o build/api beekin '!beekin\..*'

# the property-based suite with many more examples (docs/reliability.md)
fuzz: $(STAMP)
	BEEKIN_FUZZ_PROFILE=fuzz $(BIN)/python -m pytest tests/test_fuzz.py

bench: $(STAMP)
	$(BIN)/python benchmarks/solve_puma.py --runs 1000

clean:
	rm -rf $(VENV) build dist src/*.egg-info

# numba does not notice a change in a kernel that a cached kernel inlines from another file
clean-cache:
	find src benchmarks -name '*.nbi' -delete -o -name '*.nbc' -delete
