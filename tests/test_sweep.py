"""``sartmd sweep``: chunked, atomic, resumable output; dask runs identical to in-process runs."""

from __future__ import annotations

import argparse
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from sartmd_sym.batch import designs_from_axes, simulate_batch
from sartmd_sym.config import load_config, paper_case_dict
from sartmd_sym.cli.sweep import run_sweep_command
from sartmd_sym.sweep import MANIFEST, RESULTS, load_sweep, main_sweep

CLI = [sys.executable, "-c",
       "from sartmd_sym.sweep import main_sweep; import sys; sys.exit(main_sweep(sys.argv[1:]))"]


# --------------------------------------------------------------------------- helpers


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    return repr(v)


def toml_tables(doc: dict, prefix: str = "") -> str:
    lines = []
    for section, table in doc.items():
        lines.append(f"[{prefix}{section}]")
        lines += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def base_dict(**over) -> dict:
    """The paper case with dotted overrides (values None delete)."""
    d = paper_case_dict()
    for name, value in over.items():
        section, key = name.split("__")
        if value is None:
            d[section].pop(key, None)
        else:
            d[section][key] = value
    return d


def write_sweep(directory: Path, axes: dict, *, chunk_rows: int | None = None, base=None,
                inline_base: bool = False, name: str = "sweep.toml", extra: str = "") -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    base = base if base is not None else base_dict(simulation__t_end=0.5)
    lines = []
    if not inline_base:
        (directory / "base.toml").write_text(toml_tables(base))
        lines.append('base = "base.toml"')
    lines.append(extra)
    lines.append("[axes]")
    lines += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in axes.items()]
    if chunk_rows is not None:
        lines += ["[sweep]", f"chunk_rows = {chunk_rows}"]
    text = "\n".join(lines) + "\n"
    if inline_base:
        text += toml_tables(base, prefix="base.")
    path = directory / name
    path.write_text(text)
    return path


SMALL_AXES = {"absorber.gear_ratio": [2, 3, 4], "absorber.mass": {"start": 1.0, "stop": 2.0, "num": 4}}


# %.17g round-trips with pandas >= 3's default parser; older pandas needs round_trip asked for
READ_KW = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


def read_results(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / RESULTS, **READ_KW)


def chunk_files(out: Path) -> list[Path]:
    return sorted(out.glob("chunk-*.csv"))


def run_cli(args, **kw):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True, **kw)


