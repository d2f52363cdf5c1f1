"""The course edition: the exercises of the notebooks and their student edition.

The student edition of every notebook is built once into a temporary folder, by the command
itself. It must hold no line of any solution, keep every check cell as it is and change
nothing else. The checks must not be vacuous: each exercise's check is run after the
student's version of its solution cell (which raises NotImplementedError) and must fail, and
after the full solution with each answer replaced by a wrong value, and must fail with an
AssertionError. The notebooks run in this process, with ``FORMATION_LAB_SHORT=1`` as in
``tests/test_notebooks.py``, up to their last check cell.
"""

import ast
import contextlib
import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import matplotlib.pyplot as plt
import nbformat
import numpy as np
import pytest
import sympy as sp

from formation_lib.course import student

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
ALL = sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))
#: Notebooks that must hold at least one exercise, each of whose checks is shown not to be
#: vacuous below.
EXERCISED = sorted(p.name for p in NOTEBOOKS.glob("[01][0-9]_*.ipynb") if int(p.name[:2]) <= 12)
# every chapter of the course, 01-12; 14 (the paper's run in IR-SIM) is an appendix beside it


def _read(path):
    return nbformat.read(path, as_version=4)


def _tags(cell):
    return cell.metadata.get("tags", [])


def _solution_lines(source):
    """The lines strictly between the BEGIN and END markers."""
    lines, inside = [], False
    for line in source.splitlines():
        if line.strip() == student.BEGIN:
            inside = True
        elif line.strip() == student.END:
            inside = False
        elif inside:
            lines.append(line)
    return lines


@pytest.fixture(scope="module")
def edition(tmp_path_factory):
    """The command's student edition of every notebook: ``(folder, stdout lines)``."""
    out = tmp_path_factory.mktemp("student")
    run = subprocess.run(
        [sys.executable, "-m", "formation_lib.course.student", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""
    return out, run.stdout.splitlines()


def test_the_command_writes_every_notebook_and_says_so(edition):
    out, lines = edition
    assert sorted(p.name for p in out.glob("*.ipynb")) == ALL
    assert len(lines) == len(ALL)
    for name, line in zip(ALL, lines):
        count = sum(c.cell_type == "code" and "solution" in _tags(c) for c in _read(NOTEBOOKS / name).cells)
        assert line == f"{name}: {count} exercise{'' if count == 1 else 's'} -> {out / name}"


@pytest.mark.parametrize("name", ALL)
def test_no_solution_line_remains_and_nothing_else_changes(edition, name):
    full, mine = _read(NOTEBOOKS / name), _read(edition[0] / name)
    nbformat.validate(mine)
    assert len(mine.cells) == len(full.cells)
    public = set()  # lines a reader sees outside the solution blocks
    secret = []
    for cell in full.cells:
        inner = _solution_lines(cell.source) if "solution" in _tags(cell) else []
        secret += [line.strip() for line in inner if line.strip()]
        public |= {line.strip() for line in cell.source.splitlines() if line not in inner}
    seen = {line.strip() for cell in mine.cells for line in cell.source.splitlines()}
    leaked = [line for line in secret if line not in public and line in seen]
    assert leaked == [], f"solution lines left in the student edition: {leaked[:3]}"
    assert set(mine.metadata) <= {"kernelspec", "language_info"}  # no widget state, no other text
    for a, b in zip(full.cells, mine.cells):
        assert b.cell_type == a.cell_type and b.metadata == a.metadata and b.get("id") == a.get("id")
        assert "attachments" not in b
        if b.cell_type == "code":
            assert b.outputs == [] and b.execution_count is None
        if "solution" in _tags(a):
            assert student.BEGIN not in b.source and student.END not in b.source
            assert "raise NotImplementedError()" in b.source
            kept = [line for line in a.source.splitlines() if line not in _solution_lines(a.source)]
            kept = [line for line in kept if line.strip() not in (student.BEGIN, student.END)]
            assert [line for line in b.source.splitlines() if line.strip() not in student.PLACEHOLDER] == kept
        elif "answer" in _tags(a):
            assert b.source == student.TEXT_STUB  # the model answer is left out
        else:
            assert b.source == a.source  # check cells among them, unchanged


@pytest.mark.parametrize("name", EXERCISED)
def test_notebook_has_exercises(name):
    nb = _read(NOTEBOOKS / name)
    _, count = student.student_notebook(nb, name)
    assert count >= 1
    checks = [c for c in nb.cells if "check" in _tags(c)]
    assert len(checks) == count
    for cell in checks:
        assert "assert " in cell.source


# -- the checks are not vacuous ---------------------------------------------------------------


def _stored(source):
    """Names a piece of code assigns."""
    return {
        n.id for n in ast.walk(ast.parse(source)) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)
    }


def _defined(source):
    """Names of the functions a piece of code defines (a solution block may be a function's body)."""
    return {n.name for n in ast.walk(ast.parse(source)) if isinstance(n, ast.FunctionDef)}


def _loaded(source):
    return {
        n.id for n in ast.walk(ast.parse(source)) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)
    }


