"""The README's generated parts and the generated pages of ``docs/``, produced by code.

``python -m sartmd_sym.cli.reference README.md`` (``make readme``) rewrites the text between
each pair of markers in the README and the generated pages ``docs/findings.md`` (every finding in
full) and ``docs/fields.md`` (the configuration field reference); ``--docs-only`` (``make docs``)
writes only what needs no simulation: the field reference and the README's command table. A test
fails when a block or page differs from what the code produces now, so no number, field or command
in the README can go stale or be typed in by hand:

- the findings table (one line per claim: claim, number, status, where the details are) and
  ``docs/findings.md`` come from one computation (`compute`);
- the command table is read from the argparse parser by the command line itself
  (`sartmd_sym.cli.reference.command_table`) and passed in;
- the field reference is `sartmd_sym.config.field_reference_markdown`, read from the one
  declaration of every field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

BEGIN = "<!-- BEGIN computed block: `make readme` writes this, do not edit -->"
END = "<!-- END computed block -->"
COMMANDS_BEGIN = "<!-- BEGIN command table -->"
COMMANDS_END = "<!-- END command table -->"
#: the generated pages, relative to the repository
FINDINGS_DOC = Path("docs") / "findings.md"
FIELDS_DOC = Path("docs") / "fields.md"
VERIFICATION = "generated/verification.md"


def _g(v: float) -> str:
    return f"{v:.3g}"


@dataclass(frozen=True)
class Computed:
    """The findings of one computation: the README table's rows (claim, number, status, where)
    and the full text of ``docs/findings.md``."""

    rows: tuple[tuple[str, str, str, str], ...]
    prose: str


def compute() -> Computed:
    """Derive, verify, reproduce the paper's case and run the studies the findings rest on (~7 min)."""
    from sartmd_sym.derivations.energies import all_models
    from sartmd_sym.experiments.paper_case import COLUMNS, TABLE3, TABLE4, reproduce
    from sartmd_sym.symbolic.lagrange import derive_all
    from sartmd_sym.symbolic.verification import run_checks

    ver = f"[verification.md]({VERIFICATION})"
    doc = "[findings](docs/findings.md)"
    rows: list[tuple[str, str, str, str]] = []
    report = run_checks(derive_all(all_models()))
    matched = [c for c in report.checks if c.status == "match"]
    other = [c for c in report.checks if c.status != "match"]
    rows.append(("The paper's hand equations (eqs 6–32, the 2-DOF readings) against Lagrange's equations of "
                 "the energies", f"{len(matched)} of {len(report.checks)} match",
                 "mismatch: " + ", ".join(c.id for c in other) if other else "match", ver))
    lines = ["## Verification", "", "`make verify`; every check and its residuals in "
             f"[generated/verification.md](../{VERIFICATION}).", "",
             "| id | status | what |", "|---|---|---|"]
    for c in report.checks:
        lines.append(f"| {c.id} | {c.status} | {c.title} |")
    lines += [""]
    for f in report.findings:
        lines.append(f"- **{f.title}.** {f.text}")
        rows.append((f.title, "", "finding", ver))
    from sartmd_sym.experiments import tmd_variants

    tv = tmd_variants.finding()  # Table 3's TMD primary row against variants (~18 s)
    lines.append(f"- **{tv.title}.** {tv.text}")
    rows.append((tv.title, "", "finding", doc))

    rep = reproduce(record=False)
    v = rep.verdict()
    unc = rep.results["uncontrolled"].summary()["primary"]
    unc_dev = max(abs(100 * (unc[c] / p - 1)) for c, p in zip(COLUMNS, TABLE3["uncontrolled"]["primary"]))
    tmd = rep.results["tmd"].summary()["absorber"]
    tmd_dev = max(abs(100 * (tmd[c] / p - 1)) for c, p in zip(COLUMNS[1:], TABLE3["tmd"]["absorber"][1:]))
    lines += ["", "## Reproduction", "", "`make reproduce`: Tables 3-4 side by side, figures in `out/`.", "",
              f"- Uncontrolled primary: within {_g(unc_dev)} % of Table 3 (ζ = 5 %, not the printed "
              "C = 500 N·s/m).",
              f"- TMD absorber, RMS and velocity/acceleration columns: within {_g(tmd_dev)} %.",
              f"- Criterion: {v['criterion']}. Reproducing: "
              + (", ".join(f"`{n}`" for n in v["reproducing"]) or "none") + ".", ""]
    rows.append(("Uncontrolled primary against Table 3 (ζ = 5 %, not the printed C = 500 N·s/m)",
                 f"within {_g(unc_dev)} %", "reproduced", doc))
    rows.append(("TMD absorber, RMS and velocity/acceleration columns, against Table 3",
                 f"within {_g(tmd_dev)} %", "reproduced", doc))
    rack = rep.pis["sartmd/rack_on_primary/excitation"]["d_max"]
    inertial = rep.pis["sartmd/inertial/excitation"]["d_max"]
    tmd_pi = rep.pis["tmd"]["d_max"]
    lines += [f"The device as described — the rack fixed to the primary — gives PI_d,max = {rack:.3f} "
              f"(the 5 kg TMD: {tmd_pi:.3f}); the paper's numbers need the inertial coupling "
              f"(PI_d,max = {inertial:.3f}, printed {TABLE4['sartmd'][0]:.3f}), i.e. a rotating "
              "inertia referenced to the ground, which a box riding on the primary does not have.", ""]
    reproducing = "sartmd/inertial/excitation" in v["reproducing"]
    rows.append(("Table 3's SARTMD rows need the inertial coupling (a rotating inertia referenced to the ground)",
                 f"PI_d,max = {inertial:.3f} (printed {TABLE4['sartmd'][0]:.3f})",
                 "reproduced" if reproducing else "not reproduced", doc))
    rows.append(("The device as described (rack fixed to the primary) against the paper's 5 kg TMD",
                 f"PI_d,max = {rack:.3f} (TMD {tmd_pi:.3f})",
                 "not the paper's" if "sartmd/rack_on_primary/excitation" not in v["reproducing"] else "reproduced",
                 doc))
    b = rep.results["sartmd/inertial/excitation"].actuator
    lines += ["**Radius actuator** of the paper case (F = ∂U/∂R2 − ∂T/∂R2 from the energies, "
              "P = F·Ṙ2 = −∂L/∂t; `simulate --json` → `actuator`, figure `fig_actuator.png`): "
              f"peak |F| = {b['peak_force_N']:.3g} N, peak |P| = {b['peak_power_W']:.3g} W, "
              f"∫|P| dt = {b['energy_J']:.3g} J (no regeneration), net ∫P dt = {b['net_energy_J']:.3g} J.", ""]
    rows.append(("What the radius actuator of the paper's case must deliver",
                 f"peak |F| = {b['peak_force_N']:.3g} N, peak |P| = {b['peak_power_W']:.3g} W",
                 "computed", doc))
    from sartmd_sym.experiments.paper_case import radial_inertia_effect

    ri = radial_inertia_effect()
    on, off = ri["actuator_on"], ri["actuator_off"]
    pct = lambda key: 100 * (on[key] / off[key] - 1)  # noqa: E731
    lines += ["**What T leaves out** (`absorber.radial_inertia = true`, `ring_mass = "
              f"{ri['options']['absorber.ring_mass']:g}` kg, `link_ratio = {ri['options']['absorber.link_ratio']:g}`: "
              "½ (M2 + m_ring/λ²) Ṙ2² added to T): R2 is prescribed, so no equation of motion changes — "
              f"largest change of any response statistic {ri['max_response_change']:.3g} (relative) — but the "
              f"actuator's force gains M_rad R̈2: peak |F| {off['peak_force_N']:.3g} → {on['peak_force_N']:.3g} N "
              f"({pct('peak_force_N'):+.1f} %), peak |P| {off['peak_power_W']:.3g} → {on['peak_power_W']:.3g} W "
              f"({pct('peak_power_W'):+.1f} %), ∫|P| dt {off['energy_J']:.3g} → {on['energy_J']:.3g} J "
              f"({pct('energy_J'):+.1f} %), net {off['net_energy_J']:.3g} → {on['net_energy_J']:.3g} J "
              f"({pct('net_energy_J'):+.1f} %). R̈2 is the lag's smooth part (−ṡ/τ); the rate's jumps at the "
              "tuner's updates (impulses of R̈2) are not in these numbers.", ""]
    rows.append(("The radial inertia the paper's T leaves out changes no response, only the actuator's demand",
                 f"response {ri['max_response_change']:.3g}; peak |P| {pct('peak_power_W'):+.1f} %",
                 "computed", doc))
    rivals, rivals_row = _rivals_paragraph()
    lines += [rivals, ""]
    rows.append(rivals_row + (doc,))
    lines += ["| case | primary: largest deviation | absorber: largest deviation | PI_d,max |",
              "|---|---|---|---|"]
    for name, d in v["distance_pct"].items():
        lines.append(f"| `{name}` | {_g(d['primary'])} % | {_g(d['absorber'])} % | "
                     f"{rep.pis[name]['d_max']:.3f} |")
    lines.append(f"| paper (Table 4, printed) | | | {TABLE4['sartmd'][0]:.3f} |")
    from sartmd_sym.experiments import buildings

    text = buildings.finding()
    lines += ["", "## Buildings", "", text]
    head = text.split("drift ratio): ", 1)[-1].split("; over", 1)[0]
    rows.append(("A 100 kg SARTMD on a 5-storey frame, as built (rack on the roof), under 30 Kanai–Tajimi "
                 "seeds and 10 AT2 records", head, "computed", doc))
    return Computed(tuple(rows), "\n".join(lines))


