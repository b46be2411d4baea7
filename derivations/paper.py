"""The paper's hand equations, typed as ``../shared/paper/reconstruction.md`` rebuilds them.

The paper prints its equations as images; every equation here is the project's reconstruction
from the text around it. Eqs 20-25 (the 2-DOF system of Section 5) are the least certain:
``PAPER_2DOF`` is the *reconstructed reading of eqs 20-25*, not a transcription.

These are the claims under test: :mod:`sartmd_sym.symbolic.verification` compares each one with
what Lagrange's equations give from the energies in :mod:`derivations.energies`. Nothing here is
used to simulate the device unless a user asks for the paper's own equations explicitly.

Each name carries its equation number. β(t) = R2(t)/R1 is a function of time, so β̇ appears
wherever the paper writes it. The "special case" of eqs 12-15 is M1 = M2 = M/2, M_case = 0.
"""

from __future__ import annotations

import sympy as sp

from sartmd_sym.derivations.symbols import (
    C, C_p, K, K_p, M, M1, M2, M_case, M_p, Mbar, P, R1, R2, beta, n_r, n_s, omega_p, r_g, t, u,
    u0, w_c, w_r, w_s, x, y,
)

quarter5 = sp.Rational(5, 4)
half = sp.Rational(1, 2)
beta_dot = beta.diff(t)

#: The special case the paper uses from eq 12 on.
SPECIAL_CASE = {M1: M / 2, M2: M / 2, M_case: 0}

# Section 2: rolling SDOF ------------------------------------------------------------------------
EQ6 = sp.Eq(sp.Rational(3, 2) * M * u0.diff(t, 2) + C * u0.diff(t) + K * u0, P)
EQ7_OMEGA_N = sp.sqrt(2 * K / (3 * M))

# Section 3.1: the SARTMD alone ------------------------------------------------------------------
EQ11 = sp.Eq(
    (sp.Rational(3, 2) * M1 + M2 + M_case + M2 * r_g**2 * R2**2 / R1**2) * u.diff(t, 2)
    + (C + 2 * M2 * r_g**2 * R2 * R2.diff(t) / R1**2) * u.diff(t) + K * u,
    P,
)
EQ13_MBAR = M * (quarter5 + r_g**2 * beta**2 / 2)
EQ14_CBAR = C + M * r_g**2 * beta * beta_dot
EQ12 = sp.Eq(EQ13_MBAR * u.diff(t, 2) + EQ14_CBAR * u.diff(t) + K * u, P)
EQ15_OMEGA_N = sp.sqrt(K / EQ13_MBAR)

# Section 3.2: planetary gearbox -----------------------------------------------------------------
EQ16_WILLIS = sp.Eq((w_s - w_c) / (w_r - w_c), -n_r / n_s)
#: Table 1 as printed: fixed member, driver, driven, and the printed range of r_g.
TABLE1 = {
    "A": {"fixed": "ring", "driver": "sun", "driven": "carrier", "range": (2, sp.oo)},
    "B": {"fixed": "carrier", "driver": "sun", "driven": "ring", "range": (-sp.oo, -1)},
    "C": {"fixed": "sun", "driver": "ring", "driven": "carrier", "range": (1, 2)},
    "D": {"fixed": None, "driver": "any", "driven": "any", "range": (1, 1)},
}
#: eq 17 as the text defines it: r_g = ω_driven / ω_driver.
EQ17_CONVENTION = "driven/driver"

# Section 4: parametric study --------------------------------------------------------------------
EQ18_PHI = 1 / (quarter5 + r_g**2 * beta**2 / 2)
EQ19_OMEGA_ND = 1 / sp.sqrt(quarter5 + r_g**2 * beta**2 / 2)

# Section 6: tuning law --------------------------------------------------------------------------
EQ31_MBAR = K / omega_p**2
EQ32_BETA = sp.sqrt(2 * (Mbar / M - quarter5)) / r_g

# Section 5: the reconstructed reading of eqs 20-25 (the images are not in the text): an
# equivalent TMD of mass M̄(t) in absolute coordinates (x primary, y absorber), with C̄(t) the
# dashpot between them ("M(t) and C(t) are calculated from equations (13) and (14)").
PAPER_2DOF = (
    sp.Eq(M_p * x.diff(t, 2) + (C_p + EQ14_CBAR) * x.diff(t) - EQ14_CBAR * y.diff(t)
          + (K_p + K) * x - K * y, P),
    sp.Eq(EQ13_MBAR * y.diff(t, 2) - EQ14_CBAR * x.diff(t) + EQ14_CBAR * y.diff(t) - K * x + K * y,
          0),
)
#: The coordinate each equation of ``PAPER_2DOF`` is written for (the x row, then the y row).
PAPER_2DOF_Q = (x, y)
#: The reading's coordinates in terms of the toolkit's: y = x + u.
PAPER_2DOF_COORDINATES = {y: x + u}

#: Table 2 as printed (the numbers the derived expressions are compared with; SI units).
TABLE2_PRINTED = {
    "primary_M": 100.0, "primary_K": 2467.42e3, "primary_C": 500.0, "primary_zeta": 0.05,
    "tmd_M": 5.0, "tmd_K": 123.37e3, "tmd_C": 7.85, "tmd_zeta": 0.005,
    "sartmd_M": 1.54, "sartmd_K": 123.37e3, "sartmd_C": (2.65, 4.82), "sartmd_zeta": 0.005,
    "r_g": 4, "beta": (0.3, 0.7), "unlabelled": 0.1, "Mbar": (3.03, 7.95), "fn": (19.82, 32.11),
}

#: Table 3 as printed, the rows the TMD check needs: [x_max, x_rms, v_max, v_rms, a_max, a_rms]
#: in cm, cm/s, cm/s² (the absorber columns are the stroke relative to the primary).
TABLE3_PRINTED = {
    "uncontrolled": {"primary": [0.199, 0.098, 31.186, 15.419, 4937.375, 2437.001]},
    "tmd": {"primary": [0.084, 0.016, 12.109, 2.277, 1784.425, 328.723],
            "absorber": [0.064, 0.216, 96.401, 33.391, 14647.496, 5182.748]},
    "sartmd": {"primary": [0.047, 0.009, 7.048, 1.246, 1092.828, 194.315],
               "absorber": [0.466, 0.203, 73.393, 31.710, 11603.552, 4959.005]},
}
#: Table 2's excitation (eqs 27-28): unbalance m_t (kg), eccentricity r_t (m), ramp α_t (Hz/s),
#: final frequency (Hz), ramp duration t_acc (s); Section 6 simulates 4 s.
EXCITATION_PRINTED = {"m_t": 0.1, "r_t": 0.2, "alpha_t": 12.5, "f_max": 25.0, "t_acc": 2.0,
                      "t_end": 4.0}
