"""Energies → Lagrange: structure of the derived equations and the energy balance."""

import dataclasses

import pytest
import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

from sartmd_sym.derivations import energies, paper
from sartmd_sym.derivations.symbols import M1, M2, R1, R2, C, r_g, u
from sartmd_sym.symbolic.lagrange import actuator_power, derive

t = dynamicsymbols._t


def test_r2_rate_comes_from_the_derivation(derived):
    model = energies.sartmd()
    # the model's energies never mention Ṙ2 (the radial terms off) ...
    from sartmd_sym.derivations.devices.sartmd import iota_rad, m_ring

    assert not model.T.subs({iota_rad: 0, m_ring: 0}).has(R2.diff(t))
    # ... but the equation of motion does, with exactly dM̄/dt as coefficient of u̇
    d = derived["sartmd"]
    coeff = -sp.diff(d.forcing[0], u.diff(t))
    assert sp.simplify(coeff - C - sp.diff(d.mass_matrix[0, 0], t)) == 0
    assert sp.simplify(coeff - (C + 2 * M2 * r_g**2 * R2 * R2.diff(t) / R1**2)) == 0
    assert R2.diff(t) in d.inputs


def test_actuator_power_is_minus_partial_t_of_T(derived):
    d = derived["sartmd"]
    J2 = M2 * R2**2
    theta2_dot = r_g * u.diff(t) / R1
    expected = -sp.Rational(1, 2) * sp.diff(J2, t) * theta2_dot**2
    from sartmd_sym.derivations.devices.sartmd import iota_rad, lambda_link, m_ring

    # the actuator also accelerates the radial inertia, ½ M_rad Ṙ2², M_rad = ι M2 + m_ring/λ²
    radial = (iota_rad * M2 + m_ring / lambda_link**2) * R2.diff(t) * R2.diff(t, 2)
    assert sp.simplify(d.P_act - expected - radial) == 0
    assert actuator_power(d.T, ()) == 0


@pytest.mark.parametrize("name", ["sartmd", "sartmd_2dof_inertial", "sartmd_2dof_rack_on_primary"])
def test_energy_balance_identity_closes_and_can_fail(derived, name):
    d = derived[name]
    assert sp.simplify(d.energy_balance_identity()) == 0
    # dropping the actuator power breaks the balance: the identity is a real check
    broken = dataclasses.replace(d, P_act=sp.S.Zero)
    assert sp.simplify(broken.energy_balance_identity()) != 0


def test_derive_refuses_a_model_whose_balance_does_not_close(monkeypatch):
    import sartmd_sym.symbolic.lagrange as lagrange

    monkeypatch.setattr(lagrange, "actuator_power", lambda T, specified, U=sp.S.Zero: sp.S.Zero)
    with pytest.raises(RuntimeError, match="energy balance does not close"):
        lagrange.derive(energies.sartmd())
    derive(energies.rolling_sdof())  # no specified inertia: P_act = 0 is right there


def test_special_case_gives_eq13_effective_mass(derived):
    m = derived["sartmd"].mass_matrix[0, 0].subs(paper.SPECIAL_CASE)
    M = sp.Symbol("M", positive=True)
    beta = sp.Symbol("beta", positive=True)
    assert sp.simplify(m.subs(R2, beta * R1) - M * (sp.Rational(5, 4) + r_g**2 * beta**2 / 2)) == 0


def test_couplings_differ_in_the_primary_row(derived):
    rack = derived["sartmd_2dof_rack_on_primary"].mass_matrix
    inertial = derived["sartmd_2dof_inertial"].mass_matrix
    assert rack[0, 1] == M1 + M2 + sp.Symbol("M_case", positive=True)  # translating mass only
    assert sp.simplify(inertial[0, 1] - inertial[1, 1]) == 0  # the full M̄
    assert sp.simplify(rack[1, 1] - inertial[1, 1]) == 0  # same absorber inertia
