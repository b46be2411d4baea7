"""Linear analysis at fixed β: state space from the generated equations, receptances, modes.

The references here are written by hand (closed-form 2-DOF receptances, Den Hartog's fixed
points, the eigenvalues of a 2x2 M⁻¹K), never taken from the code under test.
"""

import math

import numpy as np
import pytest

from sartmd_sym import generated
from sartmd_sym.config import config_from_dict, paper_case_dict, with_overrides
from sartmd_sym.runtime.linear import Mode, StateSpace, default_tunable, frf, modes, state_space
from helpers import mbar_of, paper_dict

MP, FP = 100.0, 25.0
WP = 2 * math.pi * FP
KP = MP * WP ** 2


def paper():
    """The paper's case with the primary's stiffness M_p ω_p² exactly (Table 2 prints 2467.42 kN/m)."""
    return config_from_dict(paper_dict({"primary.stiffness": KP}))


def tmd_config(mass, stiffness, *, zeta=None, damping=None, primary_zeta=0.05):
    ab = {"kind": "tmd", "mass": mass, "stiffness": stiffness}
    if damping is not None:
        ab["damping"] = damping
    else:
        ab["damping_ratio"] = zeta
    return with_overrides(paper(), {"primary.damping_ratio": primary_zeta,
                                    "absorber": ab, "tuner": None, "actuator": None})


def closed_form_tmd(f_hz, mp, kp, cp, m, k, c):
    """x/P and u/P (u = y - x) of a primary with a TMD, from the absolute-coordinate impedances."""
    w = 2 * np.pi * np.asarray(f_hz)
    z11 = kp + k - mp * w ** 2 + 1j * w * (cp + c)
    z12 = -(k + 1j * w * c)
    z22 = k - m * w ** 2 + 1j * w * c
    det = z11 * z22 - z12 ** 2
    x = z22 / det
    y = -z12 / det
    return x, y - x


def local_maxima(values):
    i = np.where((values[1:-1] > values[:-2]) & (values[1:-1] >= values[2:]))[0] + 1
    return values[i]


def test_state_space_structure_and_input_matrix():
    cfg = paper()
    ss = state_space(cfg)
    assert isinstance(ss, StateSpace)
    assert ss.model == "sartmd_2dof_inertial" and ss.states == ("x", "u", "x_dot", "u_dot")
    assert ss.A.shape == (4, 4) and ss.B.shape == (4, 1) and ss.n == 2
    np.testing.assert_array_equal(ss.A[:2], np.hstack([np.zeros((2, 2)), np.eye(2)]))
    # B = [0; M⁻¹ e_x] with M the generated mass matrix at the same β
    module = generated.sartmd_2dof_inertial
    from sartmd_sym.runtime.simulate import frozen_inputs, model_params

    p = model_params(cfg, module)
    mm = module.mass_matrix(0.0, np.zeros(4), frozen_inputs(module, p, 0.5), p)
    np.testing.assert_allclose(ss.B[2:, 0], np.linalg.solve(mm, [1.0, 0.0]), rtol=1e-12)
    np.testing.assert_array_equal(ss.B[:2, 0], 0.0)
    with pytest.raises(ValueError):
        ss.A[0, 0] = 1.0  # read-only


def test_default_tunable_is_fixed_tuner_else_mid_range():
    cfg = paper()
    assert default_tunable(cfg) == pytest.approx(0.5) and state_space(cfg).tunable == pytest.approx(0.5)
    fixed = with_overrides(cfg, {"tuner": {"kind": "fixed", "beta": 0.42}})
    assert state_space(fixed).tunable == pytest.approx(0.42)
    assert state_space(fixed, tunable=0.6).tunable == pytest.approx(0.6)
    tmd = tmd_config(5.0, 123.37e3, zeta=0.005)
    assert default_tunable(tmd) is None and state_space(tmd).tunable is None


@pytest.mark.parametrize("beta", [0.1, 0.9, float("nan")])
def test_beta_outside_the_device_range_is_refused(beta):
    with pytest.raises(ValueError, match="beta"):
        state_space(paper(), tunable=beta)


def test_beta_for_a_model_without_flywheel_is_refused():
    with pytest.raises(ValueError, match="tunable device only"):
        state_space(tmd_config(5.0, 123.37e3, zeta=0.005), tunable=0.5)


def test_tmd_frf_matches_the_closed_form_receptance():
    m, k, zeta = 5.0, 123.37e3, 0.02
    cfg = tmd_config(m, k, zeta=zeta)
    c, cp = cfg.absorber.c, cfg.primary.c
    f = np.linspace(0.0, 60.0, 1201)
    h = frf(state_space(cfg), f)
    x, u = closed_form_tmd(f, MP, KP, cp, m, k, c)
    np.testing.assert_allclose(h["x"], x, rtol=1e-10, atol=0)
    np.testing.assert_allclose(h["u"], u, rtol=1e-10, atol=1e-12 * np.max(np.abs(u)))
    assert h["x"][0] == pytest.approx(1.0 / KP, rel=1e-12)  # static: the absorber spring is relaxed
    assert abs(h["u"][0]) < 1e-12 / KP


