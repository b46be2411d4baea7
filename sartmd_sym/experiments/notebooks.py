"""Execute the notebooks in ``notebooks/`` (``make notebooks``; the tests run them in small mode)
and render them as Markdown with their figures (``make docs``).

``SARTMD_NOTEBOOK_SIZE=small`` asks each notebook for a reduced problem (fewer seeds, coarser
sweeps); ``full`` (the default here) runs everything. Executed copies go to ``out/notebooks/``;
the notebooks in the repository keep no outputs. ``--markdown DIR`` writes each executed notebook
as ``DIR/<name>.md`` with its images in ``DIR/<name>_files/`` (`to_markdown`), so a reader on
the web sees every plot.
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


#: output MIME types rendered as text, in order of preference (the first present wins)
_TEXT_TYPES = ("text/markdown", "text/plain")
_IMAGE_TYPES = {"image/png": "png", "image/jpeg": "jpg", "image/svg+xml": "svg"}


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


def _latex(text: str) -> str:
    """A LaTeX output (``$\\displaystyle …$`` from SymPy) as a Markdown display-math block."""
    body = text.strip()
    if body.startswith("$$") and body.endswith("$$"):
        body = body[2:-2]
    elif body.startswith("$") and body.endswith("$"):
        body = body[1:-1]
    body = body.strip().removeprefix("\\displaystyle").strip()
    return "$$\n" + body + "\n$$"


def _fence(text: str, lang: str = "") -> list[str]:
    text = text.rstrip("\n")
    ticks = "````" if "```" in text else "```"
    return [f"{ticks}{lang}", text, ticks, ""]


def to_markdown(nb, out_dir: Path, stem: str) -> Path:
    """Write the executed notebook ``nb`` as ``out_dir/<stem>.md``: Markdown cells as they are,
    code cells fenced, their streams and text results as output blocks, LaTeX results as display
    math, their images as files in ``out_dir/<stem>_files/`` linked from the page. Errors are shown as their traceback's last
    line. Returns the page's path."""
    import base64

    out_dir = Path(out_dir)
    files = out_dir / f"{stem}_files"
    if files.exists():
        for old in files.iterdir():
            old.unlink()
    lines = [f"<!-- Rendered by `make docs` from notebooks/{stem}.ipynb (sartmd_sym/experiments/notebooks.py). "
             "DO NOT EDIT. -->", ""]
    n_image = 0
    for index, cell in enumerate(nb.cells):
        source = _text(cell.get("source", ""))
        if cell.cell_type == "markdown":
            lines += [source.rstrip("\n"), ""]
            continue
        if cell.cell_type != "code" or not source.strip():
            continue
        lines += _fence(source, "python")
        for out in cell.get("outputs", []):
            kind = out.get("output_type")
            if kind == "stream":
                lines += _fence(_text(out.get("text", "")))
            elif kind == "error":
                lines += _fence(f"{out.get('ename', 'Error')}: {out.get('evalue', '')}")
            elif kind in ("execute_result", "display_data"):
                data = out.get("data", {})
                if "text/latex" in data:  # SymPy's printing: math GitHub renders, not a picture of it
                    lines += [_latex(_text(data["text/latex"])), ""]
                    continue
                image = next((m for m in _IMAGE_TYPES if m in data), None)
                if image is not None:
                    n_image += 1
                    files.mkdir(parents=True, exist_ok=True)
                    name = f"cell{index:02d}_{n_image}.{_IMAGE_TYPES[image]}"
                    payload = _text(data[image])
                    blob = payload.encode() if image == "image/svg+xml" else base64.b64decode(payload)
                    (files / name).write_bytes(blob)
                    lines += [f"![output of cell {index}]({stem}_files/{name})", ""]
                    continue
                text = next((m for m in _TEXT_TYPES if m in data), None)
                if text == "text/markdown":
                    lines += [_text(data[text]).rstrip("\n"), ""]
                elif text is not None:
                    lines += _fence(_text(data[text]))
    page = out_dir / f"{stem}.md"
    out_dir.mkdir(parents=True, exist_ok=True)
    page.write_text("\n".join(lines).rstrip("\n") + "\n", encoding="utf-8")
    return page


def main(argv: list[str] | None = None) -> int:
    """``python -m sartmd_sym.experiments.notebooks [--markdown DIR]``: execute every notebook at
    ``$SARTMD_NOTEBOOK_SIZE`` (default full) into ``out/notebooks/``, and with ``--markdown``
    render each as Markdown with its figures into DIR."""
    import nbformat

    args = sys.argv[1:] if argv is None else argv
    markdown = Path(args[args.index("--markdown") + 1]) if "--markdown" in args else None
    size = os.environ.get("SARTMD_NOTEBOOK_SIZE", "full")
    out = Path("out/notebooks")
    out.mkdir(parents=True, exist_ok=True)
    for path in notebook_paths():
        nb = execute(path, size)
        nbformat.write(nb, out / path.name)
        print(f"executed {path.name} ({size}) -> {out / path.name}")
        if markdown is not None:
            print(f"rendered {path.name} -> {to_markdown(nb, markdown, path.stem)}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