def _wrong(value):
    """A value that a check with tight tolerances must reject in place of ``value``."""
    if isinstance(value, sp.Basic):
        return 2 * value + 1
    if callable(value):  # a function the student writes: the same calls, wrong results
        return lambda *args, **kwargs: _wrong(value(*args, **kwargs))
    if isinstance(value, (bool, np.bool_)):
        return not value
    if isinstance(value, str):
        return f"not {value}"
    if isinstance(value, (int, float, np.number, np.ndarray)):
        return np.asarray(value, dtype=float) * 1.5 + 1.0
    if isinstance(value, (tuple, list)):
        return type(value)(_wrong(v) for v in value)
    raise TypeError(f"no wrong value for a {type(value).__name__}")


def _run(source, namespace):
    with contextlib.redirect_stdout(io.StringIO()) as out:
        exec(compile(source, "<cell>", "exec"), namespace)
    return out.getvalue()


def _exercises(name):
    cells = _read(NOTEBOOKS / name).cells
    return [i for i, c in enumerate(cells) if c.cell_type == "code" and "solution" in _tags(c)]


@pytest.mark.parametrize("name", EXERCISED)
def test_checks_fail_for_a_missing_or_wrong_answer(name, monkeypatch):
    monkeypatch.setenv("FORMATION_LAB_SHORT", "1")
    monkeypatch.chdir(NOTEBOOKS)
    cells = _read(NOTEBOOKS / name).cells
    mine, _ = student.student_notebook(_read(NOTEBOOKS / name), name)
    namespace = {"__name__": "__main__"}
    done = 0
    try:
        for index in _exercises(name):
            for cell in cells[done:index]:
                if cell.cell_type == "code":
                    _run(cell.source, namespace)
            solution, check = cells[index].source, cells[index + 1].source
            label = check.strip().splitlines()[-1]

            # the student's cell raises, and the check then fails too (no name it tests is bound yet)
            missing = dict(namespace)
            with pytest.raises(NotImplementedError):
                _run(mine.cells[index].source, missing)
            with pytest.raises(Exception) as failed:
                _run(check, missing)
            # a function left as its stub raises in the check, and that fails it too
            if not _defined(solution):
                assert not isinstance(failed.value, NotImplementedError), label

            # the full solution passes its check ...
            _run(solution, namespace)
            right = dict(namespace)
            assert _run(check, dict(right)).strip().endswith(label[len('print("') : -len('")')])
            # ... and each answer, made wrong alone, fails it. The answers are the names the
            # solution block assigns and the check or the rest of the cell (a print) reads.
            block = _solution_lines(solution)
            rest = "\n".join(line for line in solution.splitlines() if line not in block)
            rest = rest.replace(student.BEGIN, "").replace(student.END, "")
            named = _stored(textwrap.dedent("\n".join(block))) | _defined(solution)
            answers = sorted(named & (_loaded(check) | _loaded(rest)))
            assert answers, f"{label}: the check reads none of the solution's names"
            unchecked = [a for a in answers if a not in _loaded(check)]
            assert not unchecked, f"{label}: the cell shows {unchecked} but the check does not test them"
            for answer in answers:
                wrong = dict(right, **{answer: _wrong(right[answer])})
                with pytest.raises(AssertionError):
                    _run(check, wrong)
            _run(check, namespace)
            done = index + 2
    finally:
        plt.close("all")


# -- the convention, and bad input ------------------------------------------------------------