def test_frf_keeps_the_shape_of_freqs_and_rejects_bad_ones():
    ss = state_space(paper())
    assert frf(ss, np.ones((3, 2)))["x"].shape == (3, 2)
    assert np.ndim(frf(ss, 25.0)["u"]) == 0
    for bad in ([-1.0], [np.inf]):
        with pytest.raises(ValueError):
            frf(ss, bad)


def test_primary_alone_has_no_stroke_and_one_mode():
    cfg = with_overrides(paper(), {"absorber.kind": "none"})
    ss = state_space(cfg)
    h = frf(ss, [0.0, FP])
    assert set(h) == {"x"}
    assert h["x"][1] == pytest.approx(1.0 / (1j * 2 * 0.05 * KP), rel=1e-9)  # at resonance: 1/(iωC)
    (mode,) = modes(ss)
    assert mode.frequency_hz == pytest.approx(cfg.primary.f_n, rel=1e-12)
    assert mode.damping_ratio == pytest.approx(0.05, rel=1e-12)


def test_den_hartog_equal_peaks_at_the_fixed_points():
    mu = 0.05
    f_tune = 1.0 / (1.0 + mu)
    zeta_opt = math.sqrt(3 * mu / (8 * (1 + mu) ** 3))
    m = mu * MP
    k = m * (f_tune * WP) ** 2
    cfg = tmd_config(m, k, zeta=zeta_opt, primary_zeta=0.0)  # c = 2 ζ m (f ω_p), Den Hartog's ζ
    assert cfg.absorber.c == pytest.approx(2 * zeta_opt * m * f_tune * WP, rel=1e-12)
    f = np.linspace(0.6 * FP, 1.4 * FP, 80001)
    amp = np.abs(frf(state_space(cfg), f)["x"]) * KP  # |x / x_st|
    peaks = local_maxima(amp)
    assert len(peaks) == 2
    assert abs(peaks[0] - peaks[1]) / max(peaks) < 0.02
    fixed_point = math.sqrt(1 + 2 / mu)
    assert peaks == pytest.approx([fixed_point, fixed_point], rel=0.03)


def test_inertial_sartmd_is_a_tmd_of_mass_mbar():
    cfg = paper()
    ab = cfg.absorber
    f = np.linspace(0.0, 60.0, 601)
    for beta in (ab.beta_min, 0.45, ab.beta_max):
        mbar = float(mbar_of(ab, beta))
        tmd = tmd_config(mbar, ab.stiffness, damping=ab.c)
        h_s = frf(state_space(cfg, tunable=beta), f)
        h_t = frf(state_space(tmd), f)
        for key in ("x", "u"):
            rel = np.abs(h_s[key] - h_t[key]) / np.max(np.abs(h_t[key]))
            assert np.max(rel) < 1e-10, (beta, key)


def test_rack_on_primary_differs_but_keeps_the_absorber_branch_at_sqrt_K_over_Mbar():
    """With the rack on the primary, only the translating mass M couples to the primary.

    Undamped, det(K − ω² M) = 0 with K = diag(K_p, K) and, in (x, u),
        inertial:        M = [[M_p + M̄, M̄], [M̄, M̄]],   det M = M_p M̄
        rack on primary: M = [[M_p + M, M], [M, M̄]],    det M = (M_p + M) M̄ − M²
    so ω₁² ω₂² = K_p K / det M and ω₁² + ω₂² = (K_p M₁₁ + K M₀₀) / det M. In both couplings the
    primary's receptance x/P = (K − ω² M̄) / det(K − ω² M) vanishes at ω_a = √(K/M̄): the
    absorber branch (blocked primary) keeps the frequency √(K/M̄) × 1, while the modal
    frequencies differ (the rack-on-primary product is ω_p ω_a √(M_p M̄ / ((M_p + M) M̄ − M²))).
    """
    base = with_overrides(paper(), {"primary.damping_ratio": 0.0, "absorber.damping_ratio": 0.0})
    rack = with_overrides(base, {"absorber.coupling": "rack_on_primary"})
    ab = base.absorber
    beta = 0.5
    mbar, m, k = float(mbar_of(ab, beta)), ab.mass, ab.stiffness
    kp, mp = base.primary.stiffness, base.primary.mass
    f_a = math.sqrt(k / mbar) / (2 * math.pi)

    ss_i, ss_r = state_space(base, tunable=beta), state_space(rack, tunable=beta)
    assert ss_r.model == "sartmd_2dof_rack_on_primary"
    # the responses differ by a lot
    f = np.linspace(15.0, 35.0, 2001)
    h_i, h_r = frf(ss_i, f)["x"], frf(ss_r, f)["x"]
    assert np.max(np.abs(h_r - h_i) / np.abs(h_i)) > 1.0
    # both have the anti-resonance of the primary at the absorber-branch frequency √(K/M̄)
    for ss in (ss_i, ss_r):
        assert abs(frf(ss, f_a)["x"]) * kp < 1e-9
    # the modal frequencies differ, and each pair follows its own mass matrix
    fi = [md.frequency_hz for md in modes(ss_i)]
    fr = [md.frequency_hz for md in modes(ss_r)]
    assert abs(fi[0] - fr[0]) > 0.5 and abs(fi[1] - fr[1]) > 0.5
    for freqs, (m00, m01, m11) in ((fi, (mp + mbar, mbar, mbar)), (fr, (mp + m, m, mbar))):
        det = m00 * m11 - m01 ** 2
        w1, w2 = (2 * math.pi * x for x in freqs)
        assert (w1 * w2) ** 2 == pytest.approx(kp * k / det, rel=1e-10)
        assert w1 ** 2 + w2 ** 2 == pytest.approx((kp * m11 + k * m00) / det, rel=1e-10)
    wp = math.sqrt(kp / mp)
    assert (2 * math.pi) ** 2 * fi[0] * fi[1] == pytest.approx(wp * 2 * math.pi * f_a, rel=1e-10)
    assert (2 * math.pi) ** 2 * fr[0] * fr[1] == pytest.approx(
        wp * 2 * math.pi * f_a * math.sqrt(mp * mbar / ((mp + m) * mbar - m ** 2)), rel=1e-10)


