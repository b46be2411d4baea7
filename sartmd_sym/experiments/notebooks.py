"""Execute the notebooks in ``notebooks/`` (``make notebooks``; the tests run them in small mode).

``SARTMD_NOTEBOOK_SIZE=small`` asks each notebook for a reduced problem (fewer seeds, coarser
sweeps); ``full`` (the default here) runs everything. Executed copies go to ``out/notebooks/``;
the notebooks in the repository keep no outputs.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

NOTEBOOK_DIR = Path(__file__).resolve().parents[2] / "notebooks"


def notebook_paths() -> list[Path]:
    return sorted(NOTEBOOK_DIR.glob("[0-9][0-9]_*.ipynb"))


def execute(path: Path, size: str = "full", timeout: int = 1200):
    """Run one notebook top to bottom in a fresh kernel; return the executed notebook."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    old = os.environ.get("SARTMD_NOTEBOOK_SIZE")
    os.environ["SARTMD_NOTEBOOK_SIZE"] = size
    try:
        NotebookClient(nb, timeout=timeout, kernel_name="python3",
                       resources={"metadata": {"path": str(path.parent)}}).execute()
    finally:
        if old is None:
            os.environ.pop("SARTMD_NOTEBOOK_SIZE", None)
        else:
            os.environ["SARTMD_NOTEBOOK_SIZE"] = old
    return nb


def main(argv: list[str] | None = None) -> int:
    import nbformat

    size = os.environ.get("SARTMD_NOTEBOOK_SIZE", "full")
    out = Path("out/notebooks")
    out.mkdir(parents=True, exist_ok=True)
    for path in notebook_paths():
        nb = execute(path, size)
        nbformat.write(nb, out / path.name)
        print(f"executed {path.name} ({size}) -> {out / path.name}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
