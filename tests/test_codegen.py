"""Generated Numba modules: against lambdify, closed forms, power balance, reproducibility."""

import importlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from sartmd_sym.codegen.numba_module import CodegenError, module_source
from sartmd_sym.codegen.writer import default_dir, render_all, stale_files, write_all
from sartmd_sym.derivations import energies
from sartmd_sym.symbolic.lagrange import derive
from sartmd_sym.symbolic.verification import plain

MODELS = ["rolling_sdof", "sartmd", "primary_sdof", "tmd_2dof", "sartmd_2dof_rack_on_primary",
          "sartmd_2dof_inertial"]


def gen(name):
    return importlib.import_module(f"sartmd_sym.generated.{name}")


def _random_args(mod, rng):
    x = rng.standard_normal(len(mod.STATES))
    u = rng.standard_normal(len(mod.INPUTS))
    p = np.exp(rng.uniform(np.log(0.2), np.log(5.0), len(mod.PARAMS)))
    if "R2" in mod.INPUTS:
        u[mod.INPUTS.index("R2")] = rng.uniform(0.01, 0.2)
    return x, u, p


def _lambdified(derived_model, mod):
    """lambdify M and F of the same derivation, arguments in the generated order."""
    n = len(derived_model.q)
    names = list(mod.STATES) + list(mod.INPUTS) + list(mod.PARAMS)
    Mp = plain(derived_model.mass_matrix)
    Fp = plain(derived_model.forcing)
    syms = {s.name: s for s in Mp.free_symbols | Fp.free_symbols}
    args = [syms.get(nm, sp.Symbol(nm)) for nm in names]
    fM = sp.lambdify(args, Mp, "numpy")
    fF = sp.lambdify(args, Fp, "numpy")
    return n, fM, fF


@pytest.mark.parametrize("name", MODELS)
def test_rhs_matches_lambdify_of_mass_matrix_and_forcing(derived, name, rng):
    mod = gen(name)
    n, fM, fF = _lambdified(derived[name], mod)
    for _ in range(50):
        x, u, p = _random_args(mod, rng)
        vals = list(x) + list(u) + list(p)
        Mn = np.array(fM(*vals), dtype=float)
        Fn = np.array(fF(*vals), dtype=float).reshape(n)
        acc = np.linalg.solve(Mn, Fn)
        out = mod.rhs(0.0, x, u, p)
        np.testing.assert_allclose(out[:n], x[n:], rtol=0, atol=0)
        np.testing.assert_allclose(out[n:], acc, rtol=1e-12, atol=1e-12 * np.abs(acc).max())
        np.testing.assert_allclose(mod.mass_matrix(0.0, x, u, p), Mn, rtol=1e-13)
        np.testing.assert_allclose(mod.forcing(0.0, x, u, p), Fn, rtol=1e-12,
                                   atol=1e-13 * np.abs(Fn).max())
        buf = np.empty(2 * n)
        assert mod.rhs_out(0.0, x, u, p, buf) is buf
        np.testing.assert_array_equal(buf, out)


def test_rolling_sdof_free_vibration_has_eq7_frequency():
    mod = gen("rolling_sdof")
    M, R, K = 2.0, 0.1, 800.0
    p = np.array([M, R, K, 0.0])
    u = np.zeros(1)
    sol = solve_ivp(lambda t, x: mod.rhs(t, x, u, p), (0, 5), [0.01, 0.0], method="DOP853",
                    rtol=1e-11, atol=1e-14, dense_output=True)
    tt = np.linspace(0, 5, 200001)
    xs = sol.sol(tt)[0]
    up = np.where((xs[:-1] < 0) & (xs[1:] >= 0))[0]
    tc = tt[up] - xs[up] * (tt[up + 1] - tt[up]) / (xs[up + 1] - xs[up])
    omega = 2 * np.pi / np.mean(np.diff(tc))
    assert omega == pytest.approx(np.sqrt(2 * K / (3 * M)), rel=1e-6)
    assert abs(omega - np.sqrt(K / M)) > 0.1  # not the translational frequency


def _energy_closure(mod, p, R0, Ramp, Om, x0, t_end=1.0, P_amp=0.0, P_om=0.0):
    """Integrate the state and ∫ΣP dt; return max |E − E0 − W| / max E along the motion."""
    n = len(mod.STATES)

    def inputs(t):
        return np.array([P_amp * np.sin(P_om * t), R0 * (1 + Ramp * np.sin(Om * t)),
                         R0 * Ramp * Om * np.cos(Om * t),
                         -R0 * Ramp * Om**2 * np.sin(Om * t), 0.0, 0.0])[: len(mod.INPUTS)]  # x_g, x_g'' = 0

    def f(t, z):
        u = inputs(t)
        x = z[:n]
        w = mod.power_external(t, x, u, p) + mod.power_dissipation(t, x, u, p) + \
            mod.power_actuator(t, x, u, p)
        return np.append(mod.rhs(t, x, u, p), w)

    sol = solve_ivp(f, (0, t_end), np.append(x0, 0.0), method="DOP853", rtol=1e-12, atol=1e-14,
                    dense_output=True)
    E = []
    for tk in np.linspace(0, t_end, 400):
        z = sol.sol(tk)
        u = inputs(tk)
        E.append(mod.kinetic_energy(tk, z[:n], u, p) + mod.potential_energy(tk, z[:n], u, p) - z[n])
    E = np.array(E)
    scale = max(abs(E[0]), 1e-30)
    act = [abs(mod.power_actuator(tk, sol.sol(tk)[:n], inputs(tk), p)) for tk in np.linspace(0, t_end, 50)]
    return float(np.max(np.abs(E - E[0])) / scale), max(act)


