"""``sartmd sweep``: a resumable design sweep (`sartmd_sym.sweep`) as a command."""

from __future__ import annotations

from sartmd_sym.cli._common import command_parser
from sartmd_sym.sweep import SweepError, load_sweep, run_sweep


def add_parser(subparsers):
    """Register ``sweep`` on an ``argparse`` subparsers object; return its parser."""
    p = command_parser(
        subparsers, "sweep",
        description="Simulate every design of SWEEP.toml's axes; results in --out (resumable).")
    p.add_argument("sweep", metavar="SWEEP.toml", help="sweep file: base config, [axes], [sweep]")
    p.add_argument("--out", metavar="PATH", required=True,
                   help="output directory (chunk files, sweep.json, results.parquet|csv)")
    p.add_argument("--workers", metavar="N",
                   help="Numba threads in-process; worker processes with --scheduler local")
    p.add_argument("--scheduler", metavar="ADDRESS|local",
                   help="run chunks as dask tasks: 'local' starts a LocalCluster, else connect")
    p.add_argument("--format", dest="file_format", choices=("parquet", "csv"), default=None,
                   help="chunk and results files (default: parquet if pyarrow is installed, else "
                        "csv; a resumed sweep keeps its manifest's format)")
    p.set_defaults(func=run_sweep_command,
                   interrupted="finished chunks are kept in {out}; rerun the same command to resume")
    return p


def _parse_workers(text) -> int | None:
    if text is None:
        return None
    try:
        n = int(str(text))
    except ValueError:
        raise SweepError(f"--workers: must be an integer >= 1 (got {text!r})") from None
    if n < 1:
        raise SweepError(f"--workers: must be an integer >= 1 (got {n})")
    return n


def run_sweep_command(args) -> int:
    """``sartmd sweep``: load the sweep file and run (or resume) it into ``--out``.

    ``args`` has ``sweep`` (path), ``out`` (path), ``workers`` (str/int or None),
    ``scheduler`` (None, ``"local"`` or an address) and optionally ``file_format`` (None,
    ``"parquet"`` or ``"csv"``).
    """
    workers = _parse_workers(getattr(args, "workers", None))
    scheduler = getattr(args, "scheduler", None) or None
    if workers and scheduler is None:
        import numba

        if workers > numba.config.NUMBA_NUM_THREADS:
            raise SweepError(f"--workers: at most {numba.config.NUMBA_NUM_THREADS} Numba "
                             f"threads here (got {workers}; set NUMBA_NUM_THREADS to raise)")
    run_sweep(load_sweep(args.sweep), args.out, workers=workers, scheduler=scheduler,
              file_format=getattr(args, "file_format", None))
    return 0
