"""The paper's case study (Tables 2-4) run from the generated equations, beside the printed values.

Cases: ``uncontrolled``, ``tmd`` (5 kg, ζ = 0.5 %), and ``sartmd/<coupling>/<signal>`` for both
couplings × {``excitation``, ``primary_displacement`` (STFT of that signal), ``ideal`` (the true
forcing frequency)}. Every correction made to the printed tables is listed in ``CORRECTIONS`` and
printed with the results; every other number printed is computed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sartmd_sym.config import Config, config_from_dict, paper_case_dict, with_overrides
from sartmd_sym.derivations import paper
from sartmd_sym.runtime.simulate import PI_KEYS, performance_indices, simulate, uncontrolled

#: Table 3 as printed: [x_max, x_rms, v_max, v_rms, a_max, a_rms] in cm, cm/s, cm/s².
TABLE3 = paper.TABLE3_PRINTED
#: Table 4 as printed: PI_d,max, PI_v,max, PI_a,max, PI_d,rms, PI_v,rms, PI_a,rms.
TABLE4 = {"tmd": [0.423, 0.388, 0.361, 0.165, 0.148, 0.135],
          "sartmd": [0.238, 0.226, 0.221, 0.087, 0.081, 0.080]}
COLUMNS = ("x_max_cm", "x_rms_cm", "v_max_cm_s", "v_rms_cm_s", "a_max_cm_s2", "a_rms_cm_s2")
#: The thresholds within which a case is said to reproduce the paper's SARTMD rows (%).
REPRODUCE_PRIMARY_PCT = 25.0
REPRODUCE_ABSORBER_PCT = 10.0

TMD = {"kind": "tmd", "mass": 5.0, "stiffness": 123.37e3, "damping_ratio": 0.005}

CORRECTIONS = (
    "Primary damping: Table 2 prints C = 500 N·s/m beside ζ = 5 %; ζ is used, C = 2ζ√(KM) "
    "= {c_primary:.1f} N·s/m (with C = 500 the uncontrolled x_max would be {x500:.3f} cm against "
    "the printed {x_unc_printed:.3f} cm).",
    "Table 2's unlabelled 0.1 under β is read as R1 = 0.1 m (only β = R2/R1 enters the dynamics).",
    "Absorber damping: the printed 2.65–4.82 N·s/m is not reproducible; C = 2ζ√(K M̄(β_mid)) = "
    "{c_abs:.3f} N·s/m is used (the TMD's is {c_tmd:.3f} N·s/m).",
    "Table 3's absorber columns are the stroke relative to the primary.",
    "Table 3's TMD absorber x_max = 0.064 cm is below its own RMS (0.216 cm): a dropped digit; "
    "the computed value is compared with 0.64 cm as well.",
    "Not given by the paper, chosen here: STFT at {fs:.0f} Hz, Hamming window {window} samples "
    "({window_s:.3f} s), a new estimate every {hop} samples, DFT length {nfft}, band "
    "{band[0]:.0f}–{band[1]:.0f} Hz; actuator lag τ = {tau} s, rate limit {rate} 1/s; RK4 with "
    "dt = {dt} s.",
)


def paper_config() -> Config:
    """The paper's SARTMD case (inertial coupling, STFT of the excitation)."""
    return config_from_dict(paper_case_dict())


def case_configs(base: Config | None = None) -> dict[str, Config]:
    """Every case of the reproduction, by name, derived from ``base`` (default: the paper's)."""
    base = base or paper_config()
    cases = {"uncontrolled": uncontrolled(base),
             "tmd": with_overrides(base, {"absorber": TMD, "tuner": None, "actuator": None})}
    for coupling in ("inertial", "rack_on_primary"):
        for signal in ("excitation", "primary_displacement", "ideal"):
            if signal == "ideal":
                over = {"absorber.coupling": coupling, "tuner": {"kind": "ideal"}}
            else:
                over = {"absorber.coupling": coupling, "tuner.signal": signal}
            cases[f"sartmd/{coupling}/{signal}"] = with_overrides(base, over)
    return cases


def _pct(ours: float, paper: float) -> float:
    return 100.0 * (ours / paper - 1.0)


