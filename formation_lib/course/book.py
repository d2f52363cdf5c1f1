"""The static book: ``python -m formation_lib.course.book --out build/book [--short]`` (``make book``).

Every notebook of ``notebooks/`` is run top to bottom in a fresh kernel (nbclient, working
folder ``notebooks/``, one progress line each with its time); then Sphinx with myst-nb and the
sphinx-book-theme builds HTML from the executed copies, with myst-nb's own execution off. The
front page and table of contents is ``notebooks/index.md``; the book's other pages (``PAGES``)
are Markdown files beside the notebooks: ``claims.md`` shows the paper's claims with the
tables of ``data/claims*.md`` and the figures of ``figures/``, ``studies.md`` the studies'
tables, and the manual (``manual.md``, ``choices.md``, ``model.md``, ``guarantees.md``) what
the README leaves out. A page includes a study's table (``{include}`` of ``../data/*.md``)
rather than retyping it. The book lands in ``OUT/html/index.html``, whose path is printed at
the end.

The course's pages come first: ``syllabus.md`` (order, time, prerequisites, and each
chapter's learning goals, taken from its first cell at build time), ``notation.md`` and
``instructor.md``, the discussion of every exercise. ``--student`` (``make student-book``)
builds the student edition into its own folder: the notebooks still run in full, so that every
figure is there, but each exercise's cells are shown as :mod:`formation_lib.course.student`
writes them, without outputs, and the instructor notes are left out with their entry in the
table of contents. The solutions edition marks every exercise as such under its heading.

``--short`` (or ``FORMATION_LAB_SHORT=1``) runs the notebooks with the short sizes the tests
use, and says so on the front page.

The book works offline and makes no request outside itself: MathJax 3 comes from the
sphinx-mathjax-offline package and is copied into the book's ``_static/mathjax``; the theme's
fonts and icons are its own files; no widget JavaScript is loaded (``nb_ipywidgets_js`` is
empty). A live widget needs a kernel: a widget output is shown as the still picture
(``image/png``) its display carries, and a page that holds such stills says so; a widget
without one (a progress bar) is left out.

The build is atomic: everything is made in a hidden folder beside ``OUT``
(``.NAME.<pid>.<random>.tmp``), and only a finished book replaces the previous one, so a
failed build leaves the previous book as it was. ``OUT`` is a symlink to the built tree beside
it (``.NAME.<pid>.<random>.tree``), replaced by one ``os.replace`` of a new symlink, so a kill
at any moment leaves a whole book at ``OUT``, old or new (:mod:`formation_lib.course.publish`;
a real folder ``OUT`` from an older build is migrated once). What a killed build left beside
``OUT`` is removed by the next build. ``OUT`` is replaced only if it is empty or a book built
here (it holds the file ``.formation-lab-book``), or a link to one.

Every notebook is read before the first runs: one that is not a notebook of nbformat 4
(not JSON, cut short, another nbformat, not valid) stops the build with
``book: error: NAME is not a notebook: why``. A notebook that fails, or a Sphinx error, prints
one line and exits with status 1; a bad argument exits with status 2. Every line printed has
its control characters escaped (``\\x1b`` for an escape code, :func:`printable`): a notebook's
error text cannot drive the terminal.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import shutil
import sys
import time
from pathlib import Path

import nbformat

from .._validate import printable
from ..view.zoom import ZOOM_SCRIPT
from . import publish

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
#: The book's own pages, beside the notebooks; each but index.md is listed in its table of contents.
PAGES = (
    "index.md",
    "syllabus.md",
    "notation.md",
    "instructor.md",
    "claims.md",
    "studies.md",
    "manual.md",
    "choices.md",
    "model.md",
    "guarantees.md",
)
#: The pages of the solutions edition only: the student book leaves them out, and its toctree entry.
INSTRUCTOR_ONLY = ("instructor.md",)
#: The line of syllabus.md that becomes each chapter's learning goals, as its first cell states them.
GOALS_MARK = "<!-- the learning goals of each chapter -->"
SIBLINGS = ("data", "figures")  # folders beside notebooks/ that the pages include from
MARKER = ".formation-lab-book"
CELL_TIMEOUT = 3600  # [s] per cell; a full study cell takes minutes on two cores
PROG = "book"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"

#: The Sphinx configuration (there is no conf.py): myst-nb reads the executed notebooks.
SPHINX_CONFIG = {
    "project": "formation-lab",
    "extensions": ["myst_nb", "sphinx-mathjax-offline"],
    "root_doc": "index",
    "language": "en",
    "exclude_patterns": ["**.ipynb_checkpoints"],
    "myst_enable_extensions": ["dollarmath", "amsmath"],
    "nb_execution_mode": "off",  # executed here, beforehand
    "nb_merge_streams": True,
    "nb_render_markdown_format": "myst",  # Markdown outputs with their math, as the cells
    # No widget JavaScript from a CDN, and a widget's still picture (or its text) instead of
    # the live view, which needs a kernel.
    "nb_ipywidgets_js": {},
    "nb_mime_priority_overrides": [("html", WIDGET_VIEW, None)],
    "html_theme": "sphinx_book_theme",
    "html_title": "formation-lab",
    "html_theme_options": {"home_page_in_toc": True, "use_download_button": True, "show_toc_level": 2},
    "html_show_sphinx": False,
    "html_last_updated_fmt": None,
    "mathjax_path": "mathjax/tex-chtml.js",  # served from the book (sphinx-mathjax-offline)
    "html_js_files": [(None, {"body": ZOOM_SCRIPT})],  # a figure shown shrunk opens full size on a click
}

WIDGET_NOTE = """```{note}
On this page the widgets below are still pictures: moving them needs a running kernel. Run
the notebook in JupyterLab (`make lab`) or as a web app (`make app`) to use them.
```"""

STUDENT_NOTE = """
```{note}
This is the student edition: each exercise shows the cell to complete (`# YOUR CODE HERE`) and
its check, without outputs; the solutions and the instructor notes are not in it.
```
"""

SOLUTIONS_NOTE = (
    "\n\n```{admonition} Solutions edition\n"
    "The cells below hold the solution and the model answer; the student edition (`make student`, "
    "`make student-book`) shows `# YOUR CODE HERE` in their place.\n```"
)

