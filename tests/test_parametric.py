"""Section 4's curves from the derived expressions."""

import numpy as np
import pytest

from sartmd_sym.experiments.parametric import frequency_curves, mass_ratio_curves


def test_fig5_mass_ratio_from_the_derivation():
    df = mass_ratio_curves(gear_ratios=(2, 4), betas=[0.3, 0.5, 0.7])
    phi = df.set_index(["r_g", "beta"])["phi"]
    assert phi[(4.0, 0.5)] == pytest.approx(1 / 3.25, rel=1e-14)  # the paper's "about 30 %"
    expected = 1 / (1.25 + df["r_g"] ** 2 * df["beta"] ** 2 / 2)
    np.testing.assert_allclose(df["phi"], expected, rtol=1e-14)
    assert (np.diff(phi.loc[4.0].to_numpy()) < 0).all()  # more β, less mass needed


def test_fig6_frequency_is_sqrt_of_phi():
    f = frequency_curves(gear_ratios=(3,), betas=np.linspace(0.1, 1.5, 15))
    phi = mass_ratio_curves(gear_ratios=(3,), betas=np.linspace(0.1, 1.5, 15))["phi"]
    np.testing.assert_allclose(f["omega_nd"] ** 2, phi, rtol=1e-14)
    slope = -np.gradient(f["omega_nd"], f["beta"])
    beta_star = f["beta"][int(np.argmax(slope))]
    assert beta_star == pytest.approx(np.sqrt(5) / (2 * 3), abs=0.1)
