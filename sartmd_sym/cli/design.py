"""``sartmd design``: the design flowchart (`sartmd_sym.features.design.design`) as a command.

The options are declared here by name only: each one's default (and whether it is required) is
read from `design`'s signature, its help from `design`'s docstring, so a default is written once.
"""

from __future__ import annotations

import inspect
import json
import re

from sartmd_sym.cli._common import command_parser, write_output
from sartmd_sym.features import design as lib

#: (flag, parameter of `design`, metavar): the options, in order. A parameter without a default
#: is a required option; a tuple metavar takes that many values.
OPTIONS = (
    ("--primary-mass", "primary_mass", "KG"),
    ("--primary-frequency", "primary_frequency_hz", "HZ"),
    ("--primary-damping-ratio", "primary_damping_ratio", "ZETA"),
    ("--band", "band_hz", ("F_LO", "F_HI")),
    ("--mass-budget", "mass_budget", "KG"),
    ("--tmd-mass-ratio", "tmd_mass_ratio", "MU"),
    ("--gear-ratio-range", "gear_ratio_range", ("LO", "HI")),
    ("--beta-range", "beta_range", ("LO", "HI")),
    ("--beta-margin", "beta_margin", "DB"),
    ("--absorber-damping-ratio", "absorber_damping_ratio", "ZETA"),
    ("--r1", "r1", "M"),
    ("--case-mass", "case_mass", "KG"),
)


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def parameter_docs(func) -> dict[str, str]:
    """Parameter name -> its description (one line, no reST markup) from the numpydoc
    ``Parameters`` section of ``func``'s docstring."""
    doc = inspect.getdoc(func) or ""
    _, _, section = doc.partition("Parameters\n----------\n")
    docs: dict[str, list[str]] = {}
    name = None
    for line in section.splitlines():
        if not line.strip():
            break
        if line[0].isspace():
            docs[name].append(line.strip())
        else:
            name = line.split(":")[0].strip()
            docs[name] = []
    return {n: re.sub(r"`+", "", " ".join(words)) for n, words in docs.items()}


def _shown(value) -> str:
    return " ".join(map(str, value)) if isinstance(value, tuple) else str(value)


def add_parser(subparsers):
    """Register ``design`` on an ``argparse`` subparsers object; return its parser."""
    p = command_parser(
        subparsers, "design",
        description="Propose a SARTMD for a primary structure and a target frequency band "
                    "(the paper's design flowchart, Section 4). SI units.")
    params = inspect.signature(lib.design).parameters
    docs = parameter_docs(lib.design)
    for flag, name, metavar in OPTIONS:
        default = params[name].default
        text = docs[name].replace("%", "%%")
        kw = {"metavar": metavar, "help": text}
        if isinstance(metavar, tuple):
            kw["nargs"] = len(metavar)
        if default is inspect.Parameter.empty:
            kw["required"] = True
        else:
            kw["default"] = default
            text, _, why = text.rstrip(".").partition("; the default is ")
            kw["help"] = f"{text}; default {_shown(default)}" + (f" ({why})" if why else "")
        p.add_argument(flag, **kw)
    coupling = inspect.signature(lib.Design.to_toml).parameters["coupling"].default
    p.add_argument("--coupling", default=coupling, choices=lib.COUPLINGS,
                   help=f"coupling of the device in the --toml configuration; default {coupling}")
    p.add_argument("--json", metavar="PATH", help="write the design as JSON")
    p.add_argument("--toml", metavar="PATH", help="write a ready-to-run `sartmd simulate` config")
    p.set_defaults(func=run_design_command)
    return p


def run_design_command(args) -> int:
    """``sartmd design``: print the proposal and each warning, write --json / --toml.

    ``args`` may be any namespace with the options' attributes (numbers as strings or numbers);
    a missing optional one means `design`'s default, a missing required one is a `DesignError`.
    """
    params = inspect.signature(lib.design).parameters
    kwargs = {}
    for flag, name, _ in OPTIONS:
        value = getattr(args, _dest(flag), None)
        if value is not None:
            kwargs[name] = value
        elif params[name].default is inspect.Parameter.empty:
            raise lib.DesignError(name, "is required")
    d = lib.design(**kwargs)
    coupling = getattr(args, "coupling", None)
    toml = None
    if getattr(args, "toml", None):  # rendered before printing: a bad coupling prints nothing
        toml = d.to_toml(**({"coupling": coupling} if coupling else {}))
    print(lib.format_design(d))
    for w in d.warnings:
        print(f"warning: {w}")
    if getattr(args, "json", None):
        write_output("json", args.json, json.dumps(d.as_json(), indent=2, allow_nan=True) + "\n")
    if toml is not None:
        write_output("toml", args.toml, toml)
    return 0