SHORT_NOTE = """
```{note}
This edition was built with the short sizes of the tests (`FORMATION_LAB_SHORT=1`): its runs
are shorter than the paper's, so its numbers differ from the full ones (`make book`).
```
"""


class BookError(Exception):
    """A build that failed; its message is the one line printed."""


def _print(line: str, file=None) -> None:
    """Every line the builder prints, escaped (:func:`formation_lib._validate.printable`): no text
    from a notebook, a path or an error can move the cursor, retitle the terminal or hide itself."""
    print(printable(line), file=file or sys.stdout, flush=True)


def _say(message: str) -> None:
    _print(f"{PROG}: {message}")


def _one_line(text) -> str:
    return " ".join(str(text).split())[:300]


def notebooks(folder: Path = NOTEBOOKS) -> list[Path]:
    """The notebooks of ``folder``, in order."""
    return sorted(Path(folder).glob("*.ipynb"))


def toc_entries(index: Path = NOTEBOOKS / "index.md") -> list[str]:
    """The documents listed in the toctree directives of ``index``, in order."""
    entries, inside = [], False
    for line in Path(index).read_text(encoding="utf-8").splitlines():
        stripped = line.strip()
        if stripped.startswith("```{toctree}"):
            inside = True
        elif inside and stripped.startswith("```"):
            inside = False
        elif inside and stripped and not stripped.startswith(":"):
            entries.append(stripped)
    return entries


def _shows_still(cell) -> bool:
    return any(WIDGET_VIEW in out.get("data", {}) for out in cell.outputs)