@pytest.mark.parametrize("name", ["sartmd", "sartmd_2dof_inertial", "sartmd_2dof_rack_on_primary"])
def test_power_balance_closes_with_moving_radius(name):
    mod = gen(name)
    if name == "sartmd":
        p = np.array([0.77, 0.77, 0.0, 0.1, 4.0, 123370.0, 7.86, 1.0, 0.3, 0.5])  # radial terms on
        x0 = [0.005, 0.0]
    else:
        p = np.array([100.0, 2467420.0, 1570.8, 0.77, 0.77, 0.0, 0.1, 4.0, 123370.0, 7.86, 1.0, 0.3, 0.5])
        x0 = [0.001, 0.004, 0.0, 0.0]
    err, act = _energy_closure(mod, p, R0=0.05, Ramp=0.4, Om=2 * np.pi * 3, x0=x0, t_end=0.5,
                               P_amp=200.0, P_om=2 * np.pi * 25)
    assert act > 1e-3  # the actuator really exchanges power along this motion
    assert err < 1e-8


def test_paper_equations_violate_the_power_balance(derived):
    """The same closure test, run on the reconstructed reading of eqs 20-25, fails: the test can fail."""
    from sartmd_sym.derivations import paper
    from sartmd_sym.symbolic.verification import Equations, hand_accelerations

    eqs = Equations.from_derived(derived["sartmd_2dof_inertial"], paper.SPECIAL_CASE)
    qdd, _, _ = hand_accelerations(list(paper.PAPER_2DOF), eqs.q, paper.PAPER_2DOF_COORDINATES)
    qdd_p = plain(qdd)
    syms = {s.name: s for s in qdd_p.free_symbols}
    order = ["x", "u", "x_dot", "u_dot", "P", "R2", "R2_dot", "M_p", "K_p", "C_p", "M", "R1",
             "r_g", "K", "C"]
    f = sp.lambdify([syms.get(nm, sp.Symbol(nm)) for nm in order], qdd_p, "numpy")
    mod = gen("sartmd_2dof_inertial")
    params_paper = [100.0, 2467420.0, 1570.8, 1.54, 0.1, 4.0, 123370.0, 0.0]
    p = np.array([100.0, 2467420.0, 1570.8, 0.77, 0.77, 0.0, 0.1, 4.0, 123370.0, 0.0, 0.0, 0.0, 1.0])

    class Paper:
        STATES, INPUTS = mod.STATES, mod.INPUTS
        kinetic_energy, potential_energy = mod.kinetic_energy, mod.potential_energy
        power_external, power_dissipation = mod.power_external, mod.power_dissipation
        power_actuator = mod.power_actuator

        @staticmethod
        def rhs(t, x, u, p_):
            a = np.asarray(f(*x, *u[:3], *params_paper), dtype=float).ravel()  # the paper has no R2_dot_dot
            return np.concatenate([x[2:], a])

    err_paper, _ = _energy_closure(Paper, p, 0.05, 0.4, 2 * np.pi * 3, [0.001, 0.004, 0.0, 0.0], 0.5)
    err_ours, _ = _energy_closure(mod, p, 0.05, 0.4, 2 * np.pi * 3, [0.001, 0.004, 0.0, 0.0], 0.5)
    assert err_ours < 1e-8
    assert err_paper > 1e-3


def test_generated_dir_is_up_to_date_and_reproducible(tmp_path):
    files = render_all()
    assert stale_files(default_dir(), files) == [], "generated/ is stale: run `make derive`"
    write_all(tmp_path, files)
    for name in files:
        assert (tmp_path / name).read_bytes() == (default_dir() / name).read_bytes()


def test_regeneration_is_byte_identical_under_another_hash_seed(tmp_path):
    env = dict(os.environ, PYTHONHASHSEED="987")
    subprocess.run([sys.executable, "-m", "sartmd_sym.cli", "derive", "--out", str(tmp_path)],
                   check=True, env=env, capture_output=True)
    for path in default_dir().glob("*"):
        if path.suffix in (".py", ".md"):
            assert (tmp_path / path.name).read_bytes() == path.read_bytes(), path.name


def test_derive_check_names_the_stale_file(tmp_path, capsys):
    from sartmd_sym.cli import main

    write_all(tmp_path, render_all())
    assert main(["derive", "--check", "--out", str(tmp_path)]) == 0
    target = tmp_path / "tmd_2dof.py"
    target.write_text(target.read_text() + "# edited by hand\n")
    capsys.readouterr()
    assert main(["derive", "--check", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "tmd_2dof.py" in err and "sartmd.py" not in err


def test_codegen_refuses_an_unmapped_symbol():
    model = energies.primary_sdof()
    stray = sp.Symbol("k_extra", positive=True)
    bad = type(model)(**{**model.__dict__, "U": model.U + stray * model.q[0] ** 2 / 2})
    with pytest.raises(CodegenError, match="k_extra"):
        module_source(derive(bad))


@pytest.mark.parametrize("name", MODELS)
def test_generated_header_and_documented_layout(name):
    mod = gen(name)
    text = Path(mod.__file__).read_text()
    lines = text.splitlines()
    assert lines[0].startswith("# Generated by `make derive`") and "DO NOT EDIT" in lines[0]
    assert lines[1] == f"# sha256: {mod.SHA256}" and len(mod.SHA256) == 64
    assert lines[2] == f"# sympy {sp.__version__}"
    for names, units in ((mod.STATES, mod.STATE_UNITS), (mod.INPUTS, mod.INPUT_UNITS),
                         (mod.PARAMS, mod.PARAM_UNITS)):
        assert len(names) == len(units)
        for i, (nm, un) in enumerate(zip(names, units)):
            assert f"[{i}] {nm}" in mod.__doc__ and un in mod.__doc__
