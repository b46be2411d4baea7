"""``sartmd derive`` and ``sartmd verify``: the symbolic side (SymPy, no Numba)."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from sartmd_sym.cli._common import UsageError, command_parser, write_output


def add_parser(subparsers) -> None:
    """Register ``derive`` and ``verify`` on an ``argparse`` subparsers object."""
    p = command_parser(subparsers, "derive")
    p.add_argument("--check", action="store_true", help="exit 1 naming any stale file; write nothing")
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default: the package's generated/, which only a "
                        "source checkout may rewrite; --check reads it in any install)")
    p.set_defaults(func=run_derive_command)

    p = command_parser(subparsers, "verify")
    p.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    p.add_argument("--md-dir", metavar="DIR",
                   help="where verification.md goes (default: the current directory)")
    p.set_defaults(func=run_verify_command)


def _writable_default(out: Path) -> None:
    """Refuse to write into a generated/ that is not a source checkout's, or is read-only."""
    from sartmd_sym.codegen.writer import source_checkout

    if source_checkout(out) is None:
        raise UsageError(f"--out: not given, and the default {out} belongs to an installed package, "
                         "not a source checkout: derive rewrites generated/ only in a checkout; "
                         "give --out DIR")
    if not os.access(out, os.W_OK):
        raise UsageError(f"--out: not given, and the default {out} is read-only; give --out DIR")


def run_derive_command(args) -> int:
    """``sartmd derive``: write generated/ (or, with ``--check``, name every stale file: exit 1)."""
    from sartmd_sym.codegen.writer import (
        default_dir, render_all, source_checkout, stale_files, write_all,
    )

    start = time.perf_counter()
    out = Path(args.out) if args.out else default_dir()
    if not args.check and not args.out:
        _writable_default(out)  # before the derivation: a refusal is immediate
    files = render_all()
    if args.check:
        stale = stale_files(out, files)
        hint = ("run `make derive`" if source_checkout(out) is not None
                else "this SymPy derives other text than the files hold")
        for name in stale:
            print(f"stale: {out / name} ({hint})", file=sys.stderr)
        if not stale:
            print(f"{out} is up to date ({len(files)} files, {time.perf_counter() - start:.1f} s)")
        return 1 if stale else 0
    written = write_all(out, files)
    for path in written:
        print(f"wrote {path}")
    print(f"{len(files)} files in {out}, {len(written)} changed, {time.perf_counter() - start:.1f} s")
    return 0


def run_verify_command(args) -> int:
    """``sartmd verify``: print the table, write verification.md (and --json); exit 1 when an
    equation could not be checked."""
    from sartmd_sym.derivations.energies import all_models
    from sartmd_sym.symbolic.lagrange import derive_all
    from sartmd_sym.symbolic.verification import report_markdown, report_table, run_checks

    report = run_checks(derive_all(all_models()))
    print(report_table(report))
    md_dir = Path(args.md_dir) if args.md_dir else Path.cwd()
    write_output("md-dir", md_dir / "verification.md", report_markdown(report), "report")
    if args.json:
        write_output("json", args.json, json.dumps([c.as_json() for c in report.checks], indent=2) + "\n")
    if not report.ok:
        bad = [c.id for c in report.checks if c.status not in ("match", "mismatch")]
        print(f"could not be checked: {', '.join(bad)}", file=sys.stderr)
        return 1
    return 0
