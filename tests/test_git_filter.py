"""Running a notebook never dirties git: the nbstripout filter that make sets up strips outputs."""

import shutil
import subprocess
import sys
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
NBSTRIPOUT = Path(sys.executable).parent / "nbstripout"


def git(repo, *args):
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True).stdout


def test_a_notebook_with_outputs_is_committed_without_them(tmp_path):
    assert NBSTRIPOUT.exists(), "nbstripout is installed with the project (requirements.txt)"
    repo = tmp_path / "repo"
    repo.mkdir()
    git(repo, "init", "-q")
    shutil.copy(ROOT / ".gitattributes", repo / ".gitattributes")
    # what the Makefile configures in a clone
    git(repo, "config", "filter.nbstripout.clean", str(NBSTRIPOUT))
    git(repo, "config", "filter.nbstripout.smudge", "cat")
    book = nbformat.read(ROOT / "notebooks" / "03_ellipse_heuristic.ipynb", as_version=4)
    for cell in book.cells:
        if cell.cell_type == "code":
            cell.execution_count = 7
            cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text="ran\n")]
    nbformat.write(book, repo / "run.ipynb")
    git(repo, "add", "run.ipynb")
    stored = nbformat.reads(git(repo, "show", ":run.ipynb"), as_version=4)
    code = [c for c in stored.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)
    assert [c.source for c in stored.cells] == [c.source for c in book.cells]  # nothing else changed
    assert "ran" in (repo / "run.ipynb").read_text()  # the working copy keeps its outputs