@dataclass(frozen=True)
class Reproduction:
    """Results of every case, the comparison with the paper and the verdict.

    Attributes
    ----------
    results : dict[str, Result]
        Simulation results by case name.
    pis : dict[str, dict[str, float]]
        Performance indices (eqs 34-39) of every controlled case.
    corrections : tuple[str, ...]
        Each correction applied to the printed tables, with its numbers.
    sensitivity : list[dict]
        Primary x_max / x_rms of the paper case against the STFT window (not given in the paper).
    """

    results: dict
    pis: dict
    corrections: tuple
    sensitivity: list

    def distance(self, name: str) -> dict:
        """Largest |% difference| from the paper's SARTMD rows, primary and absorber."""
        s = self.results[name].summary()
        out = {}
        for block in ("primary", "absorber"):
            diffs = [_pct(s[block][c], p) for c, p in zip(COLUMNS, TABLE3["sartmd"][block])]
            out[block] = max(abs(d) for d in diffs)
        return out

    def verdict(self) -> dict:
        sartmd = [n for n in self.results if n.startswith("sartmd/")]
        dist = {n: self.distance(n) for n in sartmd}
        ok = [n for n in sartmd if dist[n]["primary"] <= REPRODUCE_PRIMARY_PCT
              and dist[n]["absorber"] <= REPRODUCE_ABSORBER_PCT]
        best = min(sartmd, key=lambda n: max(dist[n].values()))
        return {"reproducing": ok, "closest": best, "distance_pct": dist,
                "criterion": f"primary within {REPRODUCE_PRIMARY_PCT:.0f} %, absorber within "
                             f"{REPRODUCE_ABSORBER_PCT:.0f} % of Table 3's SARTMD rows"}

    def as_json(self) -> dict:
        cases = {}
        for name, res in self.results.items():
            entry = dict(res.summary())
            if name != "uncontrolled":
                entry["pi"] = self.pis[name]
            if res.actuator is not None:
                entry["actuator"] = dict(res.actuator)
            cases[name] = entry
        paper = {
            "table3": {k: {b: dict(zip(COLUMNS, v)) for b, v in rows.items()} for k, rows in TABLE3.items()},
            "table4": {k: dict(zip(PI_KEYS, v)) for k, v in TABLE4.items()},
        }
        return {"cases": cases, "paper": paper, "corrections": list(self.corrections),
                "verdict": self.verdict(), "stft_window_sensitivity": self.sensitivity}


def reproduce(record: bool = False, base: Config | None = None) -> Reproduction:
    """Run every case built from ``base`` (default: the paper's case); histories are kept when
    ``record``."""
    base = base or paper_config()
    configs = case_configs(base)
    results = {name: simulate(cfg, record=record) for name, cfg in configs.items()}
    ref = results["uncontrolled"]
    pis = {n: performance_indices(r, ref) for n, r in results.items() if n != "uncontrolled"}
    c500 = with_overrides(configs["uncontrolled"], {"primary.damping": 500.0})
    x500 = 100.0 * simulate(c500, record=False).stats["x_max"]
    tun, act, sim = base.tuner, base.actuator, base.simulation
    values = dict(
        c_primary=base.primary.c, x500=x500, x_unc_printed=TABLE3["uncontrolled"]["primary"][0],
        c_abs=base.absorber.c, c_tmd=configs["tmd"].absorber.c, fs=tun.sample_rate,
        window=tun.window, window_s=tun.window / tun.sample_rate, hop=tun.hop,
        nfft=tun.nfft or tun.window, band=tun.band, tau=act.time_constant,
        rate=act.beta_rate_max, dt=sim.dt)
    corrections = tuple(c.format(**values) for c in CORRECTIONS)
    sensitivity = []
    for window in (64, 96, 128, 192, 256):
        r = simulate(with_overrides(base, {"tuner.window": window}), record=False)
        s = r.summary()["primary"]
        sensitivity.append({"window": window, "window_s": window / tun.sample_rate,
                            "x_max_cm": s["x_max_cm"], "x_rms_cm": s["x_rms_cm"],
                            "x_max_vs_paper_pct": _pct(s["x_max_cm"], TABLE3["sartmd"]["primary"][0])})
    return Reproduction(results, pis, corrections, sensitivity)


