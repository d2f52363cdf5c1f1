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
failing notebook leaves the previous book in place. Others build tiny books of stub pages in
temporary folders, without the module fixture: a file that is not a notebook of nbformat 4
(not JSON, empty, truncated, not UTF-8, nested too deep, another nbformat, not valid) stops
the build in one line before any notebook runs, the previous book untouched; escape codes in
a failing cell's error, in a notebook's name or in an argument are printed escaped; a book
built over an older build's real folder makes it a link to the built tree, and the next build
replaces that link, nothing left beside it. (``tests/test_publish.py`` kills the swap at each
of its steps.)

Without Chromium (at ``/usr/bin/chromium``, or where ``CHROMIUM`` names it) the browser tests
are skipped, saying why; with ``CI=true`` they must run, and fail instead.
"""

import html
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


#: What a chapter's page must not show: the test harness's variable and talk of it, the flag
#: and helpers that pick the short sizes (their cells are hidden, ``remove-cell``), the
#: executor classes (tests/test_notebooks.py checks the sources).
DEVELOPER_WORDS = re.compile(
    r"FORMATION_LAB_SHORT|os\.environ|\bSHORT\b|Executor|under test|test suite|the suite"
    r"|run_sizes|short_run|sweep_executor"
)


@pytest.mark.parametrize("path", book_module.notebooks(NOTEBOOKS), ids=lambda p: p.stem)
def test_a_chapters_page_shows_no_developer_words(book, path):
    page = (book / f"{path.stem}.html").read_text(encoding="utf-8")
    body = page.split('<article class="bd-article"', 1)[-1]  # the chapter, not the theme's frame
    text = html.unescape(re.sub(r"<[^>]+>", "", body))
    found = sorted({m.group(0) for m in DEVELOPER_WORDS.finditer(text)})
    assert found == [], f"the page shows {found}"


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


def _code_notebook(*sources: str):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(source) for source in sources]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    return nb


def _tiny_sources(folder: Path, notebooks: dict[str, object]) -> Path:
    """A folder of book sources: stub pages, and ``notebooks`` (a notebook, or the bytes of a file)."""
    folder.mkdir(parents=True)
    entries = [Path(p).stem for p in book_module.PAGES[1:]] + [Path(n).stem for n in notebooks]
    toc = "\n".join(["```{toctree}", *entries, "```"])
    (folder / "index.md").write_text(f"# A tiny book\n\n{toc}\n", encoding="utf-8")
    for page in book_module.PAGES[1:]:
        (folder / page).write_text(f"# {Path(page).stem}\n\nText.\n", encoding="utf-8")
    for name, content in notebooks.items():
        if isinstance(content, bytes):
            (folder / name).write_bytes(content)
        else:
            nbformat.write(content, folder / name)
    return folder


def _older_book(out: Path) -> dict[str, bytes]:
    """A book as a build before the link left it, a real folder; its files."""
    (out / "html").mkdir(parents=True)
    (out / book_module.MARKER).write_text("built\n")
    (out / "html" / "index.html").write_text("<p>the previous book</p>\n")
    return _tree(out)


BOOK = [sys.executable, "-m", "formation_lib.course.book"]
#: What a printed line may hold: printable ASCII and other printable characters, no control ones.
UNPRINTABLE = re.compile(r"[\x00-\x1f\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2066-\u2069]")
A_NOTEBOOK = nbformat.writes(_code_notebook("open('ran.txt', 'w').close()", "print(1)"))
#: Files named .ipynb that are not notebooks of nbformat 4: each stops the build in one line.
NOT_NOTEBOOKS = {
    "not JSON": b"not a notebook \x1b[31m in red",
    "empty": b"",
    "truncated": A_NOTEBOOK[: len(A_NOTEBOOK) // 2].encode(),
    "truncated at its last brace": A_NOTEBOOK.rstrip()[:-1].encode(),
    "not UTF-8": b"\xff\xfe{\x00}\x00",
    "nested too deep": b"[" * 100_000 + b"]" * 100_000,
    "a JSON list": b"[1, 2]",
    "no nbformat": b'{"cells": [], "metadata": {}}',
    "nbformat 3": b'{"nbformat": 3, "nbformat_minor": 0, "worksheets": [], "metadata": {}}',
    "nbformat 5": A_NOTEBOOK.replace('"nbformat": 4', '"nbformat": 5').encode(),
    "nbformat as text": A_NOTEBOOK.replace('"nbformat": 4', '"nbformat": "4"').encode(),
    "nbformat true": A_NOTEBOOK.replace('"nbformat": 4', '"nbformat": true').encode(),
    "nbformat 4.0": A_NOTEBOOK.replace('"nbformat": 4', '"nbformat": 4.0').encode(),
    "no cells": b'{"nbformat": 4, "nbformat_minor": 5, "metadata": {}}',
    "a cell without its type": A_NOTEBOOK.replace('"cell_type": "code",', '"source": 5,').encode(),
    "a cell of no known type": A_NOTEBOOK.replace('"cell_type": "code"', '"cell_type": "shell"').encode(),
}


@pytest.mark.parametrize("content", NOT_NOTEBOOKS.values(), ids=NOT_NOTEBOOKS)
def test_a_file_that_is_not_a_notebook_stops_the_build_in_one_line(tmp_path, capsys, content):
    assert '"nbformat": 4' in A_NOTEBOOK
    folder = _tiny_sources(
        tmp_path / "notebooks", {"01_fine.ipynb": nbformat.reads(A_NOTEBOOK, 4), "02_bad.ipynb": content}
    )
    out = tmp_path / "build" / "book"
    before = _older_book(out)
    assert book_module.main(["--notebooks", str(folder), "--out", str(out)]) == 1
    printed = capsys.readouterr()
    assert printed.out == ""  # not one notebook ran: each is read before the first runs
    lines = printed.err.splitlines()
    assert len(lines) == 1 and re.fullmatch(
        r"book: error: 02_bad\.ipynb is not a notebook: \S.{5,}", lines[0]
    )
    assert not UNPRINTABLE.search(printed.err[:-1]) and len(lines[0]) < 400
    assert not (folder / "ran.txt").exists()
    assert _tree(out) == before and sorted(p.name for p in out.parent.iterdir()) == ["book"]


def test_printable_escapes_every_control_character():
    unprintable = [chr(c) for c in range(0x110000) if not chr(c).isprintable()]
    assert len(unprintable) > 100_000 and "\x1b" in unprintable and "\u202e" in unprintable
    escaped = book_module.printable("".join(unprintable))
    assert escaped.isascii() and escaped.isprintable()
    assert book_module.printable("\x1b]0;x\x07 \x9b\n") == "\\x1b]0;x\\x07 \\x9b\\n"
    text = "book: [1/12] 01_setpoint_derivation ran in 3.0 s — Φ₁ = 90°"
    assert book_module.printable(text) == text


def test_a_name_with_escape_codes_is_printed_escaped(tmp_path, capsys):
    folder = _tiny_sources(tmp_path / "notebooks", {"01_\x1b]0;pwned\x07\x1b[2J.ipynb": b"{"})
    assert book_module.main(["--notebooks", str(folder), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("book: error: 01_\\x1b]0;pwned\\x07\\x1b[2J.ipynb is not a notebook: ")
    assert not UNPRINTABLE.search(err[:-1])
    with pytest.raises(SystemExit) as exit_:  # a bad argument, its escape codes too
        book_module.main(["--notebooks", str(folder), "--\x1b]0;pwned\x07"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err == "book: error: unrecognized arguments: --\\x1b]0;pwned\\x07\n"


def test_a_failing_cells_error_is_printed_with_its_escape_codes_escaped(tmp_path):
    loud = 'raise ValueError("\\x1b[31mred\\x1b[0m \\x1b]0;title\\x07 \\x9b2J \\u202eevil end")'
    folder = _tiny_sources(tmp_path / "notebooks", {"01_loud.ipynb": _code_notebook("x = 1", loud)})
    run = subprocess.run(
        [*BOOK, "--notebooks", str(folder), "--out", str(tmp_path / "o")],
        cwd=ROOT,
        capture_output=True,
        timeout=BUILD_TIMEOUT,
    )
    assert run.returncode == 1
    assert run.stderr.decode() == (
        "book: error: 01_loud.ipynb failed in cell 1: "
        r"ValueError: \x1b[31mred\x1b[0m \x1b]0;title\x07 \x9b2J \u202eevil end" + "\n"
    )
    assert not UNPRINTABLE.search((run.stdout + run.stderr).decode().replace("\n", ""))


def test_a_tiny_book_replaces_an_older_builds_folder_then_itself(tmp_path):
    folder = _tiny_sources(tmp_path / "notebooks", {"01_tiny.ipynb": _code_notebook("print(6 * 7)")})
    out = tmp_path / "build" / "book"
    _older_book(out)
    command = [*BOOK, "--notebooks", str(folder), "--out", str(out)]
    trees = []
    for _ in range(2):  # the migration of the real folder, then a swap of the link
        run = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=BUILD_TIMEOUT)
        assert run.returncode == 0, run.stderr[-2000:]
        assert run.stdout.splitlines()[-1] == str(out / "html" / "index.html")
        assert out.is_symlink() and (out / book_module.MARKER).is_file()
        assert "42" in (out / "html" / "01_tiny.html").read_text(encoding="utf-8")
        trees.append(os.readlink(out))
        assert re.fullmatch(r"\.book\.\d+\.[0-9a-f]+\.tree", trees[-1])
        assert sorted(p.name for p in out.parent.iterdir()) == sorted(["book", trees[-1]])
    assert trees[0] != trees[1]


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
