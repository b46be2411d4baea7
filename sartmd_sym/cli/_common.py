"""What every command module shares: the parser class, `UsageError`, writing an output file."""

from __future__ import annotations

import argparse
from pathlib import Path


class UsageError(Exception):
    """Bad input from the user that no library layer reports: one line, exit code 2."""


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors raise `UsageError` (one line, exit 2) instead of
    printing the usage and exiting; subparsers inherit the class."""

    def error(self, message: str):
        raise UsageError(f"{message} (see `{self.prog} --help`)")


def one_line(err: BaseException) -> str:
    """``err`` as one line; an ``OSError`` as ``<file>: <reason>``."""
    if isinstance(err, OSError) and err.filename is not None and err.strerror:
        text = f"{err.filename}: {err.strerror}"
    else:
        text = str(err) or type(err).__name__
    return " ".join(text.split())


def write_output(flag: str, path, text: str, label: str | None = None) -> Path:
    """Write ``text`` to ``path`` (parents created) for the option ``flag``; print
    ``<label>: <path>`` (label default: the flag).

    Raises `UsageError` ``--<flag>: cannot write <path>: <reason>`` when it cannot.
    """
    out = Path(path)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text, encoding="utf-8")
    except OSError as err:
        raise UsageError(f"--{flag}: cannot write {path}: {err.strerror or err}") from None
    print(f"{label or flag}: {out}")
    return out
