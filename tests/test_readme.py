"""The README's generated parts and the generated pages of docs/ must be current: every number,
command and field comes from code (`make readme`, `make docs`)."""

from pathlib import Path

import pytest

from sartmd_sym.cli.reference import command_table
from sartmd_sym.experiments import readme as R

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def test_command_table_is_the_parser():
    table = R.current_block(README, R.COMMANDS_BEGIN, R.COMMANDS_END)
    assert table == command_table(), "README's command table is stale: run `make docs`"
    # every subcommand and every option the parser knows is in the table
    for name in ("derive", "verify", "simulate", "reproduce", "design", "sweep", "optimize", "compare"):
        assert f"`sartmd {name} " in table
    design = next(line for line in table.splitlines() if line.startswith("| `sartmd design "))
    assert "--json PATH" in design and "--coupling" in design


def test_fields_doc_is_current():
    assert (ROOT / R.FIELDS_DOC).read_text(encoding="utf-8") == R.render_fields_doc(), \
        "docs/fields.md is stale: run `make docs`"


@pytest.fixture(scope="module")
def computed():
    return R.compute()  # derive, verify, reproduce, the studies (~7 min)


@pytest.mark.slow
def test_readme_findings_table_is_current(computed):
    assert R.current_block(README) == R.render_block(computed), "README is stale: run `make readme`"


@pytest.mark.slow
def test_findings_doc_is_current(computed):
    assert (ROOT / R.FINDINGS_DOC).read_text(encoding="utf-8") == R.render_findings_doc(computed), \
        "docs/findings.md is stale: run `make readme`"


def test_readme_links_resolve():
    """Every relative link of the README and of docs/*.md names a file of the repository."""
    import re

    pages = [README, *sorted((ROOT / "docs").glob("*.md"))]
    for page in pages:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.name}: broken link {target}"
