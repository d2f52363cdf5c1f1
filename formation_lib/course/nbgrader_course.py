"""The graded course, laid out for nbgrader: ``python -m formation_lib.course.nbgrader_course --out DIR``
(``make course``).

nbgrader is the grading tool teachers run beside JupyterHub. This writes the folder a teacher
uses as it is::

    DIR/nbgrader_config.py            the course's configuration (its id, its database in DIR)
    DIR/source/<chapter>/<chapter>.ipynb
                                      each notebook with its solutions, its cells marked for nbgrader

A chapter is a notebook's name without ``.ipynb`` (``02_formation_exact``); every notebook of
``notebooks/`` is one, those without exercises too (they are read, not graded). In the folder,
``nbgrader generate_assignment <chapter>`` writes the release version into ``release/``; the
students' work collected into ``submitted/<student>/<chapter>/`` is graded by
``nbgrader autograde <chapter>`` (``--release`` runs ``generate_assignment`` for every chapter
here at once).

The cells follow the exercise convention of :mod:`formation_lib.course.student`, whose marks
become nbgrader's (schema 3):

* the ``### Exercise N.k`` heading: a locked cell (``task-N_k``; a grade id holds no dot), so
  that the task stays as set;
* the cell tagged ``solution``: a solution cell (``solution-N_k``); nbgrader replaces each
  ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` block by ``# YOUR CODE HERE`` and
  ``raise NotImplementedError()``, as the student edition does;
* the cell tagged ``check``: a locked, autograded test cell (``check-N_k``) worth
  :data:`CHECK_POINTS` points;
* a Markdown cell tagged ``answer``: a written answer graded by hand (``answer-N_k``, then
  ``answer-N_k-2`` ...) worth :data:`ANSWER_POINTS` point; the release shows
  ``YOUR ANSWER HERE`` in place of the model answer.

A notebook that breaks the convention is refused as ``make student`` refuses it (the same
checks run first), in one line; nothing is written then. ``DIR`` must be apart from the
notebooks (:mod:`formation_lib.course.apart`).
"""

from __future__ import annotations

import argparse
import copy
import os
import subprocess
import sys
from pathlib import Path

import nbformat

from .._validate import printable
from ..files import atomic_write
from . import student

PROG = "python -m formation_lib.course.nbgrader_course"
CHECK_POINTS = 2  # an autograded check, all or nothing
ANSWER_POINTS = 1  # a written answer, graded by hand
SCHEMA = 3  # nbgrader's cell metadata schema
COURSE_ID = "formation-lab"
CONFIG = '''"""nbgrader's configuration of the formation-lab course (written by {prog})."""

c = get_config()  # noqa: F821 (nbgrader defines it)
c.CourseDirectory.course_id = "{course}"
c.CourseDirectory.db_url = "sqlite:///gradebook.db"
# the chapters' simulations take seconds; a cell may take this long [s] when autograded
c.ExecutePreprocessor.timeout = 600
'''


def chapter_cells(nb, name: str = "notebook"):
    """A copy of the full notebook ``nb`` with nbgrader's marks on its exercise cells, and the
    ids and points of its graded cells: ``(notebook, {grade_id: points})``.

    Raises
    ------
    ValueError
        In one line, if the notebook breaks the exercise convention (see
        :func:`formation_lib.course.student.student_notebook`).
    """
    student.student_notebook(nb, name)  # the convention, and nothing of a solution left elsewhere
    out = copy.deepcopy(nb)
    points, label, answers = {}, None, 0
    for cell in out.cells:
        tags = cell.metadata.get("tags", [])
        found = student.HEADING.match(cell.source) if cell.cell_type == "markdown" else None
        if found:
            label, answers = f"{int(found.group(1))}_{int(found.group(2))}", 0
            cell.metadata["nbgrader"] = _marks(f"task-{label}", locked=True)
        elif student.SOLUTION in tags:
            cell.metadata["nbgrader"] = _marks(f"solution-{label}", solution=True)
        elif student.CHECK in tags:
            grade_id = f"check-{label}"
            cell.metadata["nbgrader"] = _marks(grade_id, grade=True, locked=True, points=CHECK_POINTS)
            points[grade_id] = CHECK_POINTS
        elif student.ANSWER in tags:
            answers += 1
            grade_id = f"answer-{label}" + (f"-{answers}" if answers > 1 else "")
            cell.metadata["nbgrader"] = _marks(grade_id, grade=True, solution=True, points=ANSWER_POINTS)
            points[grade_id] = ANSWER_POINTS
    return out, points


