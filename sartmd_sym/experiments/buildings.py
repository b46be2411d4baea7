"""A SARTMD on the roof of a 5-storey shear frame under ground motion (issue 10, notebook 06).

The rack of the SARTMD's gear is on the roof (its host, the device as built), on the floor below
(``reference = "floor:4"``) or on the ground (the paper's inertial reading), beside a classical
TMD of the same physical mass. The SARTMD is held at a frozen radius ratio β (fixed tuner), so
the comparison is of what the rack is referenced to, not of a tuning law. Both devices are tuned
by Den Hartog's rule to the frame's first mode seen from the roof (the equivalent SDOF of
``config.equivalent_sdof``): the TMD with its mass, the SARTMD with its effective mass M̄(β).

Excitations: a seeded Kanai–Tajimi sample with a Jennings envelope, and a ``base_record`` read
from a synthetic PEER ``.AT2`` file this module writes (another seeded Kanai–Tajimi sample on a
softer soil, in g) — no downloaded data.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sartmd_sym.config import config_from_dict
from sartmd_sym.experiments.design import den_hartog_tmd

#: The frame: 5 floors of 2 t, storeys of 4 MN/m (f1 ≈ 2.0 Hz), Rayleigh 2 % in modes 1 and 2.
FRAME = {"kind": "shear_frame", "masses": [2000.0] * 5, "stiffnesses": [4.0e6] * 5,
         "damping_ratios": [0.02, 0.02]}
#: The SARTMD: 100 kg (1 % of the frame), gear ratio 2, R1 = 5 cm, frozen at β = 1.
SARTMD = {"kind": "sartmd", "mass": 100.0, "gear_ratio": 2.0, "r1": 0.05, "beta_min": 0.5, "beta_max": 2.0}
BETA = 1.0
KANAI_TAJIMI = {"kind": "kanai_tajimi", "omega_g": 15.6, "zeta_g": 0.6, "s0": 0.01, "seed": 3,
                "envelope": "jennings", "t1": 2.0, "t2": 8.0, "decay": 0.35}
#: The synthetic record's soil (softer: its energy nearer the frame's first mode) and sampling.
RECORD_SOIL = {"omega_g": 9.0, "zeta_g": 0.4, "s0": 0.006, "seed": 11}
RECORD_DT = 0.01
CASES = ("uncontrolled", "TMD", "SARTMD rack on roof", "SARTMD rack on floor 4", "SARTMD rack on ground")
_REFERENCE = {"SARTMD rack on roof": "host", "SARTMD rack on floor 4": "floor:4",
              "SARTMD rack on ground": "ground"}


def write_synthetic_at2(path: Path, duration: float) -> Path:
    """A PEER NGA-style ``.AT2`` file (four header lines, then values in g, five per line) of a
    seeded Kanai–Tajimi sample (``RECORD_SOIL``, Jennings envelope) sampled every ``RECORD_DT``."""
    from sartmd_sym.runtime.excitation import kanai_tajimi_record

    a = kanai_tajimi_record(RECORD_SOIL["omega_g"], RECORD_SOIL["zeta_g"], RECORD_SOIL["s0"],
                            RECORD_SOIL["seed"], 1.0 / RECORD_DT, duration, envelope="jennings",
                            t1=1.5, t2=0.4 * duration, decay=0.4) / 9.80665
    lines = ["PEER NGA STRONG MOTION DATABASE RECORD",
             "SYNTHETIC KANAI-TAJIMI SAMPLE (sartmd_sym.experiments.buildings), NOT A RECORDED EVENT",
             "ACCELERATION TIME SERIES IN UNITS OF G",
             f"NPTS= {a.size}, DT= {RECORD_DT:.4f} SEC"]
    for i in range(0, a.size, 5):
        lines.append("".join(f"{v:15.7E}" for v in a[i:i + 5]))
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


def base_document(excitation: dict, t_end: float, dt: float = 0.005) -> dict:
    """The uncontrolled frame under ``excitation`` for ``t_end`` s (a config document)."""
    return {"structure": dict(FRAME), "absorber": {"kind": "none"}, "excitation": dict(excitation),
            "simulation": {"t_end": t_end, "dt": dt}}


def device_documents(doc: dict) -> dict:
    """Name → config document of every case (``CASES``) on the frame of ``doc``."""
    cfg = config_from_dict(doc)
    roof = cfg.primary  # the first mode as an SDOF at the roof (modal mass, frequency)
    out = {"uncontrolled": doc, "TMD": {**doc, "absorber": den_hartog_tmd(roof.mass, roof.f_n, SARTMD["mass"])}}
    M1 = M2 = SARTMD["mass"] / 2
    mbar = 1.5 * M1 + M2 + M2 * SARTMD["gear_ratio"] ** 2 * BETA**2  # M̄(β) of the SARTMD alone
    dh = den_hartog_tmd(roof.mass, roof.f_n, mbar)
    for name, ref in _REFERENCE.items():
        dev = {**SARTMD, "stiffness": dh["stiffness"], "damping_ratio": dh["damping_ratio"], "reference": ref}
        out[name] = {**doc, "absorber": dev, "tuner": {"kind": "fixed", "beta": BETA},
                     "actuator": {"time_constant": 0.05}}
    return out


def compare(doc: dict, base_dir: Path | None = None) -> dict:
    """Run every case on ``doc``'s frame and excitation: name → {"result", "pi"} (the PIs of the
    roof against the uncontrolled frame under the same ground motion)."""
    from sartmd_sym.runtime.simulate import performance_indices, simulate

    out = {}
    for name, d in device_documents(doc).items():
        res = simulate(config_from_dict(d, base_dir=base_dir), record=False)
        out[name] = {"result": res}
    ref = out["uncontrolled"]["result"]
    for name, case in out.items():
        case["pi"] = performance_indices(case["result"], ref)
    return out


def peaks_table(runs: dict):
    """pandas DataFrames (floors × cases): peak floor displacement (cm), peak absolute floor
    acceleration (m/s²) and peak inter-storey drift (cm)."""
    import pandas as pd

    disp, acc, drift = {}, {}, {}
    for name, case in runs.items():
        fs = case["result"].floor_summary()
        disp[name] = [f["x_max_cm"] for f in fs["floors"]]
        acc[name] = [f["a_max_cm_s2"] / 100.0 for f in fs["floors"]]
        drift[name] = [d["max_cm"] for d in fs["drifts"]]
    index = pd.Index(range(1, len(next(iter(disp.values()))) + 1), name="floor")
    return (pd.DataFrame(disp, index=index), pd.DataFrame(acc, index=index),
            pd.DataFrame(drift, index=index.rename("storey")))


def record_document(directory: Path, t_end: float) -> dict:
    """The uncontrolled frame under the ``base_record`` of a synthetic ``.AT2`` file written to
    ``directory`` (`write_synthetic_at2`), for ``t_end`` s (a config document)."""
    at2 = write_synthetic_at2(Path(directory) / "synthetic.AT2", t_end)
    return base_document({"kind": "base_record", "file": str(at2)}, t_end)


#: The rack's positions from the most to the least still reference (ground, floor below, roof).
RACKS = ("SARTMD rack on ground", "SARTMD rack on floor 4", "SARTMD rack on roof")


def what_it_shows(runs_by_motion: dict) -> str:
    """The sentences of the comparison, from the numbers of ``runs_by_motion`` (motion name →
    `compare`'s runs): each device's roof PI_d,max and largest drift per motion, the ranking by
    PI_d,max, and whether the benefit follows the stillness of the rack's reference (ground,
    floor below, roof) under every motion."""
    parts, ordered = [], True
    for motion, runs in runs_by_motion.items():
        pi = {name: runs[name]["pi"]["d_max"] for name in CASES[1:]}
        drift = {name: max(d["max_cm"] for d in runs[name]["result"].floor_summary()["drifts"]) for name in CASES}
        rank = sorted(pi, key=pi.get)
        parts.append(f"under {motion}, roof PI_d,max " + ", ".join(f"{n} {pi[n]:.3f}" for n in CASES[1:])
                     + "; largest drift " + ", ".join(f"{n} {drift[n]:.3g} cm" for n in CASES)
                     + "; ranked by PI_d,max: " + " < ".join(rank))
        ordered = ordered and pi[RACKS[0]] < pi[RACKS[1]] < pi[RACKS[2]]
    text = "; ".join(parts) + ". "
    if ordered:
        return text + ("Under every motion the benefit follows the stillness of what the rack is on: "
                       "referenced to the ground the rotating inertia acts as a TMD of mass M̄; on the "
                       "roof the device is a TMD of mass m²/M̄ with an inerter across its stroke; on the "
                       "floor below in between, as that floor moves less than the roof.")
    return text + ("The benefit does not follow the stillness of the rack's reference (ground, floor "
                   "below, roof) under every motion here.")


def finding(t_end: float = 20.0) -> str:
    """The README's paragraph: what notebook 06 shows, from fresh runs under the Kanai–Tajimi
    sample and the synthetic ``base_record``."""
    import tempfile

    doc = base_document(KANAI_TAJIMI, t_end)
    with tempfile.TemporaryDirectory() as tmp:
        runs = {"the Kanai–Tajimi sample": compare(doc),
                "the synthetic AT2 record": compare(record_document(Path(tmp), t_end))}
    return ("**Buildings** (notebook `06_buildings`: a 5-storey shear frame, f1 = "
            f"{config_from_dict(doc).primary.f_n:.2f} Hz, a 100 kg SARTMD at frozen β = {BETA:g} on the roof "
            "with its rack on the roof, on floor 4 or on the ground, beside a Den Hartog TMD of the same "
            f"100 kg; {t_end:g} s of a seeded Kanai–Tajimi ground motion and of a `base_record` read from a "
            "synthetic PEER .AT2 file; the notebook plots every floor's peaks and every storey's drift): "
            + what_it_shows(runs))


def uniform_check(n: int = 5) -> float:
    """Largest relative gap between the frame's modal frequencies and the uniform closed form."""
    from sartmd_sym.config import frame_of
    from sartmd_sym.runtime.structure import frame_modes, uniform_frame_frequencies

    cfg = config_from_dict(base_document(KANAI_TAJIMI, 1.0))
    f = np.array([m.frequency_hz for m in frame_modes(frame_of(cfg.structure))])
    closed = uniform_frame_frequencies(n, FRAME["masses"][0], FRAME["stiffnesses"][0])
    return float(np.max(np.abs(f / closed - 1.0)))


__all__ = ["FRAME", "SARTMD", "BETA", "KANAI_TAJIMI", "CASES", "RACKS", "write_synthetic_at2", "base_document",
           "record_document", "device_documents", "compare", "peaks_table", "what_it_shows", "finding",
           "uniform_check", "math"]
