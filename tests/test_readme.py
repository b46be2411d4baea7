"""The README's numbers are produced by code: its computed block must be current."""

from pathlib import Path

from sartmd_sym.experiments.readme import current_block, render_block

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_computed_block_is_current():
    assert current_block(README) == render_block(), "README is stale: run `make readme`"
