"""The notebooks run top to bottom, headless, and fail the suite on any error."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 5


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path):
    book = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in book.cells if c.cell_type == "code"), (
        "store notebooks without outputs"
    )
    client = NotebookClient(
        book, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()  # raises CellExecutionError on the first failing cell
    errors = [
        o
        for c in book.cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type == "error"
    ]
    assert not errors
    # run where it lives, a notebook leaves nothing for git: its files go to outputs/ (ignored)
    left = [
        p for p in tmp_path.rglob("*") if p.is_file() and p.parts[len(tmp_path.parts)] != "outputs"
    ]
    assert not left, left
    ignored = (Path(__file__).resolve().parents[1] / ".gitignore").read_text().split()
    assert "/notebooks/outputs/" in ignored
