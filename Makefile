# Every target sets up .venv on first use, so on a fresh machine `make test` alone is enough.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

.PHONY: all setup derive check verify test test-fast reproduce readme docs bench notebooks clean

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

# what to run between edits: everything but the tests marked slow or wheel (about 2 minutes warm)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -n auto --dist loadfile -m "not slow and not wheel"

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

# refresh the README's findings table, docs/findings.md and docs/fields.md (numbers come from here, never typed)
readme: $(STAMP)
	$(BIN)/python -m sartmd_sym.cli.reference README.md

# docs/fields.md, the README's command table, and every notebook executed (small) and rendered
# as Markdown with its figures into docs/notebooks/
docs: $(STAMP)
	$(BIN)/python -m sartmd_sym.cli.reference README.md --docs-only
	SARTMD_NOTEBOOK_SIZE=small $(BIN)/python -m sartmd_sym.experiments.notebooks --markdown docs/notebooks

clean:
	rm -rf $(VENV) out .pytest_cache