def render_block(computed: Computed | None = None) -> str:
    """The README's findings table (from ``computed``, else a fresh `compute`)."""
    computed = computed or compute()
    lines = ["| claim | number | status | details |", "|---|---|---|---|"]
    lines += [f"| {table_cell(c)} | {table_cell(n) if n else '—'} | {table_cell(s)} | {w} |" for c, n, s, w in computed.rows]
    return "\n".join(lines)


def render_findings_doc(computed: Computed | None = None) -> str:
    """``docs/findings.md``: every finding in full (from ``computed``, else a fresh `compute`)."""
    computed = computed or compute()
    return ("<!-- Generated by `make readme` (sartmd_sym/experiments/readme.py). DO NOT EDIT. -->\n"
            "# Findings\n\nWhere the paper and the energies disagree, the energies win. Everything below is "
            "computed; the README's findings table is its one-line summary.\n\n" + computed.prose + "\n")


def _rivals_paragraph() -> tuple[str, tuple[str, str, str]]:
    """Every device at equal mass and equal inertance on the paper's start-up, each at its own
    optimum, semi-active ones beside their passive twins (`compare`, notebook 07): the paragraph
    and the findings table's (claim, number, status)."""
    from sartmd_sym.features.compare import compare
    from sartmd_sym.experiments.paper_case import paper_config

    cfg = paper_config()
    rows = compare(cfg)
    built = [r for r in rows if r["status"] != "not built"]
    ok = sorted(built, key=lambda r: r["pi"]["d_max"])
    mass, b = built[0]["mass"], next(r["inertance"] for r in built if r["inertance"] > 0)
    parts = []
    for r in ok:
        stroke = (f"{100 * r['stroke_max']:.3g} cm" if r["stroke_unit"] == "m"
                  else f"{r['stroke_max']:.3g} {r['stroke_unit']}")
        text = (f"{r['label']} {r['pi']['d_max']:.3f} (μ_eq = {r['effective_mass_ratio']:.4f}, "
                f"peak stroke {stroke}")
        if "passive_twin" in r:
            t = r["passive_twin"]
            text += (f"; its passive twin frozen at {t['frozen']:.4g}: {t['pi']['d_max']:.3f}, "
                     f"semi-active gain {100 * r['semi_active_gain']:+.1f} %")
        parts.append(text + ")")
    off = [f"{r['label']} not built — {r['reason']}" for r in rows if r["status"] == "not built"]
    best = ok[0]
    best_passive = next(r for r in ok if not r["semi_active"])
    by_ref = {r["reference"]: r["pi"]["d_max"] for r in ok if r["device"] == best["device"] and r["reference"]}
    gains = [r["semi_active_gain"] * r["passive_twin"]["pi"]["d_max"] for r in ok if "semi_active_gain" in r]
    ref_span = max(by_ref.values()) - min(by_ref.values()) if len(by_ref) > 1 else 0.0
    verdict = (f"the reference moves the {best['device']}'s PI_d,max by {ref_span:.3f}, semi-activity by at most "
               f"{max(gains):.3f}: what the rack or inerter is referenced to decides more than semi-activity does"
               if gains and ref_span > max(gains) else
               f"semi-activity moves PI_d,max by up to {max(gains) if gains else 0.0:.3f}")
    row = (f"Rivals at equal mass M = {mass:g} kg and inertance B = {b:.4g} kg on the paper's start-up, each at "
           "its own optimum: the reference decides more than semi-activity"
           if gains and ref_span > max(gains) else
           f"Rivals at equal mass M = {mass:g} kg and inertance B = {b:.4g} kg on the paper's start-up",
           f"best {best['label']} {best['pi']['d_max']:.3f}, best passive {best_passive['label']} "
           f"{best_passive['pi']['d_max']:.3f}; reference span {ref_span:.3f}, semi-active gain ≤ "
           f"{max(gains) if gains else 0.0:.3f}", "computed")
    return ("**Rivals at equal resources** (`sartmd compare`, notebook `07_rivals`): on the paper's start-up "
            f"(one deterministic run, so no spread), every device at physical mass M = {mass:g} kg (μ_m = "
            f"{mass / cfg.primary.mass:.4f}) and every inerter-like one at the same inertance B = {b:.4g} kg (the "
            "SARTMD's rotating inertia M̄(β_nominal) − M; μ_b = " f"{b / cfg.primary.mass:.4f}), once per reference "
            "(ground, host); passive ones at their H∞ optimum, semi-active ones with the paper's "
            f"{cfg.tuner.kind.upper()} tuner and their own optimal damping at the tuning point, each beside its "
            "passive twin (the same device frozen at its best value and damping). PI_d,max: " + "; ".join(parts) + ". "
            + " ".join(f"{o}." for o in off)
            + f" At these resources the best is {best['label']} ({best['pi']['d_max']:.3f}), the best passive "
              f"{best_passive['label']} ({best_passive['pi']['d_max']:.3f}); {verdict}. Notebook 07 adds a harmonic frequency sweep, off-tuning "
              "robustness, 50 × 50 contour maps of PI_d,max and stroke over r_g × M and β range × M, each device's "
              "Pareto front of PI against mass and stroke, and every device on the roof of notebook 06's frame under "
              "its Kanai–Tajimi ground motion."), row


