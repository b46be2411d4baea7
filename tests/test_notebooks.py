"""Every notebook executes top to bottom (small mode), imports only the public API, keeps no outputs."""

import json

import pytest

from sartmd_sym.experiments.notebooks import execute, notebook_paths

PATHS = notebook_paths()


def test_there_are_notebooks():
    # numbered from 01, each number once; gaps are allowed
    numbers = [int(p.name[:2]) for p in PATHS]
    assert numbers[0] == 1 and numbers == sorted(set(numbers))
    assert len(PATHS) >= 2


@pytest.mark.slow
@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_executes(path):
    nb = execute(path, size="small", timeout=600)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_is_stripped_and_uses_the_public_api(path):
    nb = json.loads(path.read_text())
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            assert cell.get("outputs") == [] and cell.get("execution_count") is None
            src = "".join(cell["source"])
            assert "LagrangesMethod(" not in src and "dynamicsymbols(" not in src  # no model logic


def test_markdown_export_writes_cells_outputs_and_images(tmp_path):
    """`to_markdown` of a hand-built executed notebook: Markdown as is, code fenced, a stream and
    a text result as output blocks, a PNG as a file linked from the page, SymPy's LaTeX as display
    math (not its PNG), an error's last line."""
    import base64

    import nbformat

    from sartmd_sym.experiments.notebooks import to_markdown

    png = base64.b64decode(
        "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg==")
    v4 = nbformat.v4
    nb = v4.new_notebook(cells=[
        v4.new_markdown_cell("# Title\n\nSome *text*."),
        v4.new_code_cell("print('hi')\n1 + 1", outputs=[
            v4.new_output("stream", name="stdout", text="hi\n"),
            v4.new_output("execute_result", data={"text/plain": "2"}, execution_count=1)]),
        v4.new_code_cell("plot()", outputs=[
            v4.new_output("display_data", data={"image/png": base64.b64encode(png).decode(),
                                                "text/plain": "<Figure>"})]),
        v4.new_code_cell("", outputs=[]),
        v4.new_code_cell("x**2", outputs=[
            v4.new_output("execute_result", data={"text/latex": "$\\displaystyle x^{2}$", "image/png": "AA==",
                                                  "text/plain": "x**2"}, execution_count=2)]),
        v4.new_code_cell("1 / 0", outputs=[
            v4.new_output("error", ename="ZeroDivisionError", evalue="division by zero", traceback=[])]),
    ])
    page = to_markdown(nb, tmp_path, "99_demo")
    assert page == tmp_path / "99_demo.md"
    text = page.read_text(encoding="utf-8")
    body = text.split("\n", 2)[2]  # after the generated-file comment
    assert body == ("# Title\n\nSome *text*.\n\n"
                    "```python\nprint('hi')\n1 + 1\n```\n\n```\nhi\n```\n\n```\n2\n```\n\n"
                    "```python\nplot()\n```\n\n![output of cell 2](99_demo_files/cell02_1.png)\n\n"
                    "```python\nx**2\n```\n\n$$\nx^{2}\n$$\n\n"
                    "```python\n1 / 0\n```\n\n```\nZeroDivisionError: division by zero\n```\n")
    assert (tmp_path / "99_demo_files" / "cell02_1.png").read_bytes() == png
