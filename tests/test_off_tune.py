"""The off-tuning models: the draws prepare() hands the loop, against their definitions."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sartmd_sym.config import config_from_dict, paper_case_dict, with_overrides
from sartmd_sym.runtime.simulate import off_tune_draws, prepare


def _tuner(model, a=0.2, seed=7, **kw):
    cfg = config_from_dict(paper_case_dict())
    return dataclasses.replace(cfg.tuner, off_tune=a, seed=seed, off_tune_model=model, **kw)


def test_white_is_the_draws_from_before_the_option():
    tu = _tuner("white")
    expected = 0.2 * np.random.default_rng(7).uniform(-1.0, 1.0, 500)
    assert np.array_equal(off_tune_draws(tu, 500, 0.01), expected)


def test_default_model_is_white_and_the_plan_unchanged():
    cfg = with_overrides(config_from_dict(paper_case_dict()), {"tuner.off_tune": 0.1, "tuner.seed": 3})
    assert cfg.tuner.off_tune_model == "white"
    plan = prepare(cfg)
    samples = round(cfg.simulation.t_end / cfg.simulation.dt) // 5 + 1  # 5 integrator steps per sample
    n = (samples - cfg.tuner.window) // cfg.tuner.hop + 2  # one per hop once the window is full, a spare
    assert np.array_equal(plan.noise, 0.1 * np.random.default_rng(3).uniform(-1.0, 1.0, n))


@pytest.mark.parametrize("kind, window, hop", [("stft", 64, 10), ("stft", 200, 7), ("stft", 900, 10),
                                               ("ideal", None, None)])
def test_the_draws_cover_every_update_and_more_change_nothing(kind, window, hop):
    """The loop makes at most len(noise) - 1 updates, the STFT tuner exactly as many
    (n_tuner_updates is tight, also with a window that fills late in the run), and running on ten times as many draws of the same seed
    (a longer draw extends a shorter one) gives bit-identical results."""
    from sartmd_sym.runtime.simulate import n_tuner_updates, run_plan

    over = {"tuner.off_tune": 0.1, "tuner.seed": 3, "simulation.t_end": 1.0}
    if kind == "stft":
        over.update({"tuner.window": window, "tuner.hop": hop, "tuner.nfft": 1024})
    d = paper_case_dict()
    if kind == "ideal":
        d["tuner"] = {"kind": "ideal"}
    plan = prepare(with_overrides(config_from_dict(d), over))
    tu = with_overrides(config_from_dict(d), over).tuner
    res = run_plan(plan, record=False)
    n = plan.noise.shape[0]
    assert n == n_tuner_updates(tu, plan.n_steps, int(plan.cp["sample_every"]))
    assert res.tuner_updates <= n - 1
    if kind == "stft":  # every draw but the spare is used: the count is exact
        assert res.tuner_updates == n - 1
    longer = dataclasses.replace(plan, noise=off_tune_draws(tu, 10 * n, 0.01))
    again = run_plan(longer, record=False)
    assert again.stats == res.stats and again.tuner_updates == res.tuner_updates


def test_bias_is_one_draw():
    d = off_tune_draws(_tuner("bias"), 300, 0.01)
    assert np.all(d == d[0]) and abs(d[0]) <= 0.2
    assert d[0] == 0.2 * np.random.default_rng(7).uniform(-1.0, 1.0)


def test_held_holds_each_draw_for_hold_seconds():
    period, hold = 0.01, 0.1  # ten updates per draw
    d = off_tune_draws(_tuner("held", off_tune_hold=hold), 95, period)
    fresh = 0.2 * np.random.default_rng(7).uniform(-1.0, 1.0, 10)
    assert np.array_equal(d, np.repeat(fresh, 10)[:95])


def test_lowpass_has_the_white_rms_and_the_first_order_correlation():
    period, tau, a = 0.01, 0.05, 0.3
    d = off_tune_draws(_tuner("lowpass", a=a, off_tune_tau=tau), 400_000, period)
    sigma = a / math.sqrt(3.0)  # RMS of a U(-1, 1)
    white = off_tune_draws(_tuner("white", a=a), 400_000, period)
    assert np.sqrt(np.mean(white**2)) == pytest.approx(sigma, rel=5e-3)
    assert np.sqrt(np.mean(d**2)) == pytest.approx(sigma, rel=2e-2)
    for lag in (1, 5):
        r = np.mean(d[lag:] * d[:-lag]) / np.mean(d**2)
        assert r == pytest.approx(math.exp(-lag * period / tau), abs=1e-2)


def test_the_update_period_of_the_stft_tuner_is_hop_samples():
    cfg = with_overrides(config_from_dict(paper_case_dict()),
                         {"tuner.off_tune": 0.1, "tuner.off_tune_model": "held", "tuner.off_tune_hold": 0.05})
    plan = prepare(cfg)  # updates every hop = 10 samples of 1 ms: 5 updates per 0.05 s draw
    assert np.all(plan.noise[:5] == plan.noise[0]) and plan.noise[5] != plan.noise[0]