def render_fields_doc() -> str:
    """``docs/fields.md``: every configuration key (`config.field_reference_markdown`)."""
    from sartmd_sym.config import field_reference_markdown

    return ("<!-- Generated by `make docs` (sartmd_sym/experiments/readme.py). DO NOT EDIT. -->\n"
            "# Configuration fields\n\n"
            "A configuration is TOML in SI units; `sartmd_sym/experiments/paper_case.toml` is the paper's case "
            "with every key documented. `absorber.kind` picks a device, whose own keys come from its module in "
            "`derivations/devices/`. Every key, from its one declaration:\n\n"
            + field_reference_markdown().rstrip("\n") + "\n")


def table_cell(text: str) -> str:
    """``text`` on one line, safe inside a Markdown table cell."""
    return " ".join(text.split()).replace("|", "\\|")


def _replace(text: str, begin: str, end: str, body: str, path: Path) -> str:
    if begin not in text or end not in text:
        raise SystemExit(f"{path}: markers {begin!r} ... {end!r} not found")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{begin}\n{body}\n{end}{tail}"


def _write_if_changed(path: Path, text: str) -> bool:
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return True


def update_docs(path: Path, commands: str) -> bool:
    """What needs no simulation (``make docs``): ``docs/fields.md`` beside the README ``path`` and
    the README's command table ``commands`` (`sartmd_sym.cli.reference.command_table`: the parser
    lives in the layer above). Returns True if anything changed."""
    repo = path.resolve().parent
    changed = _write_if_changed(repo / FIELDS_DOC, render_fields_doc())
    text = path.read_text(encoding="utf-8")
    return _write_if_changed(path, _replace(text, COMMANDS_BEGIN, COMMANDS_END, commands, path)) or changed