def _notebook(*cells):
    nb = nbformat.v4.new_notebook()
    for kind, source, tags in cells:
        cell = (nbformat.v4.new_markdown_cell if kind == "md" else nbformat.v4.new_code_cell)(source)
        if tags:
            cell.metadata["tags"] = tags
        nb.cells.append(cell)
    return nb


GOOD_SOLUTION = "x = 1\n### BEGIN SOLUTION\nanswer = 2 * x\n    ### END SOLUTION\nprint(answer)"
GOOD = [
    ("md", "# 07 · A title", None),
    ("md", "### Exercise 7.1 — Double it", None),
    ("code", GOOD_SOLUTION, ["solution"]),
    ("code", 'assert abs(answer - 2) < 1e-12\nprint("Exercise 7.1: correct")', ["check"]),
]


def test_a_solution_block_becomes_the_placeholder():
    nb = _notebook(*GOOD)
    nb.cells[2].outputs = [nbformat.v4.new_output("stream", text="2\n")]
    nb.cells[2].execution_count = 3
    out, count = student.student_notebook(nb, "07_demo.ipynb")
    assert count == 1
    assert out.cells[2].source == "x = 1\n# YOUR CODE HERE\nraise NotImplementedError()\nprint(answer)"
    assert out.cells[2].outputs == [] and out.cells[2].execution_count is None
    assert nb.cells[2].execution_count == 3  # the input is not changed
    assert out.cells[3].source == nb.cells[3].source
    indented = "def f():\n    ### BEGIN SOLUTION\n    return 1\n    ### END SOLUTION\n"
    assert (
        student.strip_solution(indented)
        == "def f():\n    # YOUR CODE HERE\n    raise NotImplementedError()\n"
    )
    two = "### BEGIN SOLUTION\na = 1\n### END SOLUTION\nb = 2\n### BEGIN SOLUTION\nc = 3\n### END SOLUTION"
    assert student.strip_solution(two).count("raise NotImplementedError()") == 1 + 1


@pytest.mark.parametrize(
    "change, message",
    [
        (
            lambda c: c.__setitem__(2, ("code", "### BEGIN SOLUTION\nanswer = 2", ["solution"])),
            "without '### END",
        ),
        (
            lambda c: c.__setitem__(2, ("code", "answer = 2\n### END SOLUTION", ["solution"])),
            "without '### BEGIN",
        ),
        (lambda c: c.__setitem__(2, ("code", "answer = 2", ["solution"])), "holds no '### BEGIN SOLUTION'"),
        (
            lambda c: c.__setitem__(
                2, ("code", "## BEGIN SOLUTION\nanswer = 2\n### END SOLUTION", ["solution"])
            ),
            "must read",
        ),
        (
            lambda c: c.__setitem__(
                2, ("code", "### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION", ["solution"])
            ),
            "inside a solution block",
        ),
        (lambda c: c.__setitem__(2, ("code", GOOD_SOLUTION, None)), "not tagged 'solution'"),
        (lambda c: c.pop(3), "followed by its 'check' cell"),
        (lambda c: c.pop(1), "its own '### Exercise"),
        (lambda c: c.insert(2, ("code", "print(1)", ["check"])), "must follow its 'solution' cell"),
        (
            lambda c: c.__setitem__(1, ("md", "### Exercise 7.1 - Double it", None)),
            "must read '### Exercise N.k",
        ),
        (lambda c: c.__setitem__(1, ("md", "### Exercise 6.1 — Double it", None)), "must be numbered 7.k"),
        (lambda c: c.__setitem__(3, ("code", "assert answer == 2", ["check"])), "must end with print"),
        (lambda c: c.__setitem__(1, ("md", "### Exercise 7.1 — Double it", ["solution"])), "only code cells"),
        (lambda c: c.append(("md", "### Exercise 7.2 — Again", None)), "Exercise 7.2 has no solution cell"),
    ],
)
def test_a_notebook_that_breaks_the_convention_is_refused_in_one_line(change, message):
    cells = list(GOOD)
    change(cells)
    with pytest.raises(ValueError, match=message) as refused:
        student.student_notebook(_notebook(*cells), "07_demo.ipynb")
    assert "\n" not in str(refused.value) and "07_demo.ipynb" in str(refused.value)


def _folder(path, **notebooks):
    path.mkdir()
    for name, nb in notebooks.items():
        nbformat.write(nb, path / f"{name}.ipynb")
    return path