def stills(nb) -> int:
    """Keep of each widget output its still picture; drop those without one; how many are kept.

    A widget shows nothing live without a kernel: one whose display carries an ``image/png``
    (the explorer of notebook 05) is shown as that picture; the others (progress bars) would
    show only their Python text, frozen at its first state, and are left out of the book.
    """
    kept = 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        outputs = []
        for out in cell.outputs:
            data = out.get("data", {})
            if WIDGET_VIEW in data:
                if "image/png" not in data:
                    continue
                kept += 1
            outputs.append(out)
        cell.outputs = outputs
    return kept


def _reasons(raw) -> str | None:
    """Why the parsed JSON ``raw`` is not a notebook of nbformat 4, or None."""
    if not isinstance(raw, dict):
        return f"a JSON {type(raw).__name__}, not an object"
    version = raw.get("nbformat")
    if type(version) is not int or version != 4:
        return f"nbformat {json.dumps(version)[:20]}, the book reads nbformat 4"
    return None


def read_notebook(path: Path):
    """The notebook ``path``, nbformat 4 and valid; else ``NAME is not a notebook: why``."""
    try:
        text = Path(path).read_bytes().decode("utf-8")
        why = _reasons(json.loads(text))
        if why is None:
            nb = nbformat.reads(text, as_version=4)
            nbformat.validate(nb)
            return nb
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
    except nbformat.ValidationError as exc:
        why = f"invalid: {exc.message}"
    except (ValueError, TypeError, KeyError, AttributeError, RecursionError) as exc:
        why = f"{type(exc).__name__}: {exc}"
    raise BookError(f"{Path(path).name} is not a notebook: {_one_line(why)}")


def execute(path: Path, cwd: Path, log: Path):
    """``path`` run top to bottom in a fresh kernel with working folder ``cwd``; the notebook.

    The kernel's own messages go to the file ``log``."""
    from nbclient import NotebookClient

    nb = read_notebook(path)
    client = NotebookClient(
        nb,
        timeout=CELL_TIMEOUT,
        kernel_name="python3",
        store_widget_state=False,  # no widget state in the page: it would need the widget JavaScript
        resources={"metadata": {"path": str(cwd)}},
    )
    index = -1
    # The kernel's own log (not the cells' output, which arrives as outputs) goes to a file.
    with open(log, "wb") as kernel_log:
        try:
            with client.setup_kernel(stderr=kernel_log, stdout=kernel_log):
                for index, cell in enumerate(nb.cells):
                    client.execute_cell(cell, index)
        except Exception as exc:  # a cell's error, a dead kernel, a time-out: one line
            if hasattr(exc, "ename"):
                what = f"{exc.ename}: {exc.evalue}"
            else:
                lines = log.read_text(errors="replace").strip().splitlines()
                what = f"{type(exc).__name__}: {exc}" + (f" (kernel: {lines[-1]})" if lines else "")
            where = f" in cell {index}" if index >= 0 else ""
            raise BookError(f"{path.name} failed{where}: {_one_line(what)}") from None
    if stills(nb):  # the note before the first cell that shows a still
        first = next(i for i, c in enumerate(nb.cells) if c.cell_type == "code" and _shows_still(c))
        nb.cells.insert(first, nbformat.v4.new_markdown_cell(WIDGET_NOTE))
    return nb


def _sphinx(src: Path, html: Path, doctrees: Path) -> list[str]:
    """HTML from ``src`` into ``html``; the warnings."""
    from sphinx.application import Sphinx
    from sphinx.errors import SphinxError

    status, warnings = io.StringIO(), io.StringIO()
    try:
        app = Sphinx(
            str(src),
            None,
            str(html),
            str(doctrees),
            "html",
            confoverrides=dict(SPHINX_CONFIG),
            status=status,
            warning=warnings,
            freshenv=True,
        )
        app.build(force_all=True)
    except (SphinxError, OSError) as exc:
        raise BookError(f"the HTML build failed: {_one_line(exc)}") from None
    if app.statuscode:
        raise BookError(f"the HTML build failed: {_one_line(warnings.getvalue()) or 'see above'}")
    return [line for line in warnings.getvalue().splitlines() if line.strip()]


