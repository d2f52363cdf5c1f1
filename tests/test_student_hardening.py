"""The student builder cannot destroy the solutions (issue 22).

Each case runs the command's entry point on a folder of small notebooks and asserts its one
line on standard error, its exit status, that nothing was written and that no file of the
input changed. The reproducers of the issue come first in each list; the rest are their class.
"""

import hashlib
import os
from pathlib import Path

import nbformat
import pytest

from formation_lib.course import student

PROG = "python -m formation_lib.course.student"
SOLUTION_LINE = "answer = 2 * x"
GOOD_SOLUTION = f"x = 1\n### BEGIN SOLUTION\n{SOLUTION_LINE}\n### END SOLUTION\nprint(answer)"
CHECK = 'assert abs(answer - 2) < 1e-12\nprint("Exercise 7.1: correct")'


def _cells(solution=GOOD_SOLUTION, extra=()):
    """The cells of a good one-exercise notebook, ``extra`` ``(index, kind, source, tags)`` added."""
    cells = [
        ["markdown", "# 07 · A title", None],
        ["markdown", "### Exercise 7.1 — Double it", None],
        ["code", solution, ["solution"]],
        ["code", CHECK, ["check"]],
    ]
    for index, kind, source, tags in extra:
        cells.insert(index, [kind, source, tags])
    return cells


def _notebook(cells):
    nb = nbformat.v4.new_notebook()
    make = {"markdown": nbformat.v4.new_markdown_cell, "code": nbformat.v4.new_code_cell}
    make["raw"] = nbformat.v4.new_raw_cell
    for kind, source, tags in cells:
        cell = make[kind](source)
        if tags:
            cell.metadata["tags"] = tags
        nb.cells.append(cell)
    return nb


def _tree(root):
    """Every entry under ``root``: path -> what it is (a link's target, a file's digest)."""
    found = {}
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            path = Path(folder, name)
            if path.is_symlink():
                found[path] = "-> " + os.readlink(path)
            elif path.is_file():
                found[path] = hashlib.sha256(path.read_bytes()).hexdigest()
            else:
                found[path] = "folder"
    return found


def _refused(capsys, root, out, notebooks):
    """Run the command; assert it refused in one line and changed nothing under ``root``."""
    before = _tree(root)
    status = student.main(["--out", str(out), "--notebooks", str(notebooks)])
    stdout, err = capsys.readouterr()
    assert status == 2 and stdout == ""
    assert err.startswith(f"{PROG}: error: ") and err.endswith("\n") and err.count("\n") == 1, err
    assert _tree(root) == before  # nothing written, nothing of the input changed
    return err


@pytest.fixture
def course(tmp_path):
    """A folder ``notebooks`` of two good notebooks, one of them a link into another folder."""
    notebooks = tmp_path / "notebooks"
    notebooks.mkdir()
    nbformat.write(_notebook(_cells()), notebooks / "07_demo.ipynb")
    (tmp_path / "elsewhere").mkdir()
    nbformat.write(_notebook(_cells()[:1]), tmp_path / "elsewhere" / "08_plain.ipynb")
    (notebooks / "08_plain.ipynb").symlink_to(tmp_path / "elsewhere" / "08_plain.ipynb")
    return notebooks


# -- the output folder ------------------------------------------------------------------------


def _link(path, target):
    path.symlink_to(target)
    return path


FOLDERS = {
    # the reproducers: out is the notebooks folder, or a link to it
    "the folder itself": ("out is the notebooks folder", lambda nb: nb),
    "a link to it": ("out is the notebooks folder", lambda nb: _link(nb.parent / "link", nb)),
    # the class: other spellings, inside, holding, a link to inside, a notebook's own file
    "another spelling": ("out is the notebooks folder", lambda nb: nb / ".." / nb.name / "."),
    "a relative path": ("out is the notebooks folder", lambda nb: Path(os.path.relpath(nb))),
    "a link to a link": (
        "out is the notebooks folder",
        lambda nb: _link(nb.parent / "l2", _link(nb.parent / "l1", nb)),
    ),
    "a new folder inside": ("out is inside the notebooks folder", lambda nb: nb / "student"),
    "an old folder inside": (
        "out is inside the notebooks folder",
        lambda nb: (nb / "old").mkdir() or nb / "old",
    ),
    "a link to inside": (
        "out is inside the notebooks folder",
        lambda nb: _link(nb.parent / "in", nb / "deep" / "er"),
    ),
    "its parent": ("out holds the notebooks folder", lambda nb: nb.parent),
    "its grandparent": ("out holds the notebooks folder", lambda nb: nb.parent.parent),
    "the folder a notebook links to": (
        "out's 08_plain.ipynb is the notebook 08_plain.ipynb itself",
        lambda nb: nb.parent / "elsewhere",
    ),
    "a folder linking to a notebook": (
        "out's 07_demo.ipynb is the notebook 07_demo.ipynb itself",
        lambda nb: (
            _link((nb.parent / "o").mkdir() or nb.parent / "o" / "07_demo.ipynb", nb / "07_demo.ipynb").parent
        ),
    ),
    "a hard link to a notebook": (
        "out's 07_demo.ipynb is the notebook 07_demo.ipynb itself",
        lambda nb: (
            os.link(nb / "07_demo.ipynb", (nb.parent / "h").mkdir() or nb.parent / "h" / "07_demo.ipynb")
            or nb.parent / "h"
        ),
    ),
}


@pytest.mark.parametrize("case", sorted(FOLDERS))
def test_an_output_folder_that_overlaps_the_notebooks_is_refused(case, course, capsys, monkeypatch):
    monkeypatch.chdir(course.parent)
    why, make = FOLDERS[case]
    out = make(course)
    err = _refused(capsys, course.parent, out, course)
    expected = f"out {str(out)!r}, notebooks {str(course)!r}: {why}; the student edition needs a folder apart"
    assert expected in err and err.endswith("or it would overwrite their solutions\n"), err


def test_a_folder_apart_is_written_and_the_notebooks_keep_their_solutions(course, capsys):
    before = _tree(course.parent / "elsewhere") | _tree(course)
    out = course.parent / "student"
    assert student.main(["--out", str(out), "--notebooks", str(course)]) == 0
    assert capsys.readouterr().err == ""
    assert _tree(course.parent / "elsewhere") | _tree(course) == before
    assert "### BEGIN SOLUTION" in (course / "07_demo.ipynb").read_text()
    assert "### BEGIN SOLUTION" not in (out / "07_demo.ipynb").read_text()
    # a folder beside the notebooks whose name starts like theirs is apart from them
    assert student.main(["--out", str(course) + "-student", "--notebooks", str(course)]) == 0
