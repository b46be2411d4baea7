"""Table 3's TMD rows from an integrator independent of the runtime (scipy DOP853)."""

import numpy as np

from sartmd_sym.derivations import paper
from sartmd_sym.experiments import tmd_variants as tv


def test_uncontrolled_primary_reproduces_table3():
    t2 = paper.TABLE2_PRINTED
    c_zeta = 2 * t2["primary_zeta"] * np.sqrt(t2["primary_K"] * t2["primary_M"])
    s = tv.uncontrolled(c_zeta)
    assert abs(s["x_max_cm"] / paper.TABLE3_PRINTED["uncontrolled"]["primary"][0] - 1) < 0.01


def test_printed_tmd_matches_the_absorber_row_but_not_the_primary_row():
    base = tv.variants()[0]
    assert base.label.startswith("TMD as printed") and base.phase == "integral" and not base.tangential
    (row,) = tv.tmd_variants([base])
    assert max(abs(p) for p in row["absorber_pct"].values()) < 1.0  # stroke, 0.64 cm restored
    assert 15 < row["primary_pct"]["x_max_cm"] < 25  # the +20 % the finding is about
    assert row["t_x_max"] < 2.0  # during the ramp
    assert abs(row["primary_after_ramp_pct"]["x_max_cm"]) < 1.0  # the printed 0.084 comes after it


def test_force_phase_variants():
    t = np.array([0.5, 1.0, 3.0])
    p_int = tv.force(t)
    p_wt = tv.force(t, phase="omega_t")
    w = 2 * np.pi * 12.5 * t[:2]
    np.testing.assert_allclose(p_int[:2], 0.1 * 0.2 * w**2 * np.sin(0.5 * w * t[:2]), rtol=1e-12)
    np.testing.assert_allclose(p_wt[:2], 0.1 * 0.2 * w**2 * np.sin(w * t[:2]), rtol=1e-12)
    tang = tv.force(t, tangential=True)
    np.testing.assert_allclose(tang[:2] - p_int[:2],
                               -0.1 * 0.2 * 2 * np.pi * 12.5 * np.cos(0.5 * w * t[:2]), rtol=1e-10, atol=1e-12)
    assert tang[2] == p_int[2]  # no ω̇ after the ramp


def test_finding_names_the_variants():
    rows = tv.tmd_variants(tv.variants()[:2])
    f = tv.finding(rows)
    assert "0.084" in f.text and "2 variants" in f.text
