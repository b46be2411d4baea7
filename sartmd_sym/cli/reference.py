"""The command line's reference, read off its own argparse parser: the README's command table.

``python -m sartmd_sym.cli.reference [README.md] [--docs-only]`` (``make readme``; ``make docs``
with ``--docs-only``) rewrites the README's generated parts (`sartmd_sym.experiments.readme`) with
the command table of `command_table`: the parser is this layer's, so the reports below it are
handed the table instead of importing the command line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sartmd_sym.cli import build_parser
from sartmd_sym.experiments import readme


def command_table() -> str:
    """The README's command table, read from the ``sartmd`` argparse parser: each subcommand's
    usage and its help line."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {a.dest: a.help for a in sub._choices_actions}
    lines = ["| command | what it does |", "|---|---|"]
    for name, p in sub.choices.items():
        usage = p.format_usage().removeprefix("usage: ").replace(" [-h]", "")
        lines.append(f"| `{readme.table_cell(usage)}` | {readme.table_cell(helps.get(name) or p.description or '')} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m sartmd_sym.cli.reference [README.md] [--docs-only]``: exit 0."""
    args = sys.argv[1:] if argv is None else argv
    docs_only = "--docs-only" in args
    paths = [a for a in args if a != "--docs-only"]
    target = Path(paths[0] if paths else "README.md")
    table = command_table()
    changed = readme.update_docs(target, table) if docs_only else readme.update(target, table)
    print(f"{target}: {'updated' if changed else 'up to date'}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
