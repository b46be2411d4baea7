"""``sartmd optimize`` and ``sartmd compare``: passive optima and the devices side by side."""

from __future__ import annotations

import json

from sartmd_sym.cli._common import write_output


def add_parser(subparsers) -> None:
    """Register ``optimize`` and ``compare`` on an ``argparse`` subparsers object."""
    from sartmd_sym.experiments.optimize import EXCITATIONS, OBJECTIVES

    p = subparsers.add_parser("optimize", help="H-infinity or H2 optimal frequency and damping ratios "
                                               "of the configured (passive or frozen) device")
    p.add_argument("config", metavar="CONFIG.toml")
    p.add_argument("--objective", choices=OBJECTIVES, required=True,
                   help="hinf: peak of |K_p H_x|; h2: K_p^2 var(x) / omega_1 under white-noise force")
    p.add_argument("--excitation", choices=EXCITATIONS, default="force",
                   help="force on the host (default); base is not available in this version")
    p.add_argument("--json", metavar="PATH", help="write the optimum as JSON")
    p.set_defaults(func=run_optimize_command)

    p = subparsers.add_parser("compare", help="every device at the same physical mass, each at its optimum")
    p.add_argument("config", metavar="CONFIG.toml")
    p.add_argument("--mass", type=float, metavar="KG", help="physical mass of every device; default absorber.mass")
    p.add_argument("--objective", choices=OBJECTIVES, default="hinf", help="passive optimum (default hinf)")
    p.add_argument("--json", metavar="PATH", help="write the rows as JSON")
    p.set_defaults(func=run_compare_command)


CONVENTIONS = ("frequency_ratio = omega_d/omega_1, omega_d = sqrt(k/m_d), omega_1 = sqrt(K_p/M_p) of the "
               "bare structure; damping_ratio = c/(2 m_d omega_d); m_d the absorber's own inertia "
               "(m; m + b for a TMDI; Mbar(beta) for the SARTMD); mass_ratio = m_d/M_p")


def run_optimize_command(args) -> int:
    from sartmd_sym.config import load_config
    from sartmd_sym.experiments.optimize import optimize

    best = optimize(load_config(args.config), args.objective, args.excitation)
    data = best.as_json()
    for k, v in data.items():
        print(f"{k:>16}: {v}")
    print(f"conventions: {CONVENTIONS}")
    if args.json:
        write_output("json", args.json, json.dumps({**data, "conventions": CONVENTIONS}, indent=2) + "\n")
    return 0


def run_compare_command(args) -> int:
    from sartmd_sym.config import load_config
    from sartmd_sym.experiments.compare import compare, format_table

    rows = compare(load_config(args.config), args.mass, args.objective)
    print(format_table(rows))
    if args.json:
        write_output("json", args.json, json.dumps(rows, indent=2, allow_nan=True) + "\n")
    return 0