FIGURE = Path("notebooks") / "figures" / "reproduction_displacement.png"


def write_figure(repo: Path) -> Path:
    """The README's figure: the paper case's displacements (Fig 12 style), from a fresh run."""
    import shutil
    import tempfile

    from sartmd_sym.experiments.figures import make_figures
    from sartmd_sym.experiments.paper_case import reproduce, tmd_frequency_hz

    rep = reproduce(record=True)
    keep = {k: rep.results[k] for k in ("uncontrolled", "tmd", "sartmd/inertial/excitation",
                                         "sartmd/rack_on_primary/excitation")}
    target = repo / FIGURE
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        paths = make_figures(keep, Path(tmp), tmd_frequency_hz=tmd_frequency_hz())
        src = next(p for p in paths if p.name == "fig_couplings.png")
        shutil.copyfile(src, target)
    return target


def update(path: Path, commands: str) -> bool:
    """Rewrite every generated part (``make readme``): the README's findings table and command
    table (``commands``), ``docs/findings.md``, ``docs/fields.md`` and the README figure. Returns
    True if any text changed."""
    repo = path.resolve().parent
    write_figure(repo)
    computed = compute()
    changed = _write_if_changed(repo / FINDINGS_DOC, render_findings_doc(computed))
    text = path.read_text(encoding="utf-8")
    changed = _write_if_changed(path, _replace(text, BEGIN, END, render_block(computed), path)) or changed
    return update_docs(path, commands) or changed


def current_block(path: Path, begin: str = BEGIN, end: str = END) -> str:
    """The text of ``path`` between the markers ``begin`` and ``end`` (default: the computed block)."""
    text = path.read_text(encoding="utf-8")
    return text.split(begin, 1)[1].split(end, 1)[0].strip("\n")
