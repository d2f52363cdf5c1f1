"""The static book (``make book``): built with the short sizes, then every page opened in Chromium.

One module fixture runs ``python -m formation_lib.course.book --short`` into a temporary
folder, as ``make book`` does with the full sizes. Every built page is then opened from disk
by Playwright in the system Chromium with every request that is not ``file://`` blocked and
recorded: the book must make none (MathJax, fonts and icons are its own files; no widget
JavaScript). On each page the test waits for MathJax, then checks that every math element
was typeset (pages whose source has math must have some) and that no raw ``\\(``, ``\\[`` or
``$`` is left in the text outside code, that every image loaded, and that each output that
carries a picture (``image/png``, among them the still of notebook 05's explorer) shows one.
A page of the book must hold every table of the files of ``data/`` it includes (the claims page
those of ``data/claims*.md``).

The book's run of the notebooks is the suite's: every notebook of ``notebooks/`` runs there top
to bottom in a fresh kernel with ``FORMATION_LAB_SHORT=1`` (an error in a cell fails the
build), and its executed copy, which the book keeps, is checked for what the notebook wrote to
standard error and for its figures. (``tests/test_notebooks.py`` moves notebook 05's sliders
in a kernel of its own.)

Fast tests check that the table of contents lists every notebook of ``notebooks/`` and that a
failing notebook leaves the previous book in place.

Without Chromium (at ``/usr/bin/chromium``, or where ``CHROMIUM`` names it) the browser tests
are skipped, saying why; with ``CI=true`` they must run, and fail instead.
"""

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
from chromium import headless_chromium

from formation_lib.course import book as book_module

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
BUILD_TIMEOUT = 600  # [s] for the short build on a loaded machine (about 50 s alone)
MATHJAX_TIMEOUT = 30  # [s] for MathJax to load on a loaded machine (it takes well under 1 s)
#: The pages of the book: its own pages, one per notebook, and Sphinx's index and search pages.
DOCS = [*(Path(p).stem for p in book_module.PAGES), *(p.stem for p in book_module.notebooks(NOTEBOOKS))]
PAGES = [*DOCS, "genindex", "search"]
#: Mime types that myst-nb's HTML priority puts before image/png: an output carrying one of
#: them shows that instead of its picture (the widget view is taken out by the book's config).
BEFORE_PNG = ("text/html", "image/svg+xml", "application/javascript")
INLINE_MATH = re.compile(r"(?<![\\$])\$[^$\s][^$]*?\$|\$\$.+?\$\$|\\\(|\\\[|\\begin\{", re.S)