def test_undamped_modes_match_the_eigenvalues_of_inv_M_K():
    m, k = 5.0, 140.0e3
    cfg = tmd_config(m, k, zeta=0.0, primary_zeta=0.0)
    # absolute coordinates (x, y), written by hand
    mass = np.diag([MP, m])
    stiff = np.array([[KP + k, -k], [-k, k]])
    a = np.linalg.solve(mass, stiff)
    tr, det = np.trace(a), np.linalg.det(a)
    lam = np.array([(tr - math.sqrt(tr ** 2 - 4 * det)) / 2, (tr + math.sqrt(tr ** 2 - 4 * det)) / 2])
    expected = np.sqrt(lam) / (2 * math.pi)
    got = modes(state_space(cfg))
    assert all(isinstance(md, Mode) for md in got) and len(got) == 2
    np.testing.assert_allclose([md.frequency_hz for md in got], expected, rtol=1e-10)
    assert max(abs(md.damping_ratio) for md in got) < 1e-10
    # in-phase lower mode, out-of-phase upper mode (shape in (x, u): u = y − x)
    for md in got:
        assert np.isclose(np.max(np.abs(md.shape)), 1.0) and md.eigenvalue.imag > 0


def test_damped_modes_are_sorted_with_ratios_from_the_eigenvalues():
    ss = state_space(paper())
    got = modes(ss)
    assert [md.frequency_hz for md in got] == sorted(md.frequency_hz for md in got)
    lam = np.linalg.eigvals(ss.A)
    for md in got:
        nearest = lam[np.argmin(np.abs(lam - md.eigenvalue))]
        assert abs(nearest - md.eigenvalue) < 1e-9 * abs(nearest)
        assert md.damping_ratio == pytest.approx(-nearest.real / abs(nearest), rel=1e-9)
        assert 0 < md.damping_ratio < 0.1


def test_tuned_value_inverts_the_derived_effective_mass():
    from sartmd_sym.config import config_from_dict, paper_case_dict
    from sartmd_sym.runtime.linear import tuned_value

    cfg = config_from_dict(paper_case_dict())
    ab = cfg.absorber
    beta = tuned_value(cfg, 25.0)
    assert mbar_of(ab, beta) == pytest.approx(ab.stiffness / (2 * np.pi * 25.0) ** 2, rel=1e-12)
    assert tuned_value(cfg, 100.0) == ab.beta_min and tuned_value(cfg, 5.0) == ab.beta_max


@pytest.mark.parametrize("excitation", ["force", "base"])
@pytest.mark.parametrize("zeta", [0.02, 0.05, 0.3])
def test_h2_of_the_bare_sdof_is_one_over_four_zeta(excitation, zeta):
    """The H2 objective's normalisation (`optimize`'s docstring): unit-intensity white noise,
    E[w(t) w(t + τ)] = δ(τ), gives s² σ_x² / ω_1 = 1/(4ζ) for the bare SDOF under a force
    (s = K_p) and under the ground's acceleration (s = ω_1²); π/(2ζ) would be a density of 1 per rad/s."""
    from sartmd_sym.features.optimize import h2_norm

    cfg = with_overrides(paper(), {"absorber.kind": "none", "primary.damping_ratio": zeta})
    w1 = math.sqrt(cfg.primary.stiffness / cfg.primary.mass)
    scale = cfg.primary.stiffness if excitation == "force" else w1**2
    value = h2_norm(state_space(cfg, input=excitation)) * scale**2 / w1
    assert value == pytest.approx(1.0 / (4.0 * zeta), rel=1e-9)
