"""Buildings judged over ensembles, every device at its own optimum; records as ensembles
(``excitation.files``); storey heights and drift ratios."""

import math
import shutil

import numpy as np
import pytest

from sartmd_sym.config import ConfigError, config_from_dict, config_to_dict, with_overrides
from sartmd_sym.experiments import buildings as B
from sartmd_sym.features import ensemble
from sartmd_sym.features.optimize import optimize, realize
from sartmd_sym.runtime.simulate import performance_indices, simulate

T_END = 2.0


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    """A files document of three synthetic records, and the paths."""
    tmp = tmp_path_factory.mktemp("records")
    doc = B.record_document(tmp, T_END, records=3)
    return doc, [str(p) for p in doc["excitation"]["files"]]


# --------------------------------------------------------------------------- excitation.files


def test_members_of_a_files_config_are_the_single_file_configs(records):
    doc, files = records
    cfg = config_from_dict(doc)
    assert cfg.excitation.files == tuple(map(type(cfg.excitation.files[0]), files))
    members = ensemble.members(cfg)
    assert len(members) == 3
    for m, f in zip(members, files):
        single = config_from_dict({**doc, "excitation": {"kind": "base_record", "file": f}})
        assert m == single
        assert np.array_equal(m.excitation.samples, single.excitation.samples)
    assert ensemble.members(cfg, 2) == members[:2]
    with pytest.raises(ConfigError) as info:
        ensemble.members(cfg, 4)
    assert "excitation.files" in info.value.message
    # a Kanai-Tajimi config keeps its seeds
    kt = config_from_dict(B.base_document(B.KANAI_TAJIMI, T_END))
    assert [m.excitation.seed for m in ensemble.members(kt, 3)] == [3, 4, 5]
    assert config_from_dict(config_to_dict(cfg)) == cfg


def test_a_single_run_of_a_files_config_is_refused(records):
    with pytest.raises(ConfigError) as info:
        simulate(config_from_dict(records[0]))
    assert info.value.field == "excitation.files" and "members" in info.value.message


@pytest.mark.parametrize("files, words", [
    ([], "non-empty array of paths"),
    ("one.AT2", "non-empty array of paths"),
    ([3], "element 1: must be a string path"),
    (["missing.AT2"], "element 1: record file not found"),
    (["{0}", "{0}"], "element 2:"),
    (["{0}", "bad.txt"], "element 2: unsupported ground-motion record format"),
    (["{0}", "empty.AT2"], "element 2: record"),
])
def test_bad_files_entries_name_the_field(records, tmp_path, files, words):
    doc, paths = records
    (tmp_path / "bad.txt").write_text("1\n2\n")
    (tmp_path / "empty.AT2").write_text("")
    files = [f.format(paths[0]) if isinstance(f, str) else f for f in files] if isinstance(files, list) else files
    bad = {**doc, "excitation": {"kind": "base_record", "files": files}}
    with pytest.raises(ConfigError) as info:
        config_from_dict(bad, base_dir=tmp_path)
    assert info.value.field == "excitation.files" and words in info.value.message, str(info.value)
    assert "\n" not in str(info.value)


def test_file_and_files_exactly_one(records):
    doc, paths = records
    for ex, field in (({"kind": "base_record"}, "excitation.file"),
                      ({"kind": "base_record", "file": paths[0], "files": paths}, "excitation.files")):
        with pytest.raises(ConfigError) as info:
            config_from_dict({**doc, "excitation": ex})
        assert info.value.field == field and "exactly one" in info.value.message
    with pytest.raises(ConfigError) as info:  # files is a base_record key only
        config_from_dict({**doc, "excitation": {"kind": "kanai_tajimi", **{k: v for k, v in B.KANAI_TAJIMI.items()
                                                                        if k != "kind"}, "files": paths}})
    assert info.value.field == "excitation.files"


