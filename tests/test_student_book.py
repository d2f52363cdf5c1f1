"""The student book (``make student-book``: ``python -m formation_lib.course.book --student``)
and the solutions book, built from a tiny folder of sources with one exercise: the student
book holds no line of the solution nor the model answer, no instructor notes and no entry for
them, and still every output of the cells outside the exercises; the solutions book marks the
exercise as such. The real front page links the paper and the syllabus.

In Chromium (the system one, as tests/test_book.py drives it; skipped without it, saying why),
every page of both editions is opened from disk and its rendered text read: the student book
shows no solution, no solution marker, no model answer and no instructor notes, which the
solutions book shows (so the test cannot pass on a book that shows nothing), and its front
page, the real one's text over the tiny table of contents, links the syllabus and the paper."""

import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from chromium import headless_chromium

from formation_lib.course import book as book_module

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
SOLUTION_LINE = "answer = 6 * 7  # the secret line"
MODEL_ANSWER = "Because the model answer says so"
INSTRUCTOR_NOTE = "Ask the class why six sevens"
PAPER = "https://hal.science/hal-01714851"


def _sources(folder: Path) -> Path:
    folder.mkdir(parents=True)
    entries = [Path(p).stem for p in book_module.PAGES[1:]] + ["01_tiny"]
    toc = "\n".join(["```{toctree}", *entries, "```"])
    front = (NOTEBOOKS / "index.md").read_text(encoding="utf-8").split("```{toctree}")[0]  # its prose
    (folder / "index.md").write_text(f"{front.rstrip()}\n\n{toc}\n", encoding="utf-8")
    for page in book_module.PAGES[1:]:
        (folder / page).write_text(f"# {Path(page).stem}\n\nText.\n", encoding="utf-8")
    (folder / "instructor.md").write_text(f"# Instructor notes\n\n{INSTRUCTOR_NOTE}.\n", encoding="utf-8")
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


@pytest.fixture(scope="module")
def browser():
    yield from headless_chromium()


def _rendered(browser, html: Path) -> tuple[dict, dict]:
    """``({page: its text as Chromium renders it}, {href: text} of the front page's links)`` for
    the book at ``html``, every page opened from disk; a request that is not ``file://`` is
    refused."""
    page = browser.new_page()
    page.route("**/*", lambda r: r.continue_() if r.request.url.startswith("file://") else r.abort())
    texts = {}
    try:
        for path in sorted(html.rglob("*.html")):
            name = path.relative_to(html).as_posix()
            if not name.startswith("_"):  # Sphinx's own files (_static, _sources)
                page.goto(path.as_uri(), wait_until="load")
                texts[name] = page.inner_text("body")
        links = {}
        page.goto((html / "index.html").as_uri(), wait_until="load")
        for href, text in page.eval_on_selector_all(
            "article a[href]", "els => els.map(e => [e.getAttribute('href'), e.innerText.trim()])"
        ):
            links.setdefault(href, text)
    finally:
        page.close()
    return texts, links


def test_in_the_browser_the_student_book_shows_no_solution_and_its_front_page_links(books, browser):
    student, front = _rendered(browser, books["student"])
    solutions, _ = _rendered(browser, books["solutions"])
    assert "01_tiny.html" in student and "index.html" in student
    secrets = ("the secret line", "6 * 7", "BEGIN SOLUTION", "END SOLUTION", MODEL_ANSWER, INSTRUCTOR_NOTE)
    for secret in secrets:
        # the solutions book shows each of them: a student book that leaked one would show it too
        assert [name for name, text in solutions.items() if secret in text], (
            f"the solutions book lacks {secret!r}"
        )
        shown = [name for name, text in student.items() if secret in text]
        assert shown == [], f"the student book shows {secret!r} on {shown}"
    assert "Instructor notes" not in "\n".join(student.values())
    assert "YOUR CODE HERE" in student["01_tiny.html"] and "YOUR ANSWER HERE" in student["01_tiny.html"]
    assert "figure 42" in student["01_tiny.html"]  # the outputs outside the exercises stay
    # the front page links the syllabus and the paper (HAL hal-01714851), and shows both
    assert front.get("syllabus.html") == "syllabus", front
    assert front.get(PAPER) == "HAL hal-01714851", front
    assert "syllabus" in student["index.html"] and "HAL hal-01714851" in student["index.html"]
