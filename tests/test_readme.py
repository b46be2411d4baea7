"""The README's numbers are produced by code: its computed block must be current."""

from pathlib import Path

from sartmd_sym.experiments.readme import (
    FIELDS_BEGIN,
    FIELDS_END,
    current_block,
    render_block,
    render_field_reference,
)

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_computed_block_is_current():
    assert current_block(README) == render_block(), "README is stale: run `make readme`"


def test_readme_field_reference_is_current():
    assert current_block(README, FIELDS_BEGIN, FIELDS_END) == render_field_reference(), \
        "README's field reference is stale: run `make readme`"
