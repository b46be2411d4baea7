"""Every symbol the models use, with its unit: the project's glossary.

Notation follows the paper: M̄ (``Mbar``) effective mass, β = R2/R1 radius ratio, r_g gear ratio
(θ2/θ1), ω_p tuning frequency. All quantities are SI.

Functions of time (``dynamicsymbols``) are generalized coordinates or inputs; plain symbols are
parameters. ``GLOSSARY`` maps each symbol's name to ``(unit, description)``; code generation and the
verification report read units from it, so a symbol missing here cannot be emitted.
"""

from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

t = dynamicsymbols._t

# --- generalized coordinates and angles (functions of time) -------------------------------------
u0, theta0 = dynamicsymbols("u0 theta0")  # rolling cylinder: centre displacement, rotation
u, theta1, theta2 = dynamicsymbols("u theta1 theta2")  # absorber: box displacement, gear, flywheel
x = dynamicsymbols("x")  # primary displacement (absolute)
x_r = dynamicsymbols("x_r")  # a reference floor's displacement (relative to the ground)
y = dynamicsymbols("y")  # absorber box, absolute (= x + u): the coordinate of the reconstructed eqs 20-25

# --- inputs (specified functions of time) -------------------------------------------------------
P = dynamicsymbols("P")  # external force
R2 = dynamicsymbols("R2")  # flywheel radius, set by the umbrella mechanism
beta = dynamicsymbols("beta")  # radius ratio R2/R1 (the paper's form of the same input)
x_g = dynamicsymbols("x_g")  # ground displacement (absolute); the coordinates are relative to it

# --- parameters ---------------------------------------------------------------------------------
pos = dict(positive=True)
M, R, K, C = sp.symbols("M R K C", **pos)  # rolling SDOF; also the SARTMD's total mass M
M1, M2, M_case, R1, r_g = sp.symbols("M1 M2 M_case R1 r_g", **pos)
M_p, K_p, C_p = sp.symbols("M_p K_p C_p", **pos)  # primary structure
m, k, c = sp.symbols("m k c", **pos)  # classical TMD
Mbar, omega_p = sp.symbols("Mbar omega_p", **pos)  # effective mass, tuning frequency
n_s, n_r = sp.symbols("n_s n_r", **pos)  # planetary gearbox: sun and ring tooth counts
w_s, w_c, w_r = sp.symbols("omega_s omega_c omega_r", real=True)  # sun, carrier, ring speeds

GLOSSARY: dict[str, tuple[str, str]] = {
    "t": ("s", "time"),
    "u0": ("m", "centre displacement of the rolling cylinder"),
    "theta0": ("rad", "rotation of the rolling cylinder"),
    "u": ("m", "absorber stroke: box displacement relative to the primary (absolute when alone)"),
    "theta1": ("rad", "rotation of the rolling gear M1"),
    "theta2": ("rad", "rotation of the flywheel M2"),
    "x": ("m", "primary displacement"),
    "x_r": ("m", "displacement of the floor a device's rack or inerter is referenced to"),
    "y": ("m", "absorber box displacement, absolute (y = x + u)"),
    "P": ("N", "external force on the primary (on the device when it stands alone)"),
    "R2": ("m", "flywheel radius R2(t)"),
    "x_g": ("m", "ground displacement"),
    "beta": ("-", "radius ratio β = R2/R1"),
    "M": ("kg", "mass of the rolling cylinder / total physical mass of the SARTMD"),
    "R": ("m", "radius of the rolling cylinder"),
    "K": ("N/m", "absorber (or rolling SDOF) spring stiffness"),
    "C": ("N*s/m", "absorber (or rolling SDOF) damping coefficient"),
    "M1": ("kg", "mass of the rolling gear (solid disk)"),
    "M2": ("kg", "mass of the flywheel (on a rim of radius R2)"),
    "M_case": ("kg", "mass of the box and gearbox casing (translation only)"),
    "R1": ("m", "radius of the rolling gear"),
    "r_g": ("-", "gear ratio θ2/θ1 of the planetary gearbox"),
    "M_p": ("kg", "primary mass"),
    "K_p": ("N/m", "primary stiffness"),
    "C_p": ("N*s/m", "primary damping coefficient"),
    "m": ("kg", "TMD mass"),
    "k": ("N/m", "TMD stiffness"),
    "c": ("N*s/m", "TMD damping coefficient"),
    "Mbar": ("kg", "effective mass M̄ of the SARTMD"),
    "omega_p": ("rad/s", "tuning frequency ω_p"),
    "n_s": ("-", "number of teeth of the sun gear"),
    "n_r": ("-", "number of teeth of the ring gear"),
    "omega_s": ("rad/s", "sun gear speed"),
    "omega_c": ("rad/s", "carrier speed"),
    "omega_r": ("rad/s", "ring gear speed"),
}


def glossary() -> dict[str, tuple[str, str]]:
    """``GLOSSARY`` with the entries every device module declares in its ``SYMBOLS``."""
    from sartmd_sym.derivations import devices

    merged = dict(GLOSSARY)
    for module in devices.modules():
        for name, entry in getattr(module, "SYMBOLS", {}).items():
            if name in merged and merged[name] != entry:
                raise ValueError(f"{module.__name__}: symbol {name!r} is already in the glossary as {merged[name]}")
            merged[name] = entry
    return merged


def unit_of(name: str) -> str:
    """SI unit of a glossary symbol; derivatives of a symbol add ``/s`` per time derivative."""
    base = name
    order = 0
    while base.endswith("_dot"):
        base = base[: -len("_dot")]
        order += 1
    entries = glossary()
    if base not in entries:
        raise KeyError(f"symbol {name!r} has no glossary entry (unit unknown)")
    unit = entries[base][0]
    if order == 0:
        return unit
    suffix = "/s" if order == 1 else f"/s^{order}"
    return f"({unit}){suffix}" if "/" in unit or "*" in unit else f"{unit}{suffix}"
