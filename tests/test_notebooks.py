"""Every notebook executes top to bottom (small mode), imports only the public API, keeps no outputs."""

import json

import pytest

from sartmd_sym.experiments.notebooks import execute, notebook_paths

PATHS = notebook_paths()


def test_there_are_notebooks():
    # numbered from 01, each number once; gaps are allowed
    numbers = [int(p.name[:2]) for p in PATHS]
    assert numbers[0] == 1 and numbers == sorted(set(numbers))
    assert len(PATHS) >= 2


@pytest.mark.slow
@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_executes(path):
    nb = execute(path, size="small", timeout=600)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_is_stripped_and_uses_the_public_api(path):
    nb = json.loads(path.read_text())
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            assert cell.get("outputs") == [] and cell.get("execution_count") is None
            src = "".join(cell["source"])
            assert "LagrangesMethod(" not in src and "dynamicsymbols(" not in src  # no model logic