def _main(capsys, *argv):
    status = student.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_the_command_refuses_bad_input_in_one_line_and_writes_nothing(tmp_path, capsys):
    good = _notebook(*GOOD)
    broken = _notebook(*GOOD[:2], ("code", "### BEGIN SOLUTION\nanswer = 2", ["solution"]), GOOD[3])
    source = _folder(tmp_path / "notebooks", **{"07_demo": good, "07_broken": broken})
    out = tmp_path / "out"
    status, stdout, err = _main(capsys, "--out", str(out), "--notebooks", str(source))
    assert status == 2 and stdout == ""
    assert err.count("\n") == 1 and "07_broken.ipynb, cell 2" in err and "without '### END SOLUTION'" in err
    assert not out.exists()  # nothing is written while a notebook is bad

    a_file = tmp_path / "a_file"
    a_file.write_text("keep")
    status, stdout, err = _main(
        capsys, "--out", str(a_file), "--notebooks", str(_folder(tmp_path / "ok", d=good))
    )
    assert status == 2 and err.count("\n") == 1 and "out must be a folder" in err
    assert a_file.read_text() == "keep"

    status, _, err = _main(capsys, "--notebooks", str(source))
    assert status == 2 and err.count("\n") == 1 and "--out" in err
    status, _, err = _main(capsys, "--out", str(out), "--notebooks", str(tmp_path / "missing"))
    assert status == 2 and err.count("\n") == 1 and "notebooks must be a folder" in err
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "x.ipynb").write_text("{ not json")
    status, _, err = _main(capsys, "--out", str(out), "--notebooks", str(tmp_path / "junk"))
    assert status == 2 and err.count("\n") == 1 and "x.ipynb: not a valid notebook" in err


def test_the_command_writes_a_good_folder(tmp_path, capsys):
    source = _folder(tmp_path / "notebooks", **{"07_demo": _notebook(*GOOD), "08_plain": _notebook(GOOD[0])})
    out = tmp_path / "deep" / "out"
    status, stdout, err = _main(capsys, "--out", str(out), "--notebooks", str(source))
    assert status == 0 and err == ""
    assert stdout.splitlines() == [
        f"07_demo.ipynb: 1 exercise -> {out / '07_demo.ipynb'}",
        f"08_plain.ipynb: 0 exercises -> {out / '08_plain.ipynb'}",
    ]
    assert "raise NotImplementedError()" in _read(out / "07_demo.ipynb").cells[2].source
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary file left
    assert os.path.getsize(out / "08_plain.ipynb") > 0


#: Notebooks laid out as course material: title, learning goals, imports first, takeaways last.
SCAFFOLDED = sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))  # every notebook: the course form


@pytest.mark.parametrize("name", SCAFFOLDED)
def test_notebook_reads_as_a_chapter(name):
    cells = _read(NOTEBOOKS / name).cells
    first = cells[0].source
    assert cells[0].cell_type == "markdown" and first.startswith(f"# {name[:2]} · ")
    goals = first.split("**Learning goals.**", 1)[1]
    assert 3 <= sum(line.startswith("- ") for line in goals.splitlines()) <= 4
    code = [c for c in cells if c.cell_type == "code"]
    for cell in code[1:]:
        if "remove-cell" in _tags(cell):
            continue  # a cell the book hides, which picks the run sizes, imports what it uses
        imports = [n for n in ast.walk(ast.parse(cell.source)) if isinstance(n, (ast.Import, ast.ImportFrom))]
        assert not imports, f"an import after the first code cell: {cell.source.splitlines()[0]}"
    # the exercises, if any, come after the takeaways in a section of their own, so that a
    # student's Run All renders every figure whatever the state of the answers
    graded = {"solution", "check", "answer"}
    starts = [
        i for i, c in enumerate(cells) if c.source.startswith("## Exercises") and c.cell_type == "markdown"
    ]
    if starts:
        (start,) = starts
        for cell in cells[start + 1 :]:
            assert cell.source.startswith("### Exercise") or graded & set(_tags(cell))
        cells = cells[:start]
    assert not [c for c in cells if graded & set(_tags(c))], "an exercise before the end"
    last = cells[-1]
    assert last.cell_type == "markdown" and last.source.startswith("## Takeaways\n")
    assert 3 <= sum(line.startswith("- ") for line in last.source.splitlines()) <= 5
