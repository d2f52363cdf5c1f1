"""The student book (``make student-book``: ``python -m formation_lib.course.book --student``)
and the solutions book, built from a tiny folder of sources with one exercise: the student
book holds no line of the solution nor the model answer, no instructor notes and no entry for
them, and still every output of the cells outside the exercises; the solutions book marks the
exercise as such. The real front page links the paper and the syllabus."""

import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from formation_lib.course import book as book_module

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
SOLUTION_LINE = "answer = 6 * 7  # the secret line"
MODEL_ANSWER = "Because the model answer says so"


def _sources(folder: Path) -> Path:
    folder.mkdir(parents=True)
    entries = [Path(p).stem for p in book_module.PAGES[1:]] + ["01_tiny"]
    toc = "\n".join(["```{toctree}", *entries, "```"])
    (folder / "index.md").write_text(f"# A tiny book\n\n{toc}\n", encoding="utf-8")
    for page in book_module.PAGES[1:]:
        (folder / page).write_text(f"# {Path(page).stem}\n\nText.\n", encoding="utf-8")
    (folder / "syllabus.md").write_text(f"# Syllabus\n\n{book_module.GOALS_MARK}\n", encoding="utf-8")
    nb = nbformat.v4.new_notebook()
    cells = [
        ("md", "# 01 · A tiny chapter\n\n**Learning goals.** After this notebook you can\n\n- multiply.", []),
        ("code", "print('figure ' + str(40 + 2))", []),
        ("md", "## Takeaways\n\n- Six sevens.", []),
        ("md", "## Exercises", []),
        ("md", "### Exercise 1.1 — Multiply", []),
        ("code", f"### BEGIN SOLUTION\n{SOLUTION_LINE}\n### END SOLUTION\nprint(answer)", ["solution"]),
        ("code", 'assert answer == 42, "not six sevens"\nprint("Exercise 1.1: correct")', ["check"]),
        ("md", MODEL_ANSWER, ["answer"]),
    ]
    for kind, source, tags in cells:
        cell = nbformat.v4.new_markdown_cell(source) if kind == "md" else nbformat.v4.new_code_cell(source)
        if tags:
            cell.metadata["tags"] = tags
        nb.cells.append(cell)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, folder / "01_tiny.ipynb")
    return folder


@pytest.fixture(scope="module")
def books(tmp_path_factory):
    """The two editions of the tiny sources: ``{"student": html folder, "solutions": html folder}``."""
    tmp = tmp_path_factory.mktemp("books")
    folder = _sources(tmp / "notebooks")
    built = {}
    for edition, flags in (("student", ["--student"]), ("solutions", [])):
        out = tmp / "build" / edition
        command = [sys.executable, "-m", "formation_lib.course.book", "--notebooks", str(folder)]
        run = subprocess.run(
            [*command, "--out", str(out), *flags], cwd=ROOT, capture_output=True, text=True, timeout=600
        )
        assert run.returncode == 0, run.stderr[-2000:]
        built[edition] = out / "html"
    return built


def _text(html: Path) -> str:
    return "\n".join(p.read_text(encoding="utf-8") for p in sorted(html.rglob("*.html")))


def test_the_student_book_holds_no_solution_and_no_instructor_notes(books):
    html = books["student"]
    text = _text(html)
    assert "the secret line" not in text and "6 * 7" not in text and "secret" not in text
    assert MODEL_ANSWER not in text and "YOUR ANSWER HERE" in text and "YOUR CODE HERE" in text
    page = (html / "01_tiny.html").read_text(encoding="utf-8")
    assert page.count("Exercise 1.1: correct") == 1  # in the check's source; its output is not shown
    assert not (html / "instructor.html").exists() and 'href="instructor.html"' not in text
    assert "figure 42" in page  # the other outputs stay
    assert "student edition" in (html / "index.html").read_text(encoding="utf-8")


def test_the_solutions_book_marks_the_exercise_and_keeps_the_notes(books):
    html = books["solutions"]
    page = (html / "01_tiny.html").read_text(encoding="utf-8")
    assert "Solutions edition" in page and "the secret line" in page and MODEL_ANSWER in page
    assert page.count("Exercise 1.1: correct") == 2  # the check's source and its output
    assert (html / "instructor.html").is_file()
    syllabus = (html / "syllabus.html").read_text(encoding="utf-8")
    assert "01 · A tiny chapter" in syllabus and "multiply" in syllabus  # the goals, from the notebook


def test_the_front_page_links_the_paper_and_the_course_pages():
    index = (NOTEBOOKS / "index.md").read_text(encoding="utf-8")
    assert "https://hal.science/hal-01714851" in index
    assert "[syllabus](syllabus.md)" in index and "[notation](notation.md)" in index
    assert {"syllabus", "notation", "instructor"} <= set(book_module.toc_entries(NOTEBOOKS / "index.md"))
    syllabus = (NOTEBOOKS / "syllabus.md").read_text(encoding="utf-8")
    assert book_module.GOALS_MARK in syllabus and "Prerequisites" in syllabus
    # the course's chapters, 01-12 (14, the paper's run in IR-SIM, is an appendix)
    chapters = sorted(p.stem[:2] for p in NOTEBOOKS.glob("*.ipynb") if int(p.stem[:2]) <= 12)
    missing = [c for c in chapters if not re.search(rf"^\| {c} ", syllabus, re.M)]
    assert missing == [], "chapters missing from the syllabus"
