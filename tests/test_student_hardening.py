"""The student builder cannot destroy the solutions nor leak them (issue 22).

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


# -- marker lookalikes ------------------------------------------------------------------------

#: The issue's reproducers, then the class: other separators, cases, invisible or look-alike
#: letters, compatibility forms (each must be refused wherever it stands).
LOOKALIKES = [
    "### BEGIN_SOLUTION",
    "# BEGIN-SOLUTION",
    "### BEGIN\u200b SOLUTION",
    "### BEGIN\u200bSOLUTION",
    "### begin solution",
    "### Begin Solution",
    "### BEGIN  SOLUTION",
    "### BEGINSOLUTION",
    "#BEGIN SOLUTION",
    "BEGIN SOLUTION",
    "### BEGIN SOLUTIONS",
    "### BEGIN\tSOLUTION",
    "### BEGIN\u00a0SOLUTION",
    "### BEGIN\u2011SOLUTION",
    "### BEGIN\u2014SOLUTION",
    "### BEGIN SOL\u00adUTION",
    "### BEG\u200dIN SOLUTION",
    "### BEGIN SOLUTION\u200b",
    "\ufeff### BEGIN SOLUTION",
    "### \uff22\uff25\uff27\uff29\uff2e \uff33\uff2f\uff2c\uff35\uff34\uff29\uff2f\uff2e",
    "### B\u0395GIN SOLUTION",
    "### BEGIN S\u041eLUTION",
    "### BE\u0301GIN SOLUTION",
    "### END_SOLUTION",
    "### end-solution",
    "### END\u2060SOLUTION",
]
#: Text that mentions the words but is no marker, and must be accepted.
NOT_MARKERS = [
    "results.append(solution)",
    "backend_solution = 1",
    "# the solution of eq. (1) begins here",
    "# at the end: solution of the system",
    "ending_solution = 2",
]


def _demo(tmp_path, cells):
    notebooks = tmp_path / "notebooks"
    notebooks.mkdir()
    nbformat.write(_notebook(cells), notebooks / "07_demo.ipynb")
    return notebooks


@pytest.mark.parametrize("marker", LOOKALIKES)
def test_a_misspelt_marker_beside_a_valid_block_is_refused(marker, tmp_path, capsys):
    end = marker.replace("BEGIN", "END").replace("begin", "end").replace("Begin", "End")
    solution = f"{marker}\nhidden = 7\n{end}\n{GOOD_SOLUTION}"
    notebooks = _demo(tmp_path, _cells(solution))
    err = _refused(capsys, tmp_path, tmp_path / "out", notebooks)
    assert (
        "07_demo.ipynb, cell 2, line 1: a marker must read '### BEGIN SOLUTION' or '### END SOLUTION'" in err
    )


@pytest.mark.parametrize("marker", LOOKALIKES[:4] + ["### BEGIN SOLUTION", "### END SOLUTION"])
@pytest.mark.parametrize(
    "kind, tags, index",
    [
        ("raw", None, 4),
        ("markdown", None, 4),
        ("markdown", None, 1),
        ("code", None, 4),
        ("code", ["check"], 3),
    ],
)
def test_markers_in_any_cell_but_a_solution_cell_are_refused(marker, kind, tags, index, tmp_path, capsys):
    cells = _cells()
    if tags:  # the check cell itself
        cells[index][1] = f"{marker}\n{CHECK}"
    else:
        cells.insert(index, [kind, f"Some text\n{marker}\nhidden = 7", tags])
    line = 1 if tags else 2
    notebooks = _demo(tmp_path, cells)
    err = _refused(capsys, tmp_path, tmp_path / "out", notebooks)
    assert (
        f"07_demo.ipynb, cell {index}, line {line}: solution markers in a {kind} cell not tagged 'solution'"
        in err
    )


@pytest.mark.parametrize("text", NOT_MARKERS)
def test_words_that_are_no_marker_are_accepted(text, tmp_path, capsys):
    solution = GOOD_SOLUTION.replace("x = 1", f"x = 1\n{text}" if "=" in text else f"x = 1\n# {text}")
    cells = _cells(solution, extra=[(4, "markdown", text, None), (5, "code", f"# {text}", None)])
    notebooks = _demo(tmp_path, cells)
    assert student.main(["--out", str(tmp_path / "out"), "--notebooks", str(notebooks)]) == 0
    assert capsys.readouterr().err == ""


# -- an answer outside its block --------------------------------------------------------------

#: Where the answer can stand outside the solution block: (cells added, cell, line of it).
#: Solution cells are the code cells tagged ``solution`` (the only ones the builder strips),
#: so "an untagged code cell holding the answer" is any other cell repeating a solution line.
ANSWERS = {
    "an untagged code cell after the check": ([(4, "code", SOLUTION_LINE, None)], 4, 1),
    "an untagged code cell before the solution": ([(2, "code", f"y = 3\n{SOLUTION_LINE}", None)], 2, 2),
    "re-spaced": ([(4, "code", "answer=2*x", None)], 4, 1),
    "indented in a function": (
        [(4, "code", f"def f(x):\n    {SOLUTION_LINE}\n    return answer", None)],
        4,
        2,
    ),
    "with a zero-width space": ([(4, "code", "answer = 2\u200b * x", None)], 4, 1),
    "a compatibility form": ([(4, "code", "answer = \uff12 * x", None)], 4, 1),
    "in a Markdown cell": ([(4, "markdown", f"Hint: `{SOLUTION_LINE}` does it.", None)], 4, 1),
    "in a raw cell": ([(4, "raw", SOLUTION_LINE, None)], 4, 1),
    "in a comment of the check cell": ([], 3, 1),
    "outside the block of its own cell": ([], 2, 2),
}


@pytest.mark.parametrize("case", sorted(ANSWERS))
def test_a_solution_line_outside_its_block_is_refused(case, tmp_path, capsys):
    extra, cell, line = ANSWERS[case]
    cells = _cells(extra=extra)
    if case == "in a comment of the check cell":
        cells[3][1] = f"# {SOLUTION_LINE}\n{CHECK}"
    if case == "outside the block of its own cell":
        cells[2][1] = f"x = 1\n{SOLUTION_LINE}\n### BEGIN SOLUTION\n{SOLUTION_LINE}\n### END SOLUTION"
    notebooks = _demo(tmp_path, cells)
    err = _refused(capsys, tmp_path, tmp_path / "out", notebooks)
    origin = 2 + (case == "an untagged code cell before the solution")
    number = 4 if case == "outside the block of its own cell" else 3
    assert (
        f"07_demo.ipynb, cell {cell}, line {line}: " in err
        and f"gives away line {number} of the solution in cell {origin}, and the student edition would" in err
    ), err


@pytest.mark.parametrize(
    "lost, message",
    [
        ("the tag", "cell 2, line 2: solution markers in a code cell not tagged 'solution'"),
        ("the tag and the markers", "cell 3: a 'check' cell must follow its 'solution' cell"),
        ("both tags and the markers", "cell 1: Exercise 7.1 has no solution cell"),
    ],
)
def test_a_solution_cell_that_lost_its_tag_is_refused(lost, message, tmp_path, capsys):
    cells = _cells()
    cells[2][2] = None
    if "markers" in lost:
        cells[2][1] = f"x = 1\n{SOLUTION_LINE}\nprint(answer)"
    if "both" in lost:
        cells[3][2] = None
    err = _refused(capsys, tmp_path, tmp_path / "out", _demo(tmp_path, cells))
    assert f"07_demo.ipynb, {message}" in err, err


def test_an_answer_line_of_five_tokens_is_found_inside_prose_a_shorter_one_only_whole(tmp_path, capsys):
    # five tokens (answer, =, x, +, 1): found inside a longer line
    long_block = "x = 1\n### BEGIN SOLUTION\nanswer = x + 1\n### END SOLUTION\nprint(answer)"
    cells = _cells(long_block, extra=[(4, "markdown", "Write `answer = x + 1`.", None)])
    err = _refused(capsys, tmp_path, tmp_path / "out", _demo(tmp_path, cells))
    assert "cell 4, line 1: 'Write `answer = x + 1`.' gives away line 3 of the solution in cell 2" in err
    # four tokens: found only as a whole line, so code or prose that contains it passes ...
    short = "x = 1\n### BEGIN SOLUTION\nanswer = -x\n### END SOLUTION\nprint(answer)"
    ok = tmp_path / "ok"
    ok.mkdir()
    cells = _cells(
        short, extra=[(4, "markdown", "Write `answer = -x`.", None), (5, "code", "b = answer = -x", None)]
    )
    assert student.main(["--out", str(ok / "out"), "--notebooks", str(_demo(ok, cells))]) == 0
    assert capsys.readouterr().err == ""
    # ... but not whole
    whole = tmp_path / "whole"
    whole.mkdir()
    cells = _cells(short, extra=[(4, "code", "answer = - x", None)])
    err = _refused(capsys, whole, whole / "out", _demo(whole, cells))
    assert "cell 4, line 1: 'answer = - x' gives away line 3 of the solution in cell 2" in err
    # a solution line's code without its comment is found too
    commented = "x = 1\n### BEGIN SOLUTION\nanswer = 2 * x  # eq. (1)\n### END SOLUTION\nprint(answer)"
    bare = tmp_path / "bare"
    bare.mkdir()
    cells = _cells(commented, extra=[(4, "code", SOLUTION_LINE, None)])
    err = _refused(capsys, bare, bare / "out", _demo(bare, cells))
    assert f"cell 4, line 1: {SOLUTION_LINE!r} gives away line 3 of the solution in cell 2" in err
    # ... and lines that tell nothing (keywords, brackets) may repeat anywhere
    block = "x = 1\n### BEGIN SOLUTION\nanswer = 2\nif answer:\n    pass\nelse:\n    pass\nf(\n)\n"
    block += "### END SOLUTION"
    cells = _cells(block, extra=[(4, "code", "if x > 0:\n    pass\nelse:\n    pass\ng(\n)", None)])
    again = tmp_path / "again"
    again.mkdir()
    assert student.main(["--out", str(again / "out"), "--notebooks", str(_demo(again, cells))]) == 0
    assert capsys.readouterr().err == ""


# -- metadata, attachments, widget state ------------------------------------------------------

SECRET = "the-hidden-answer-42"


def test_metadata_attachments_and_widget_state_are_left_out(tmp_path, capsys):
    nb = _notebook(_cells(extra=[(4, "markdown", "![plot](attachment:plot.png)", None)]))
    nb.metadata.update(
        kernelspec={
            "name": "python3",
            "display_name": "Python 3",
            "language": "python",
            "env": {"A": SECRET},
        },
        language_info={"name": "python", "version": SECRET},
        widgets={
            "application/vnd.jupyter.widget-state+json": {
                "state": {"m": {"model_name": "x", "state": {"value": SECRET}}},
                "version_major": 2,
                "version_minor": 0,
            }
        },
        author=SECRET,
    )
    nb.cells[2].metadata.update(tags=["solution", SECRET], note=SECRET, collapsed=False)
    nb.cells[2].metadata["jupyter"] = {"source_hidden": True}
    nb.cells[3].metadata["answer"] = SOLUTION_LINE
    nb.cells[4].attachments = {"plot.png": {"text/plain": SECRET}}
    notebooks = tmp_path / "notebooks"
    notebooks.mkdir()
    nbformat.write(nb, notebooks / "07_demo.ipynb")
    before = _tree(notebooks)
    out = tmp_path / "out"
    assert student.main(["--out", str(out), "--notebooks", str(notebooks)]) == 0
    assert capsys.readouterr().err == ""
    assert _tree(notebooks) == before
    text = (out / "07_demo.ipynb").read_text()
    assert SECRET not in text and SOLUTION_LINE not in text
    mine = nbformat.reads(text, as_version=4)
    nbformat.validate(mine)
    assert mine.metadata == {
        "kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"},
        "language_info": {"name": "python"},
    }
    assert [c.metadata for c in mine.cells] == [{}, {}, {"tags": ["solution"]}, {"tags": ["check"]}, {}]
    assert [sorted(c) for c in mine.cells][4] == ["cell_type", "id", "metadata", "source"]
    assert [c.get("id") for c in mine.cells] == [c.get("id") for c in nb.cells]