def _check_sources(folder: Path) -> list[Path]:
    """The notebooks of ``folder``, after checking its pages and the book's packages are there."""
    names = notebooks(folder)
    if not names:
        raise BookError(f"no notebooks in {folder}")
    for path in names:  # all of them before the first runs
        read_notebook(path)
    for page in PAGES:
        if not (folder / page).is_file():
            raise BookError(f"{folder / page} is missing: the book's pages lie beside the notebooks")
    try:
        import myst_nb  # noqa: F401
        import sphinx_book_theme  # noqa: F401
        from sphinx.application import Sphinx  # noqa: F401
    except ImportError as exc:
        raise BookError(
            f"{exc.name} is missing: pip install -r requirements.txt (or the 'book' extra)"
        ) from None
    return names


def _lay_out(work: Path, folder: Path, short: bool, student: bool = False) -> Path:
    """The sources of the book in ``work``: the pages, and links to the folders they include from."""
    src = work / folder.name
    src.mkdir(parents=True)
    for sibling in SIBLINGS:
        if (folder.parent / sibling).is_dir():
            (work / sibling).symlink_to(folder.parent / sibling, target_is_directory=True)
    for page in PAGES:
        if student and page in INSTRUCTOR_ONLY:
            continue
        text = (folder / page).read_text(encoding="utf-8")
        if page == "index.md":
            title, _, rest = text.partition("\n")
            notes = (SHORT_NOTE if short else "") + (STUDENT_NOTE if student else "")
            text = f"{title}\n{notes}{rest}"
            if student:
                hidden = {Path(p).stem for p in INSTRUCTOR_ONLY}
                text = "\n".join(line for line in text.splitlines() if line.strip() not in hidden) + "\n"
        if page == "syllabus.md":
            text = text.replace(GOALS_MARK, learning_goals(folder))
        (src / page).write_text(text, encoding="utf-8")
    return src


def learning_goals(folder: Path = NOTEBOOKS) -> str:
    """Each notebook's title and learning goals, as its first cell states them, in Markdown."""
    parts = []
    for path in notebooks(folder):
        first = read_notebook(path).cells[0].source
        title = first.splitlines()[0].lstrip("# ").strip()
        goals = first.split("**Learning goals.**", 1)[1] if "**Learning goals.**" in first else ""
        lines = goals.strip().splitlines()
        kept = []
        for line in lines:  # the goals' list: its lead-in sentence and its items, up to a blank line
            if not line.strip() and kept and kept[-1].startswith(("- ", "  ")):
                break
            kept.append(line)
        parts.append(f"**{title}.** " + "\n".join(kept).strip())
    return "\n\n".join(parts)


def student_cells(nb, full, name: str):
    """The executed notebook ``nb`` with its exercise cells as the student edition shows them:
    the source of :func:`formation_lib.course.student.student_notebook`, no outputs."""
    from . import student

    mine, _ = student.student_notebook(full, name)
    tagged = (student.SOLUTION, student.CHECK, student.ANSWER)
    for cell, public in zip(nb.cells, mine.cells):
        if any(tag in cell.metadata.get("tags", []) for tag in tagged):
            cell.source = public.source
            if cell.cell_type == "code":
                cell.outputs, cell.execution_count = [], None
    return nb


def mark_solutions(nb):
    """The executed notebook ``nb`` with a note under each exercise's heading that the cells
    after it are the solution (the solutions edition)."""
    from . import student

    for cell in nb.cells:
        if cell.cell_type == "markdown" and student.HEADING.match(cell.source):
            cell.source = cell.source.rstrip() + SOLUTIONS_NOTE
    return nb