def format_report(rep: Reproduction) -> str:
    """Tables 3 and 4 of the reproduction ``rep`` with the paper's values and the % difference,
    then the verdict and the STFT-window sensitivity (terminal text)."""
    lines = ["Corrections and choices:"]
    lines += [f"  - {c}" for c in rep.corrections]
    head = f"{'case':<44} {'row':<9}" + "".join(f"{c + ' ours|paper|diff':>29}" for c in COLUMNS)
    lines += ["", "Table 3 — ours | paper | difference", head]
    paper_key = {"uncontrolled": "uncontrolled", "tmd": "tmd"}
    for name, res in rep.results.items():
        s = res.summary()
        key = paper_key.get(name, "sartmd")
        for block in ("primary", "absorber"):
            if block not in TABLE3[key]:
                continue
            cells = []
            for c, p in zip(COLUMNS, TABLE3[key][block]):
                cells.append(f"{s[block][c]:9.4g} {p:9.4g} {_pct(s[block][c], p):+7.1f}%")
            lines.append(f"{name:<44} {block:<9}" + "".join(f"{c:>29}" for c in cells))
    tmd_x = rep.results["tmd"].summary()["absorber"]["x_max_cm"]
    lines.append(f"  (TMD absorber x_max against the corrected 0.64 cm: {_pct(tmd_x, 0.64):+.1f} %)")
    lines += ["", "Table 4 — performance indices: ours | paper | difference",
              f"{'case':<44}" + "".join(f"{k + ' ours|paper|diff':>26}" for k in PI_KEYS)]
    for name, pi in rep.pis.items():
        key = "tmd" if name == "tmd" else "sartmd"
        cells = [f"{pi[k]:7.3f} {p:7.3f} {_pct(pi[k], p):+7.1f}%" for k, p in zip(PI_KEYS, TABLE4[key])]
        lines.append(f"{name:<44}" + "".join(f"{c:>26}" for c in cells))
    lines += ["", "Actuator budget of the radius R2 (F = dU/dR2 - dT/dR2 from the energies, P = F dR2/dt; "
              "energy = integral of |P| dt, no regeneration; net = integral of P dt):"]
    for name, res in rep.results.items():
        b = res.actuator
        if b is not None:
            lines.append(f"  {name:<44} peak |F| {b['peak_force_N']:9.4g} N, peak |P| {b['peak_power_W']:9.4g} W, "
                         f"energy {b['energy_J']:9.4g} J, net {b['net_energy_J']:+9.4g} J")
    v = rep.verdict()
    lines += ["", f"Verdict ({v['criterion']}):"]
    if v["reproducing"]:
        lines.append("  reproduces the paper: " + ", ".join(v["reproducing"]))
    else:
        lines.append(f"  no case reproduces the paper; closest: {v['closest']}")
    for name, d in v["distance_pct"].items():
        lines.append(f"  {name:<44} primary up to {d['primary']:6.1f} %, absorber up to "
                     f"{d['absorber']:6.1f} % from Table 3")
    lines += ["", "STFT window (not given in the paper) vs the paper case's primary x_max:"]
    for row in rep.sensitivity:
        lines.append(f"  window {row['window']:4d} ({row['window_s']:.3f} s): x_max = "
                     f"{row['x_max_cm']:.4f} cm ({row['x_max_vs_paper_pct']:+.1f} % vs paper), "
                     f"x_rms = {row['x_rms_cm']:.4f} cm")
    return "\n".join(lines)


def tmd_frequency_hz() -> float:
    """The paper's TMD tuning frequency √(k/m)/2π (Hz)."""
    return math.sqrt(TMD["stiffness"] / TMD["mass"]) / (2 * math.pi)


#: The radial terms for the comparison: the rim masses' ½ M2 Ṙ2² and a 0.5 kg ring at λ = 1.
RADIAL_OPTIONS = {"absorber.radial_inertia": True, "absorber.ring_mass": 0.5, "absorber.link_ratio": 1.0}


def radial_inertia_effect(base: Config | None = None) -> dict:
    """The ``base`` case (default the paper's) with and without what T leaves out (``RADIAL_OPTIONS``): the largest
    relative change of any response statistic, and the actuator's budget of both runs."""
    base = base or paper_config()
    off = simulate(base, record=False)
    on = simulate(with_overrides(base, RADIAL_OPTIONS), record=False)
    change = max(abs(on.stats[k] - v) / abs(v) for k, v in off.stats.items() if v != 0.0)
    return {"options": dict(RADIAL_OPTIONS), "max_response_change": change,
            "actuator_off": off.actuator, "actuator_on": on.actuator}
