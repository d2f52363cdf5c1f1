"""The graded course with nbgrader itself: the course folder written by
``python -m formation_lib.course.nbgrader_course``, the release version of three chapters made
by ``nbgrader generate_assignment``, one correct and one wrong submission of each (every
exercise filled in with a wrong method of tests/exercise_cases.py) autograded by
``nbgrader autograde`` in a temporary course folder with its own database, and the scores
read from that database: full marks for the correct submission, and each exercise's points
lost by the wrong one. The kernels run with ``FORMATION_LAB_SHORT=1``.
"""

import os
import re
import subprocess
import sys

import nbformat
import pytest
from exercise_cases import WRONG, fill, solution_block

from formation_lib.course import nbgrader_course, student

pytest.importorskip("nbgrader")
from nbgrader.api import Gradebook  # noqa: E402

#: Three chapters: 02 with two exercises of two kinds (a number read off a run, a function the
#: check tries on numbers of its own), 03 with two numerical exercises on given data, 08 with
#: a function tried on points of the check's own and a closed form checked against the
#: library's enclosing methods.
CHAPTERS = ("02_formation_exact", "03_ellipse_heuristic", "08_enclosing_methods")
#: The wrong method each wrong submission uses, per exercise.
CHOSEN = {
    "2.1": "rotated the wrong way",
    "2.2": "2 sigma^2",
    "3.1": "eq. (22) forgotten",
    "3.2": "b = |y'|",
    "8.1": "not rotated",
    "8.2": "the inscribed ellipse",
}
#: A third submission of 02, wrong in its first exercise only: it loses that exercise's points alone.
PARTLY = {"2.1"}