def test_bad_files_from_the_cli_exits_2(records, tmp_path, capsys):
    from sartmd_sym.cli import main

    doc, paths = records
    shutil.copy(paths[0], tmp_path / "a.AT2")
    (tmp_path / "c.toml").write_text(
        '[structure]\nkind = "shear_frame"\nmasses = [2000.0, 2000.0]\nstiffnesses = [4e6, 4e6]\n'
        'damping_ratios = [0.02, 0.02]\n[absorber]\nkind = "none"\n[excitation]\nkind = "base_record"\n'
        'files = ["a.AT2", "nope.AT2"]\n[simulation]\nt_end = 1.0\ndt = 0.005\n')
    assert main(["simulate", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: excitation.files: element 2") and "\n" not in err


# --------------------------------------------------------------------------- storey heights


def test_drift_ratio_is_drift_over_height():
    doc = B.base_document(B.KANAI_TAJIMI, T_END)
    fs = simulate(config_from_dict(doc), record=False).floor_summary()
    for d, h in zip(fs["drifts"], B.FRAME["heights"]):
        assert d["drift_ratio"] == pytest.approx(d["max_cm"] / 100.0 / h, rel=1e-12)
    plain = {**doc, "structure": {k: v for k, v in doc["structure"].items() if k != "heights"}}
    assert all("drift_ratio" not in d for d in simulate(config_from_dict(plain), record=False).floor_summary()["drifts"])
    for heights, words in (([3.0] * 4, "one entry per storey"), ([3.0] * 4 + [0.0], "element 5 must be > 0")):
        with pytest.raises(ConfigError) as info:
            config_from_dict({**doc, "structure": {**doc["structure"], "heights": heights}})
        assert info.value.field == "structure.heights" and words in info.value.message


# --------------------------------------------------------------------------- the devices


def _untuned(name: str) -> dict:
    """The case ``name``'s document before tuning (its k and c are replaced by the optimum's)."""
    d = B.device_documents(B.base_document(B.KANAI_TAJIMI, 1.0))[name]
    return d


@pytest.mark.parametrize("name", [n for n in B.CASES if n != B.UNCONTROLLED])
def test_every_device_is_at_optimizes_optimum(name):
    d = B.designs()[name]
    cfg = config_from_dict(B.device_documents(B.base_document(B.KANAI_TAJIMI, 1.0))[name])
    again = optimize(cfg, B.OBJECTIVE, B.INPUT)  # from the tuned device: the same optimum
    assert again.frequency_ratio == pytest.approx(d.optimum.frequency_ratio, rel=1e-4)
    assert again.damping_ratio == pytest.approx(d.optimum.damping_ratio, rel=1e-3)
    new, _ = realize(cfg, d.optimum.frequency_ratio, d.optimum.damping_ratio)
    assert new.absorber == cfg.absorber  # the documents carry exactly optimize's realisation


def test_each_sartmd_is_tuned_for_its_own_effective_mass():
    # the equivalent TMD's mass is the device's m_eq, and its optimum its own (not Den Hartog's for Mbar)
    for pos in B.POSITIONS:
        s, eq = B.designs()[B.sartmd_name(pos)], B.designs()[B.equivalent_name(pos)]
        assert eq.equivalent_of == s.name
        assert eq.resources.mass == pytest.approx(s.resources.effective_mass_ratio * s.resources.host_mass, rel=1e-12)
        assert eq.resources.effective_mass_ratio == pytest.approx(s.resources.effective_mass_ratio, rel=1e-12)
    assert B.designs()[B.TMD].resources.mass == B.SARTMD["mass"]
    roof = B.designs()[B.sartmd_name("roof")].resources
    assert roof.effective_mass_ratio * roof.host_mass == pytest.approx(100.0**2 / 325.0, rel=1e-12)


def test_sartmd_damping_is_from_the_frozen_beta():
    for pos in B.POSITIONS:
        d = B.designs()[B.sartmd_name(pos)]
        cfg = config_from_dict(B.device_documents(B.base_document(B.KANAI_TAJIMI, 1.0))[d.name])
        assert cfg.tuner.value == B.BETA and "damping_ratio" not in d.sections["absorber"]
        mbar = cfg.absorber.effective_mass(B.BETA)
        assert mbar == pytest.approx(325.0, rel=1e-12)
        w_d = d.optimum.frequency_ratio * math.sqrt(cfg.primary.stiffness / cfg.primary.mass)
        c = 2.0 * d.optimum.damping_ratio * mbar * w_d
        assert d.sections["absorber"]["damping"] == pytest.approx(c, rel=1e-12)
        assert cfg.absorber.values["damping"] == pytest.approx(c, rel=1e-12)
        mid = cfg.absorber.effective_mass(0.5 * (B.SARTMD["beta_min"] + B.SARTMD["beta_max"]))
        assert abs(mid - mbar) > 1.0  # the mid-range Mbar would have given another c
        assert d.sections["absorber"]["stiffness"] == pytest.approx(mbar * w_d**2, rel=1e-12)


def test_reference_flags():
    assert B.reference_flag("host")["buildable"]
    floor = B.reference_flag("floor:4")
    assert floor["buildable"] and "floor 4" in floor["needs"]
    ground = B.reference_flag("ground")
    assert not ground["buildable"] and "fixed reference" in ground["needs"]
    assert B.reference_flag(None)["buildable"]
    flags = {n: d.flag for n, d in B.designs().items()}
    assert [n for n, f in flags.items() if not f["buildable"]] == [B.sartmd_name("ground")]
    assert flags[B.sartmd_name("floor 4")]["reference"] == "floor:4"
    with pytest.raises(ValueError):
        B.reference_flag("roof")


# --------------------------------------------------------------------------- the ensembles


@pytest.fixture(scope="module")
def kt_runs():
    doc = B.base_document(B.KANAI_TAJIMI, T_END)
    return doc, B.run_ensemble(doc, 2)


def test_an_ensemble_members_pi_is_its_own_simulate(kt_runs):
    doc, runs = kt_runs
    name = B.sartmd_name("floor 4")
    member = ensemble.members(config_from_dict(B.device_documents(doc)[name]), 2)[1]
    assert member.excitation.seed == B.KANAI_TAJIMI["seed"] + 1
    res = simulate(member, record=False)
    ref = simulate(with_overrides(config_from_dict(doc), {"excitation.seed": member.excitation.seed}), record=False)
    pi = performance_indices(res, ref)
    row = runs[name].iloc[1]
    assert row.name == f"seed {member.excitation.seed}"
    for k, v in pi.items():
        assert row[f"pi.{k}"] == v
    assert row["drift.ratio_max"] == max(d["drift_ratio"] for d in res.floor_summary()["drifts"])
    assert (runs[B.UNCONTROLLED]["pi.d_max"] == 1.0).all()


def test_a_record_ensemble_member_is_its_own_simulate(records):
    doc, paths = records
    runs = B.run_ensemble(doc)
    name = B.TMD
    single = {**B.device_documents(doc)[name], "excitation": {"kind": "base_record", "file": paths[2]}}
    res = simulate(config_from_dict(single), record=False)
    ref = simulate(config_from_dict({**doc, "excitation": {"kind": "base_record", "file": paths[2]}}), record=False)
    assert runs[name]["pi.d_max"].iloc[2] == performance_indices(res, ref)["d_max"]
    assert list(runs[name].index) == [p.rsplit("/", 1)[-1] for p in paths]


def test_spread_of_known_values():
    s = ensemble.spread([0.8, 0.9, 1.0, 1.1, 1.2])
    assert s["mean"] == pytest.approx(1.0) and s["n"] == 5 and s["above_1"] == 2
    assert s["std"] == pytest.approx(math.sqrt(0.025))
    assert s["p16"] == pytest.approx(0.864) and s["p84"] == pytest.approx(1.136)  # linear interpolation
    assert ensemble.spread([0.5])["std"] == 0.0
    with pytest.raises(ValueError):
        ensemble.spread([1.0, math.nan])
    assert ensemble.describe(s) == "mean 1 (p16–p84 0.864–1.14, 2 of 5 above 1)"


def test_paired_difference_and_verdicts(kt_runs):
    _, runs = kt_runs
    d = B.paired_difference(runs, B.TMD, B.TMD)
    assert d["mean"] == 0.0 and d["verdict"] == "no different"
    text = B.what_it_shows({"2 seeds": runs})
    for name in B.CASES[1:]:
        assert name in text
    assert "of 2 above 1" in text and "b 225 kg to the roof" in text and "not buildable" in text
