"""The ``sartmd`` command line.

    sartmd derive [--check] [--out DIR]     energies → generated/ (Numba modules, verification.md)
    sartmd verify [--json PATH]             the paper's hand equations vs the derived ones
    sartmd simulate CONFIG.toml [--json PATH] [--csv PATH] [--plot PATH]
    sartmd reproduce [--json PATH] [--figures DIR]   the paper's case, Tables 3-4 side by side
    sartmd design --primary-mass M --primary-frequency F --primary-damping-ratio Z --band LO HI
                  --mass-budget B [--json PATH] [--toml PATH]   a SARTMD proposal (Fig 7 as code)
    sartmd sweep SWEEP.toml --out DIR [--workers N] [--scheduler ADDRESS|local]

Exit codes: 0 success (a mismatch with the paper is a finding, not a failure); 1 something could
not be checked, ``derive --check`` found stale files, or a run blew up (non-finite state); 2 bad
input (one line naming the field).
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


def _write_json(path: str, data) -> None:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=2, allow_nan=True) + "\n")
    print(f"json: {out}")


def _stats_table(summary: dict) -> str:
    from sartmd_sym.experiments.paper_case import COLUMNS

    rows = [f"{'':<10}" + "".join(f"{c:>14}" for c in COLUMNS)]
    for block, values in summary.items():
        rows.append(f"{block:<10}" + "".join(f"{values[c]:>14.5g}" for c in COLUMNS))
    return "\n".join(rows)


def _cmd_simulate(args) -> int:
    from sartmd_sym.config import load_config
    from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled

    cfg = load_config(args.config)
    result = simulate(cfg, record=bool(args.csv or args.plot))
    summary = result.summary()
    data = {"primary": summary["primary"], "absorber": summary["absorber"]}
    print(f"model: {result.model}")
    print(_stats_table(summary))
    reference = None
    if cfg.absorber.kind != "none":
        reference = simulate(uncontrolled(cfg), record=bool(args.plot))
        data["pi"] = performance_indices(result, reference)
        print("performance indices (controlled / uncontrolled): "
              + ", ".join(f"{k} = {v:.4f}" for k, v in data["pi"].items()))
    if args.json:
        _write_json(args.json, data)
    if args.csv:
        import numpy as np

        from sartmd_sym.runtime.integrator import CHANNEL_UNITS, CHANNELS

        out = Path(args.csv)
        out.parent.mkdir(parents=True, exist_ok=True)
        table = np.column_stack([result.history[c] for c in CHANNELS])
        header = ",".join(f"{c} [{u}]" for c, u in zip(CHANNELS, CHANNEL_UNITS))
        np.savetxt(out, table, delimiter=",", header=header, comments="", fmt="%.10g")
        print(f"csv: {out}")
    if args.plot:
        from sartmd_sym.experiments.figures import plot_run

        print(f"plot: {plot_run(result, reference, Path(args.plot))}")
    return 0


def _cmd_reproduce(args) -> int:
    from sartmd_sym.experiments.paper_case import format_report, reproduce, tmd_frequency_hz

    rep = reproduce(record=bool(args.figures))
    print(format_report(rep))
    if args.json:
        _write_json(args.json, rep.as_json())
    if args.figures:
        from sartmd_sym.experiments.figures import make_figures

        paths = make_figures(rep.results, Path(args.figures), tmd_frequency_hz=tmd_frequency_hz())
        print(f"figures: {len(paths)} PNG files in {args.figures}")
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

    p = sub.add_parser("simulate", help="run one configuration (TOML)")
    p.add_argument("config", metavar="CONFIG.toml")
    p.add_argument("--json", metavar="PATH", help="write max/RMS (paper units) and PIs as JSON")
    p.add_argument("--csv", metavar="PATH", help="write the time histories as CSV")
    p.add_argument("--plot", metavar="PATH", help="write a PNG of the responses")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("reproduce", help="the paper's case study beside Tables 3 and 4")
    p.add_argument("--json", metavar="PATH", help="write every case and the paper's values as JSON")
    p.add_argument("--figures", metavar="DIR", help="write figures like the paper's 9, 11-16")
    p.set_defaults(func=_cmd_reproduce)

    from sartmd_sym.experiments.design import add_parser as add_design_parser

    add_design_parser(sub)
    from sartmd_sym.sweep import add_parser as add_sweep_parser

    add_sweep_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from sartmd_sym.config import ConfigError

    try:
        return args.func(args)
    except (UsageError, ConfigError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except _simulation_error() as err:
        print(f"error: {err}", file=sys.stderr)
        return 1


def _simulation_error():
    from sartmd_sym.runtime.simulate import SimulationError

    return SimulationError


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