# --------------------------------------------------------------------------- in-process vs dask


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The 3 x 4 sweep (0.5 s runs) in-process and through ``--scheduler local``."""
    root = tmp_path_factory.mktemp("small")
    sweep = write_sweep(root, SMALL_AXES, chunk_rows=5)
    assert main_sweep([str(sweep), "--out", str(root / "inproc")]) == 0
    assert main_sweep([str(sweep), "--out", str(root / "dask"), "--scheduler", "local"]) == 0
    return root, sweep


def test_layout_and_manifest(small):
    root, sweep = small
    out = root / "inproc"
    manifest = json.loads((out / MANIFEST).read_text())
    h = manifest["sweep_hash"]
    assert len(h) == 64 and manifest["status"] == "done"
    assert manifest["n_rows"] == 12 and manifest["n_chunks"] == 3 and manifest["chunk_rows"] == 5
    assert [p.name for p in chunk_files(out)] == [f"chunk-{h[:12]}-{i:06d}.csv" for i in range(3)]
    assert not list(out.glob(".tmp-*"))
    df = read_results(out)
    assert df["design_id"].tolist() == list(range(12))
    assert list(df.columns) == manifest["columns"]
    assert list(df.columns[:3]) == ["design_id", "absorber.gear_ratio", "absorber.mass"]
    # results.csv is the chunks concatenated
    chunks = pd.concat([pd.read_csv(p, **READ_KW) for p in chunk_files(out)])
    pd.testing.assert_frame_equal(chunks.reset_index(drop=True), df, check_exact=True)


def test_values_equal_simulate_batch(small):
    root, sweep = small
    s = load_sweep(sweep)
    want = simulate_batch(designs_from_axes(SMALL_AXES), load_config(root / "base.toml"))
    got = read_results(root / "inproc").drop(columns="design_id")
    pd.testing.assert_frame_equal(got, want.reset_index(drop=True), check_exact=True)
    assert len(s.designs) == 12


def test_dask_local_identical_to_in_process(small):
    root, _ = small
    a, b = root / "inproc", root / "dask"
    assert (a / RESULTS).read_text() == (b / RESULTS).read_text()
    assert [p.read_text() for p in chunk_files(a)] == [p.read_text() for p in chunk_files(b)]


def test_scheduler_address_identical_to_in_process(small, tmp_path):
    distributed = pytest.importorskip("distributed")
    root, sweep = small
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert main_sweep([str(sweep), "--out", str(tmp_path / "o"), "--scheduler",
                           cluster.scheduler_address]) == 0
    assert (tmp_path / "o" / RESULTS).read_text() == (root / "inproc" / RESULTS).read_text()


def test_rerun_when_done_skips_every_chunk(small, capsys):
    root, sweep = small
    out = root / "inproc"
    before = {p.name: p.stat().st_mtime_ns for p in chunk_files(out)}
    text = (out / RESULTS).read_text()
    assert main_sweep([str(sweep), "--out", str(out)]) == 0
    assert "(3 already done)" in capsys.readouterr().out
    assert {p.name: p.stat().st_mtime_ns for p in chunk_files(out)} == before
    assert (out / RESULTS).read_text() == text


def test_run_sweep_command_namespace(small, tmp_path):
    _, sweep = small
    args = argparse.Namespace(sweep=str(sweep), out=str(tmp_path / "o"), workers="1", scheduler=None)
    assert run_sweep_command(args) == 0
    assert (tmp_path / "o" / RESULTS).read_text() == (small[0] / "inproc" / RESULTS).read_text()


def test_inline_base_table_is_the_same_sweep(small, tmp_path):
    _, sweep = small
    inline = write_sweep(tmp_path, SMALL_AXES, chunk_rows=5, inline_base=True)
    assert load_sweep(inline).sweep_hash == load_sweep(sweep).sweep_hash
    other = write_sweep(tmp_path, SMALL_AXES, chunk_rows=6, name="other.toml")
    assert load_sweep(other).sweep_hash != load_sweep(sweep).sweep_hash


def test_different_sweep_into_same_dir_is_refused(small, tmp_path):
    root, _ = small
    out = root / "inproc"
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    other = write_sweep(tmp_path, {"absorber.gear_ratio": [2, 3]}, chunk_rows=5)
    r = run_cli([other, "--out", out])
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1
    assert "different sweep" in r.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


# --------------------------------------------------------------------------- crash and resume


def test_kill_9_then_rerun_completes_exactly_once(tmp_path):
    """SIGKILL mid-sweep (>= 1 chunk written, not done); the rerun fills in the rest."""
    axes = {"absorber.gear_ratio": {"start": 3.0, "stop": 5.0, "num": 10},
            "absorber.mass": {"start": 1.0, "stop": 2.0, "num": 30}}
    sweep = write_sweep(tmp_path, axes, chunk_rows=3,
                        base=base_dict(simulation__t_end=1.0))
    n_rows, n_chunks = 300, 100
    out = tmp_path / "killed"
    proc = subprocess.Popen(CLI + [str(sweep), "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    killed_with = None
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if chunk_files(out):
            manifest = json.loads((out / MANIFEST).read_text())
            if manifest["status"] != "done":
                proc.send_signal(signal.SIGKILL)
                killed_with = len(chunk_files(out))
                break
        time.sleep(0.002)
    proc.wait(timeout=60)
    assert killed_with is not None and proc.returncode == -signal.SIGKILL, proc.stderr.read()
    assert json.loads((out / MANIFEST).read_text())["status"] == "running"
    assert not (out / RESULTS).exists()
    partial = len(chunk_files(out))
    assert 1 <= partial < n_chunks

    r = run_cli([sweep, "--out", out])
    assert r.returncode == 0, r.stderr
    assert f"({partial} already done)" in r.stdout
    assert json.loads((out / MANIFEST).read_text())["status"] == "done"
    assert len(chunk_files(out)) == n_chunks and not list(out.glob(".tmp-*"))
    df = read_results(out)
    assert sorted(df["design_id"]) == list(range(n_rows)) and df["design_id"].is_unique

    ref = tmp_path / "uninterrupted"
    assert main_sweep([str(sweep), "--out", str(ref)]) == 0
    assert (out / RESULTS).read_text() == (ref / RESULTS).read_text()


def test_concurrent_run_is_refused(small, tmp_path, capsys):
    fcntl = pytest.importorskip("fcntl")
    _, sweep = small
    out = tmp_path / "o"
    out.mkdir()
    with open(out / ".sweep.lock", "a+") as held:  # another run holds the directory
        fcntl.flock(held.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert main_sweep([str(sweep), "--out", str(out)]) == 2
    assert "another sweep is writing into this directory" in capsys.readouterr().err
    assert not chunk_files(out)


def test_stale_temp_files_are_cleared(small, tmp_path):
    _, sweep = small
    out = tmp_path / "o"
    assert main_sweep([str(sweep), "--out", str(out)]) == 0
    victim = chunk_files(out)[1]
    victim.unlink()  # as if killed before chunk 1 was replaced into place ...
    (out / f".tmp-{victim.name}.12345").write_text("design_id,absorber.gear")  # ... mid-write
    assert main_sweep([str(sweep), "--out", str(out)]) == 0
    assert victim.exists() and not list(out.glob(".tmp-*"))
    assert (out / RESULTS).read_text() == (small[0] / "inproc" / RESULTS).read_text()


# --------------------------------------------------------------------------- 2000 rows


def test_2000_rows_dask_local_equals_in_process(tmp_path):
    # 0.3 s runs with a 64-sample window; a fast run-up to 25 Hz and off-tuning, so tuner.seed
    # matters and a row computed with another row's seed would show
    base = base_dict(simulation__t_end=0.3, tuner__window=64, tuner__off_tune=0.05,
                     excitation__ramp_rate=100.0, excitation__t_acc=0.25)
    axes = {"absorber.gear_ratio": {"start": 3.0, "stop": 5.0, "num": 10},
            "absorber.mass": {"start": 1.0, "stop": 2.0, "num": 20},
            "tuner.seed": list(range(10))}
    sweep = write_sweep(tmp_path, axes, chunk_rows=250, base=base)
    assert main_sweep([str(sweep), "--out", str(tmp_path / "a")]) == 0
    assert main_sweep([str(sweep), "--out", str(tmp_path / "b"), "--scheduler", "local",
                       "--workers", "2"]) == 0
    a, b = read_results(tmp_path / "a"), read_results(tmp_path / "b")
    assert len(a) == 2000 and a["design_id"].tolist() == list(range(2000))
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert (tmp_path / "a" / RESULTS).read_text() == (tmp_path / "b" / RESULTS).read_text()
    by_design = a.groupby(["absorber.gear_ratio", "absorber.mass"])["absorber.x_max_cm"]
    assert (by_design.nunique() == 10).mean() > 0.5  # the seed changes the result


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize("kind, text", [
    ("unknown_top", "unknown key 'bse' (did you mean 'base'?)"),
    ("no_axes", "empty sweep"),
    ("bad_axis", "axes.absorber.gear_ration: not a configuration field (did you mean "
                 "'absorber.gear_ratio'?)"),
    ("bad_num", "axes.absorber.mass: 'num' must be >= 1"),
    ("unknown_sweep_key", "sweep.chunk: unknown key (did you mean 'chunk_rows'?)"),
    ("bad_chunk_rows", "sweep.chunk_rows: must be an integer >= 1"),
    ("bad_row", "row 1: absorber.beta_min: must be < absorber.beta_max (got 0.8 >= 0.7)"),
    ("missing_base", "cannot read config file"),
    ("bad_base", "primary.mass: must be > 0"),
    ("bad_workers", "--workers: must be an integer >= 1"),
    ("missing_file", "cannot read sweep file"),
])
def test_errors_are_one_line_exit_2(tmp_path, capsys, kind, text):
    axes = {"absorber.gear_ratio": [2, 3]}
    argv_extra = []
    if kind == "unknown_top":
        sweep = write_sweep(tmp_path, axes, extra='bse = "x"')
    elif kind == "no_axes":
        sweep = write_sweep(tmp_path, {})
    elif kind == "bad_axis":
        sweep = write_sweep(tmp_path, {"absorber.gear_ration": [2, 3]})
    elif kind == "bad_num":
        sweep = write_sweep(tmp_path, {"absorber.mass": {"start": 1, "stop": 2, "num": 0}})
    elif kind == "unknown_sweep_key":
        sweep = write_sweep(tmp_path, axes)
        sweep.write_text(sweep.read_text() + "[sweep]\nchunk = 3\n")
    elif kind == "bad_chunk_rows":
        sweep = write_sweep(tmp_path, axes, chunk_rows=0)
    elif kind == "bad_row":
        sweep = write_sweep(tmp_path, {"absorber.beta_min": [0.3, 0.8]})
    elif kind == "missing_base":
        sweep = write_sweep(tmp_path, axes)
        (tmp_path / "base.toml").unlink()
    elif kind == "bad_base":
        sweep = write_sweep(tmp_path, axes, inline_base=True, base=base_dict(primary__mass=-1.0))
    elif kind == "bad_workers":
        sweep = write_sweep(tmp_path, axes)
        argv_extra = ["--workers", "0"]
    else:
        sweep = tmp_path / "nope.toml"
    out = tmp_path / "out"
    assert main_sweep([str(sweep), "--out", str(out), *argv_extra]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("error: ") and captured.err.count("\n") == 1, captured.err
    assert text in captured.err
    assert not out.exists()  # input errors are found before anything is written


def test_missing_dask_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    sweep = write_sweep(tmp_path, {"absorber.gear_ratio": [2, 3]})
    assert main_sweep([str(sweep), "--out", str(tmp_path / "o"), "--scheduler", "local"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "install the 'dask' extra" in err


def test_import_is_stdlib_only():
    code = ("import sys, sartmd_sym.sweep; "
            "print([m for m in ('numpy', 'pandas', 'numba', 'dask', 'distributed') if m in sys.modules])")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


def test_help_lists_options(capsys):
    with pytest.raises(SystemExit) as info:
        main_sweep(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "--out" in out and "--scheduler" in out and "--workers" in out


def test_out_is_a_file(tmp_path, capsys):
    sweep = write_sweep(tmp_path, {"absorber.gear_ratio": [2, 3]})
    (tmp_path / "f").write_text("x")
    assert main_sweep([str(sweep), "--out", str(tmp_path / "f")]) == 2
    assert "not a directory" in capsys.readouterr().err


def test_chunk_ids_checked_on_resume(small, tmp_path):
    """A chunk file whose design_ids do not match its chunk is recomputed, not trusted."""
    _, sweep = small
    out = tmp_path / "o"
    assert main_sweep([str(sweep), "--out", str(out)]) == 0
    victim = chunk_files(out)[0]
    df = pd.read_csv(victim)
    df.iloc[:2].to_csv(victim, index=False)  # truncated: rows 2..4 of chunk 0 missing
    assert main_sweep([str(sweep), "--out", str(out)]) == 0
    assert read_results(out)["design_id"].tolist() == list(range(12))
    assert (out / RESULTS).read_text() == (small[0] / "inproc" / RESULTS).read_text()