@pytest.fixture(scope="module")
def book(tmp_path_factory):
    """The book built with the short sizes; its html folder."""
    out = tmp_path_factory.mktemp("book") / "book"
    env = {**os.environ, "FORMATION_LAB_SHORT": "1"}
    run = subprocess.run(
        [sys.executable, "-m", "formation_lib.course.book", "--short", "--out", str(out)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
    )
    assert run.returncode == 0, f"the book build failed:\n{run.stdout[-3000:]}\n{run.stderr[-3000:]}"
    index = out / "html" / "index.html"
    assert run.stdout.strip().splitlines()[-1] == str(index)  # the path is printed at the end
    for path in book_module.notebooks(NOTEBOOKS):  # a progress line per notebook, with its time
        assert re.search(rf"^book: \[\d+/\d+\] {path.stem} ran in \d+\.\d s$", run.stdout, re.M)
    return index.parent


#: Notebooks that write nothing at all to standard error (no progress bar either); the others
#: may show a progress bar there, never a warning.
QUIET = (
    "01_setpoint_derivation",
    "02_formation_exact",
    "03_ellipse_heuristic",
    "04_separate_vs_cooperative",
    "05_interactive",
    "11_obstacle_detection",
    "12_avoidance_in_formation",
)
#: The study notebooks: each shows its figures.
STUDIES = [p.stem for p in book_module.notebooks(NOTEBOOKS) if re.match(r"(0[6-9]|[1-9]\d)_", p.name)]


@pytest.mark.parametrize("path", book_module.notebooks(NOTEBOOKS), ids=lambda p: p.stem)
def test_notebook_ran_top_to_bottom_without_warnings(book, path):
    ran = _executed(book, path.stem)
    assert ran is not None, "the book keeps no executed copy"
    cells = [c for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]
    executed = [c for c in ran.cells if c.cell_type == "code"]
    assert [c.source for c in executed] == [c.source for c in cells]  # every cell, in order
    assert all(c.execution_count is not None for c in executed if c.source.strip()), "a cell did not run"
    outputs = [o for c in executed for o in c.outputs]
    assert [o for o in outputs if o.output_type == "error"] == []
    stderr = [o.get("text", "") for o in outputs if o.output_type == "stream" and o.get("name") == "stderr"]
    assert [t for t in stderr if "Warning" in t] == [], "a notebook must not warn"
    if path.stem in QUIET:
        assert stderr == []
    if path.stem in STUDIES:
        assert any("image/png" in o.get("data", {}) for o in outputs), "the notebook shows its figures"


def test_the_quiet_notebooks_are_there():
    assert set(QUIET) <= {p.stem for p in book_module.notebooks(NOTEBOOKS)}
    assert len(STUDIES) >= 7


@pytest.fixture(scope="module")
def browser():
    yield from headless_chromium()


# -- fast ---------------------------------------------------------------------------------------


def test_the_toc_lists_every_notebook():
    entries = book_module.toc_entries(NOTEBOOKS / "index.md")
    assert len(entries) == len(set(entries)), "a page is listed twice"
    missing = [p.stem for p in book_module.notebooks(NOTEBOOKS) if p.stem not in entries]
    assert missing == [], f"notebooks/index.md does not list {missing}"
    pages = [Path(p).stem for p in book_module.PAGES if p != "index.md"]
    assert [p for p in pages if p not in entries] == [], "a page of the book is not in its table of contents"
    unlisted = [p.name for p in NOTEBOOKS.glob("*.md") if p.name not in book_module.PAGES]
    assert unlisted == [], f"Markdown pages beside the notebooks that the book leaves out: {unlisted}"
    for entry in entries:  # and lists nothing that is not there
        assert (NOTEBOOKS / f"{entry}.ipynb").is_file() or (NOTEBOOKS / f"{entry}.md").is_file(), entry


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_failing_notebook_leaves_the_book_as_it_was(book, tmp_path):
    folder = tmp_path / "notebooks"
    folder.mkdir()
    for page in book_module.PAGES:
        (folder / page).write_text((NOTEBOOKS / page).read_text(encoding="utf-8"), encoding="utf-8")
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell("1 / 0")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, folder / "01_broken.ipynb")
    out = book.parent
    before = _tree(out)
    run = subprocess.run(
        [sys.executable, "-m", "formation_lib.course.book", "--notebooks", str(folder), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
    )
    assert run.returncode == 1
    lines = run.stderr.strip().splitlines()
    assert lines == ["book: error: 01_broken.ipynb failed in cell 1: ZeroDivisionError: division by zero"]
    assert _tree(out) == before  # the previous book, untouched
    # nothing left beside it but the tree it links to
    assert sorted(p.name for p in out.parent.iterdir()) == sorted([out.name, os.readlink(out)])


def test_a_widget_is_shown_as_its_still_or_left_out():
    view = {"application/vnd.jupyter.widget-view+json": {"model_id": "m"}, "text/plain": "VBox(...)"}
    still = nbformat.v4.new_output("display_data", data={**view, "image/png": "iVBORw0KGgo="})
    bar = nbformat.v4.new_output("display_data", data=view)
    text = nbformat.v4.new_output("stream", name="stdout", text="done\n")
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("x", outputs=[still, bar, text]),
        nbformat.v4.new_markdown_cell("y"),
    ]
    assert book_module.stills(nb) == 1
    assert nb.cells[0].outputs == [still, text]


def test_the_book_has_a_page_per_document(book):
    assert sorted(p.stem for p in book.glob("*.html")) == sorted(PAGES)


# -- in the browser -------------------------------------------------------------------------------


def _executed(book: Path, doc: str):
    """The executed notebook behind ``doc`` (the book keeps it for download), or None."""
    path = book / "_sources" / f"{doc}.ipynb"
    return nbformat.read(path, as_version=4) if path.is_file() else None


def _source_has_math(book: Path, doc: str) -> bool:
    nb = _executed(book, doc)
    if nb is None:
        md = NOTEBOOKS / f"{doc}.md"
        return md.is_file() and bool(INLINE_MATH.search(md.read_text(encoding="utf-8")))
    for cell in nb.cells:
        if cell.cell_type == "markdown" and INLINE_MATH.search(cell.source):
            return True
        for out in cell.get("outputs", []):
            if "text/latex" in out.get("data", {}) and not set(BEFORE_PNG) & set(out["data"]):
                return True
    return False


def _pictures(book: Path, doc: str) -> int:
    """How many outputs of ``doc`` show their ``image/png``."""
    nb = _executed(book, doc)
    if nb is None:
        return 0
    return sum(
        1
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.outputs
        if "image/png" in out.get("data", {}) and not set(BEFORE_PNG) & set(out["data"])
    )


MATH_STATE = """
() => {
  const math = Array.from(document.querySelectorAll('.math'));
  return {
    math: math.length,
    untypeset: math.filter(e => !e.querySelector('mjx-container')).map(e => e.textContent.slice(0, 80)),
    containers: document.querySelectorAll('mjx-container').length,
  };
}
"""

