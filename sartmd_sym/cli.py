"""The ``sartmd`` command line.

    sartmd derive [--check] [--out DIR]     energies → generated/ (Numba modules, verification.md)
    sartmd verify [--json PATH]             the paper's hand equations vs the derived ones

Exit codes: 0 success (a mismatch with the paper is a finding, not a failure); 1 something could
not be checked, or ``derive --check`` found stale files; 2 bad input (one line naming the field).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


class UsageError(Exception):
    """Bad input from the user: reported as one line, exit code 2."""


def _cmd_derive(args) -> int:
    from sartmd_sym.codegen.writer import default_dir, render_all, stale_files, write_all

    start = time.perf_counter()
    out = Path(args.out) if args.out else default_dir()
    files = render_all()
    if args.check:
        stale = stale_files(out, files)
        for name in stale:
            print(f"stale: {out / name} (run `make derive`)", file=sys.stderr)
        if not stale:
            print(f"generated/ is up to date ({len(files)} files, {time.perf_counter() - start:.1f} s)")
        return 1 if stale else 0
    written = write_all(out, files)
    for path in written:
        print(f"wrote {path}")
    print(f"{len(files)} files in {out}, {len(written)} changed, {time.perf_counter() - start:.1f} s")
    return 0


def _cmd_verify(args) -> int:
    from sartmd_sym.codegen.writer import default_dir, write_all
    from sartmd_sym.derivations.energies import all_models
    from sartmd_sym.symbolic.lagrange import derive_all
    from sartmd_sym.symbolic.verification import report_markdown, report_table, run_checks

    report = run_checks(derive_all(all_models()))
    print(report_table(report))
    md_dir = Path(args.md_dir) if args.md_dir else default_dir()
    write_all(md_dir, {"verification.md": report_markdown(report)})
    print(f"report: {md_dir / 'verification.md'}")
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps([c.as_json() for c in report.checks], indent=2) + "\n")
        print(f"json: {path}")
    if not report.ok:
        bad = [c.id for c in report.checks if c.status not in ("match", "mismatch")]
        print(f"could not be checked: {', '.join(bad)}", file=sys.stderr)
        return 1
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sartmd", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("derive", help="regenerate generated/ from the energies")
    p.add_argument("--check", action="store_true", help="exit 1 naming any stale file; write nothing")
    p.add_argument("--out", metavar="DIR", help="output directory (default: the repo's generated/)")
    p.set_defaults(func=_cmd_derive)

    p = sub.add_parser("verify", help="check the paper's hand equations against the derivation")
    p.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    p.add_argument("--md-dir", metavar="DIR", help="where verification.md goes (default generated/)")
    p.set_defaults(func=_cmd_verify)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except UsageError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