def _nbgrader(course, *args):
    env = {**nbgrader_course.nbgrader_env(), "FORMATION_LAB_SHORT": "1"}
    run = subprocess.run(
        [sys.executable, "-m", "nbgrader", *args],
        cwd=course,
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    return run


def _submit(course, chapter, who, blocks):
    """Student ``who``'s submission of ``chapter``: the release version with each solution
    region filled in with ``blocks[label]``, each written answer with some text."""
    nb = nbformat.read(course / "release" / chapter / f"{chapter}.ipynb", as_version=4)
    label = None
    for cell in nb.cells:
        marks = cell.metadata.get("nbgrader", {})
        found = student.HEADING.match(cell.source) if cell.cell_type == "markdown" else None
        if found:
            label = f"{int(found.group(1))}.{int(found.group(2))}"
        elif marks.get("solution") and cell.cell_type == "code":
            cell.source = fill(cell.source, blocks[label])
        elif marks.get("solution"):
            cell.source = "The turn rate is the leader's."
    folder = course / "submitted" / who / chapter
    folder.mkdir(parents=True)
    nbformat.write(nb, folder / f"{chapter}.ipynb")


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """The course folder after autograding: ``(folder, {chapter: {grade_id: points}})``."""
    course = tmp_path_factory.mktemp("course")
    points = nbgrader_course.build_course(course)
    for chapter in CHAPTERS:
        nbgrader_course.generate_assignment(course, chapter)
        source = nbformat.read(course / "source" / chapter / f"{chapter}.ipynb", as_version=4)
        right, label = {}, None
        for cell in source.cells:
            found = student.HEADING.match(cell.source) if cell.cell_type == "markdown" else None
            if found:
                label = f"{int(found.group(1))}.{int(found.group(2))}"
            elif "solution" in cell.metadata.get("tags", []):
                right[label] = solution_block(cell.source)
        _submit(course, chapter, "correct", right)
        _submit(course, chapter, "wrong", {label: WRONG[label][CHOSEN[label]] for label in right})
        if PARTLY & set(right):
            partly = {
                label: WRONG[label][CHOSEN[label]] if label in PARTLY else block
                for label, block in right.items()
            }
            _submit(course, chapter, "partly", partly)
        _nbgrader(course, "autograde", chapter, "--create")
    return course, points


def test_the_course_folder_holds_every_chapter_with_its_config(graded):
    course, points = graded
    assert (course / "nbgrader_config.py").is_file()
    chapters = sorted(p.stem for p in student.NOTEBOOKS.glob("*.ipynb"))
    assert sorted(points) == chapters
    for chapter in chapters:
        assert (course / "source" / chapter / f"{chapter}.ipynb").is_file()
    assert all(points[c] for c in CHAPTERS)


def test_the_release_shows_no_solution_and_locks_the_checks(graded):
    course, _ = graded
    for chapter in CHAPTERS:
        release = nbformat.read(course / "release" / chapter / f"{chapter}.ipynb", as_version=4)
        mine, _ = student.student_notebook(
            nbformat.read(student.NOTEBOOKS / f"{chapter}.ipynb", as_version=4)
        )
        text = "\n".join(cell.source for cell in release.cells)
        assert "BEGIN SOLUTION" not in text and "END SOLUTION" not in text
        # the same code a student gets from make student
        assert [c.source for c in release.cells] == [c.source for c in mine.cells]
        checks = [c for c in release.cells if "check" in c.metadata.get("tags", [])]
        assert checks and all(
            c.metadata.nbgrader["locked"] and c.metadata.nbgrader["points"] > 0 for c in checks
        )


def _scores(course, chapter, who):
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gradebook:
        notebook = gradebook.find_submission_notebook(chapter, chapter, who)
        return {g.name: (g.auto_score, g.max_score) for g in notebook.grades}


@pytest.mark.parametrize("chapter", CHAPTERS)
def test_the_correct_submission_gets_full_marks_and_each_wrong_method_loses_its_points(graded, chapter):
    course, points = graded
    right, wrong = _scores(course, chapter, "correct"), _scores(course, chapter, "wrong")
    checks = {name: value for name, value in points[chapter].items() if name.startswith("check-")}
    assert checks
    for name, value in checks.items():
        assert right[name] == (value, value), f"{chapter}: the correct submission loses points at {name}"
        assert wrong[name] == (0, value), f"{chapter}: the wrong method of {name} keeps its points"
    for name in set(points[chapter]) - set(checks):  # written answers wait for the teacher
        assert right[name][0] is None and wrong[name][0] is None


def test_a_submission_wrong_in_one_exercise_loses_that_exercises_points_alone(graded):
    course, points = graded
    (chapter,) = [
        c for c in CHAPTERS if any(f"check-{label.replace('.', '_')}" in points[c] for label in PARTLY)
    ]
    scores = _scores(course, chapter, "partly")
    for name, value in points[chapter].items():
        if name.startswith("check-"):
            lost = name.removeprefix("check-").replace("_", ".") in PARTLY
            assert scores[name] == ((0 if lost else value), value), f"{name}: {scores[name]}"


def test_a_notebook_that_breaks_the_convention_is_refused_in_one_line(tmp_path):
    notebooks = tmp_path / "notebooks"
    notebooks.mkdir()
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell("### Exercise 7.1 — A task"),
        nbformat.v4.new_code_cell("x = 1"),
    ]
    nb.cells[1].metadata["tags"] = ["solution"]
    nbformat.write(nb, notebooks / "07_demo.ipynb")
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "formation_lib.course.nbgrader_course",
            "--out",
            str(tmp_path / "c"),
            "--notebooks",
            str(notebooks),
        ],
        capture_output=True,
        text=True,
        env={**os.environ},
    )
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.count("\n") == 1 and re.search(r"07_demo.ipynb, cell 1 .*solution", run.stderr)
    assert not (tmp_path / "c").exists()


def test_every_chapter_has_two_graded_exercises_whose_wrong_methods_are_written_down(tmp_path):
    points = nbgrader_course.build_course(tmp_path / "course")
    chapters = [chapter for chapter in points if 1 <= int(chapter[:2]) <= 12]
    assert len(chapters) == 12
    labels = set()
    for chapter in chapters:
        checks = {
            name.removeprefix("check-").replace("_", ".")
            for name in points[chapter]
            if name.startswith("check-")
        }
        assert len(checks) >= 2, f"{chapter}: {len(checks)} graded exercise(s), the course asks for two"
        assert checks & set(WRONG), (
            f"{chapter}: no exercise whose wrong methods tests/exercise_cases.py lists"
        )
        labels |= checks
    assert set(WRONG) <= labels, f"wrong methods of no exercise: {sorted(set(WRONG) - labels)}"