def _build(stage: Path, folder: Path, names: list[Path], short: bool, student: bool = False) -> float:
    """Run the notebooks and build the HTML into ``stage``; the notebooks' time [s]."""
    work = stage / "work"
    src = _lay_out(work, folder, short, student)
    started = time.monotonic()
    for k, path in enumerate(names, 1):
        t0 = time.monotonic()
        nb = execute(path, folder, work / f"{path.stem}.kernel.log")
        if student:  # run in full, so that every figure is there; shown as the student edition
            try:
                nb = student_cells(nb, read_notebook(path), path.name)
            except ValueError as exc:
                raise BookError(_one_line(exc)) from None
        else:
            nb = mark_solutions(nb)
        nbformat.write(nb, src / path.name)
        _say(f"[{k}/{len(names)}] {path.stem} ran in {time.monotonic() - t0:.1f} s")
    ran = time.monotonic() - started
    t0 = time.monotonic()
    warnings = _sphinx(src, stage / "html", work / "doctrees")
    for line in warnings:
        _say(f"sphinx: {_one_line(line)}")
    _say(f"HTML built in {time.monotonic() - t0:.1f} s ({len(warnings)} warnings)")
    if not (stage / "html" / "index.html").is_file():
        raise BookError("the HTML build wrote no index.html")
    shutil.rmtree(work)
    shutil.rmtree(stage / "jupyter_execute", ignore_errors=True)  # myst-nb's, empty here
    flags = (" --short" if short else "") + (" --student" if student else "")
    (stage / MARKER).write_text(f"built by python -m formation_lib.course.book{flags}\n", encoding="utf-8")
    return ran


def build_book(out: Path, folder: Path = NOTEBOOKS, short: bool = False, student: bool = False) -> Path:
    """Execute every notebook of ``folder`` and build the book into ``out``; its index.html.

    ``student``: the student edition, every exercise as :mod:`formation_lib.course.student`
    shows it and the instructor notes left out; else the solutions edition, each exercise
    marked as such."""
    out = Path(out).absolute()
    folder = Path(folder).absolute()
    names = _check_sources(folder)
    if not publish.replaceable(out, MARKER):
        raise BookError(f"{out} exists and is not a book built by this command: choose another --out")
    if short:
        os.environ["FORMATION_LAB_SHORT"] = "1"  # the kernels inherit the environment
    out.parent.mkdir(parents=True, exist_ok=True)
    publish.remove_stale(out.parent, out.name)
    stage = publish.stage(out)
    stage.mkdir()
    try:
        ran = _build(stage, folder, names, short, student)
        try:
            publish.publish(stage, out)
        except OSError as exc:  # the folder of OUT not writable, its file system full, ...
            raise BookError(f"cannot put the book at {out}: {exc.strerror or exc}") from None
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    _say(f"{len(names)} notebooks ran in {ran:.1f} s")
    return out / "html" / "index.html"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        _print(f"{PROG}: error: {_one_line(message)}", file=sys.stderr)
        raise SystemExit(2)


def main(argv=None) -> int:
    p = _Parser(prog="python -m formation_lib.course.book", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="build/book", help="folder of the book (default: build/book)")
    p.add_argument("--notebooks", default=str(NOTEBOOKS), help="folder of the notebooks and pages")
    p.add_argument(
        "--short",
        action="store_true",
        default=os.environ.get("FORMATION_LAB_SHORT") == "1",
        help="the short sizes of the tests (also FORMATION_LAB_SHORT=1)",
    )
    p.add_argument("--student", action="store_true", help="the student edition, without solutions")
    args = p.parse_args(argv)
    if not Path(args.notebooks).is_dir():
        p.error(f"--notebooks must be a folder of notebooks, not {args.notebooks!r}")
    try:
        index = build_book(Path(args.out), Path(args.notebooks), short=args.short, student=args.student)
    except BookError as exc:
        _print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 1
    try:
        index = index.relative_to(Path.cwd())
    except ValueError:
        pass
    _print(str(index))
    return 0


if __name__ == "__main__":
    sys.exit(main())
