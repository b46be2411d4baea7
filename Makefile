# Every target sets up .venv on first use, so on a fresh machine `make test` alone is enough.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

.PHONY: all setup derive check verify test reproduce readme bench notebooks clean

all: test

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,dask]'
	touch $(STAMP)

setup: $(STAMP)

derive: $(STAMP)
	$(BIN)/sartmd derive

check: $(STAMP)
	$(BIN)/sartmd derive --check

verify: $(STAMP)
	$(BIN)/sartmd verify --json out/verification.json --md-dir out

# one worker per core, a test file's tests in one worker (its module fixtures built once)
test: $(STAMP)
	$(BIN)/python -m pytest -n auto --dist loadfile

# the main job: the paper's case from the generated equations, Tables 3-4 and figures in out/
reproduce: $(STAMP)
	$(BIN)/sartmd reproduce --json out/reproduce.json --figures out/

# speed claims live here: a table with the baseline measured in the same run
bench: $(STAMP)
	$(BIN)/pip install --quiet -e '.[dev,dask,bench]' || echo "heyoka (the 'bench' extra) not installable: the peer's rows say so"
	$(BIN)/python -m sartmd_sym.experiments.bench

# execute every notebook at full size (the tests run them in small mode)
notebooks: $(STAMP)
	SARTMD_NOTEBOOK_SIZE=full $(BIN)/python -m sartmd_sym.experiments.notebooks

# refresh the README's computed block (numbers in the README come from here, never typed)
readme: $(STAMP)
	$(BIN)/python -m sartmd_sym.experiments.readme README.md

clean:
	rm -rf $(VENV) out .pytest_cache