def _marks(grade_id: str, *, grade=False, solution=False, locked=False, points=None) -> dict:
    marks = {
        "grade": grade,
        "grade_id": grade_id,
        "locked": locked,
        "schema_version": SCHEMA,
        "solution": solution,
        "task": False,
    }
    if points is not None:
        marks["points"] = points
    return marks


def build_course(out, notebooks=student.NOTEBOOKS, release: bool = False) -> dict:
    """Write the nbgrader course folder into ``out`` (see the module notes).

    Returns
    -------
    dict
        ``{chapter: {grade_id: points}}``, in name order.

    Raises
    ------
    ValueError
        In one line: ``out`` is a file or not apart from the notebooks, ``notebooks`` holds no
        notebook, or a notebook breaks the exercise convention.
    """
    paths = student.notebook_paths(notebooks, out, "the course needs a folder apart")
    target = Path(out)
    chapters = {}
    for path in paths:
        chapters[path.stem] = chapter_cells(student.load_chapter(path), path.name)
    for chapter, (nb, _) in chapters.items():
        text = nbformat.writes(nb)
        folder = target / "source" / chapter
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write(
            folder / f"{chapter}.ipynb", (text if text.endswith("\n") else text + "\n").encode("utf-8")
        )
    atomic_write(target / "nbgrader_config.py", CONFIG.format(prog=PROG, course=COURSE_ID).encode("utf-8"))
    if release:
        for chapter in chapters:
            generate_assignment(target, chapter)
    return {chapter: points for chapter, (_, points) in chapters.items()}


def nbgrader_env() -> dict:
    """The environment for an nbgrader command: this interpreter's scripts first on the PATH,
    since nbgrader creates its database by running the ``alembic`` command."""
    scripts = str(Path(sys.executable).parent)
    return {**os.environ, "PATH": os.pathsep.join([scripts, os.environ.get("PATH", "")])}


def generate_assignment(course, chapter: str) -> Path:
    """Run ``nbgrader generate_assignment`` for one chapter in the course folder ``course``;
    returns the folder of its release version."""
    run = subprocess.run(
        [sys.executable, "-m", "nbgrader", "generate_assignment", chapter, "--force"],
        cwd=course,
        capture_output=True,
        text=True,
        env=nbgrader_env(),
    )
    if run.returncode != 0:
        last = (run.stderr.strip().splitlines() or ["(no message)"])[-1]
        raise ValueError(f"nbgrader generate_assignment {chapter} failed: {printable(last)[:300]}")
    return Path(course) / "release" / chapter


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        print(f"{PROG}: error: {student.one_line(message)}", file=sys.stderr)
        raise SystemExit(2)


def main(argv=None) -> int:
    """Entry point; returns the exit status (2 and one line on standard error for a mistake)."""
    parser = _Parser(prog=PROG, description="Write the nbgrader course folder of the notebooks.")
    parser.add_argument("--out", required=True, help="the course folder (created if missing)")
    parser.add_argument("--notebooks", default=str(student.NOTEBOOKS), help="folder of the full notebooks")
    parser.add_argument("--release", action="store_true", help="also run nbgrader generate_assignment")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        chapters = build_course(args.out, args.notebooks, release=args.release)
    except (ValueError, OSError) as exc:
        print(f"{PROG}: error: {student.one_line(exc)}", file=sys.stderr)
        return 2
    for chapter, points in chapters.items():
        total = sum(points.values())
        print(printable(f"{chapter}: {len(points)} graded cells, {total} points"))
    print(printable(f"course folder: {Path(args.out) / 'source'}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