#: The page's text outside code, scripts and typeset math.
PROSE = """
() => {
  const body = document.querySelector('main') || document.body;
  const copy = body.cloneNode(true);
  copy.querySelectorAll('pre, code, script, style, mjx-container, .highlight, textarea')
      .forEach(e => e.remove());
  return copy.textContent;
}
"""

IMAGES = """
() => Array.from(document.images).map(i => ({
  src: i.getAttribute('src'), complete: i.complete, width: i.naturalWidth,
  inArticle: !!i.closest('article'),
}))
"""

TABLES = """
() => Array.from(document.querySelectorAll('article table')).map(t =>
  Array.from(t.rows).map(r => Array.from(r.cells).map(c => c.textContent.trim())))
"""


def _markdown_tables(path: Path) -> list[list[list[str]]]:
    """The tables of the Markdown file ``path``, each a list of rows of cell texts."""
    tables, rows = [], []
    for line in [*path.read_text(encoding="utf-8").splitlines(), ""]:
        if line.startswith("|"):
            if not re.fullmatch(r"[|\s:-]+", line):
                rows.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif rows:
            tables.append(rows)
            rows = []
    return tables


#: A MyST include of a file of data/ in a page of the book.
INCLUDE = re.compile(r"^```\{include\}\s+\.\./(data/\S+\.md)\s*$", re.M)


def _wait_for_mathjax(page, outside: list[str]) -> None:
    """Until MathJax has typeset the page; at once a failure if the page reached outside the book."""
    deadline = time.monotonic() + MATHJAX_TIMEOUT
    while time.monotonic() < deadline:
        assert outside == [], f"requests outside the book: {json.dumps(outside)[:500]}"
        if page.evaluate("() => !!(window.MathJax && MathJax.startup && MathJax.startup.promise)"):
            page.evaluate("() => MathJax.startup.promise")
            return
        page.wait_for_timeout(100)
    pytest.fail(f"MathJax did not typeset the page within {MATHJAX_TIMEOUT} s")


@pytest.mark.parametrize("doc", PAGES)
def test_page_in_the_browser(book, browser, doc):
    page = browser.new_page(viewport={"width": 1300, "height": 900})
    outside, failed, errors = [], [], []

    def route(r):
        if r.request.url.startswith("file://"):
            r.continue_()
        else:
            outside.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.on("requestfailed", lambda r: failed.append(r.url) if r.url.startswith("file://") else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto((book / f"{doc}.html").as_uri(), wait_until="load")
        math = page.evaluate("() => document.querySelectorAll('.math').length")
        if doc in DOCS and _source_has_math(book, doc):
            assert math > 0, "the source has math, the page none"
        if math:
            _wait_for_mathjax(page, outside)
        state = page.evaluate(MATH_STATE)
        assert state["untypeset"] == [], "math left untypeset"
        assert state["containers"] >= state["math"]
        prose = page.evaluate(PROSE)
        raw = [m for m in ("\\(", "\\[", "$$", "$") if m in prose]
        assert raw == [], (
            f"raw TeX delimiters {raw} left in the text: ...{prose[prose.find(raw[0]) - 60 :][:160]}"
        )

        images = page.evaluate(IMAGES)
        broken = [i["src"] for i in images if not (i["complete"] and i["width"] > 0)]
        assert broken == [], f"images not loaded: {broken}"
        want = _pictures(book, doc)
        shown = sum(i["inArticle"] for i in images)
        assert shown >= want, f"{want} outputs carry a picture, the page shows {shown} images"
        # a widget view is not rendered: its script tag would need the widget JavaScript
        assert page.locator('script[type="application/vnd.jupyter.widget-view+json"]').count() == 0

        page_source = NOTEBOOKS / f"{doc}.md"
        if page_source.is_file():  # every table a page includes from data/ is on the page
            tables = page.evaluate(TABLES)
            for name in INCLUDE.findall(page_source.read_text(encoding="utf-8")):
                expected = _markdown_tables(ROOT / name)
                assert expected and all(len(rows) >= 2 for rows in expected), f"{name} holds no table"
                assert all(rows in tables for rows in expected), f"a table of {name} is not on the page {doc}"
        if doc == "claims":
            assert {"data/claims.md", "data/claims_unicycle.md"} <= set(
                INCLUDE.findall((NOTEBOOKS / "claims.md").read_text(encoding="utf-8"))
            )
            figures = (NOTEBOOKS / "claims.md").read_text(encoding="utf-8").count("```{figure}")
            assert figures >= 1 and shown >= figures  # the paper's figures
        assert failed == [], f"files of the book missing: {failed}"
        assert errors == [], f"script errors: {errors}"
        assert outside == [], f"requests outside the book: {json.dumps(outside)[:500]}"
    finally:
        page.close()
