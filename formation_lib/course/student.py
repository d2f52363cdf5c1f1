"""The student edition of the notebooks: the exercises' solutions removed, their checks kept.

``python -m formation_lib.course.student --out DIR`` (``make student``) writes every notebook
of ``notebooks/`` into ``DIR`` and prints one line per notebook: its number of exercises and
the path written.

**The exercise convention**, shared by every notebook:

* An exercise is a Markdown cell starting ``### Exercise N.k — <title>`` (``N`` the number of
  the notebook, ``k`` counting its exercises) that states the task;
* then a code cell tagged ``solution`` (in ``cell.metadata.tags``) whose solution lines sit
  between the lines ``### BEGIN SOLUTION`` and ``### END SOLUTION``; the lines outside the
  markers (the given data, a print of the answer) are part of the task;
* then, right after it, a code cell tagged ``check`` of plain ``assert`` statements with
  explicit tolerances against an independent computation, ending with
  ``print("Exercise N.k: correct")``;
* optionally, right after the check, Markdown cells tagged ``answer``: a written answer to the
  exercise's conceptual question, graded by hand. The full notebook holds the model answer;
  the student edition holds :data:`TEXT_STUB` in its place, as nbgrader's release does.

In the student edition every BEGIN/END block, markers included, becomes the two lines
``# YOUR CODE HERE`` and ``raise NotImplementedError()``, indented as the BEGIN marker was;
every code cell loses its outputs and execution count. A cell keeps only its kind, id,
source and the tags of :data:`KEPT_TAGS`: no other cell metadata, no attachments. The
notebook keeps only the metadata that picks its kernel (:data:`KEPT_METADATA`), so no
widget state nor any other text stored beside the cells. Everything else (the check cells,
every other cell's source) is unchanged. The full notebooks, solutions in, run in the test
suite, so each solution passes its check.

**What is refused.** A notebook that breaks the convention (a BEGIN without END, an END
without BEGIN, nested markers, a solution without its heading or its check, a ``solution``
cell without markers), and one whose student edition would still give a solution away:

* a line that looks like a marker but is not one exactly (``### BEGIN_SOLUTION``,
  ``# BEGIN-SOLUTION``, ``begin solution``, a zero-width or look-alike character inside;
  matched after Unicode normalisation, see :mod:`formation_lib.course.leaks`), in any cell;
* a marker, exact or not, in any cell but a code cell tagged ``solution``: Markdown, raw,
  check and untagged code cells alike (no other kind of cell is stripped, so a marker there
  would only hide an answer from the builder, not from the student);
* **an answer outside its block.** Solution cells are recognised only by their tag: a code
  cell not tagged ``solution`` is copied whole, whatever it computes, and the builder cannot
  tell an answer from ordinary code by what it does. What it can tell is the text: a line
  of any solution block found again in any other cell (an untagged code cell, a check cell,
  Markdown, raw) or outside the blocks of its own cell is refused, as
  :mod:`formation_lib.course.leaks` defines it (spacing and invisible characters ignored;
  a long line also inside a longer one). An answer written differently in an untagged cell
  is not recognised; keeping answers inside the blocks is the author's part.

Each refusal is a one-line ``ValueError`` naming the notebook, the cell and the line; the
command prints it on standard error and exits with status 2, having written nothing.

Beside the notebooks the edition holds ``README.md``, its front page (how to start, each
chapter with its number of exercises), and the syllabus and the notation (:data:`COURSE_PAGES`);
never the instructor notes.

**The output folder** must be apart from the notebooks: one that is the notebooks folder
(by any spelling or link), lies inside it, holds it, or holds a link to (or a second name
of) one of the full notebooks is refused in one line before anything is written
(:mod:`formation_lib.course.apart`). Each file is written atomically
(:func:`formation_lib.files.atomic_write`); all notebooks are read and converted first, so a
refusal leaves the output folder as it was.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import nbformat

from .._validate import printable
from ..files import atomic_write, read_bounded
from . import apart, leaks

PROG = "python -m formation_lib.course.student"
BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
#: What a student finds in place of each solution block.
PLACEHOLDER = ("# YOUR CODE HERE", "raise NotImplementedError()")
SOLUTION, CHECK, ANSWER = "solution", "check", "answer"
#: What a student finds in place of a written answer (nbgrader's text stub).
TEXT_STUB = "YOUR ANSWER HERE"
#: The heading of an exercise; group 1 is N, group 2 is k.
HEADING = re.compile(r"### Exercise (\d+)\.(\d+) — \S")
#: The tags a student edition keeps (the exercises', the app's, the book's remove-input and
#: remove-cell); others are dropped.
KEPT_TAGS = (SOLUTION, CHECK, ANSWER, "notebook-only", "remove-input", "remove-cell")
#: The notebook metadata a student edition keeps: what picks and highlights its kernel.
KEPT_METADATA = {
    "kernelspec": ("name", "display_name", "language"),
    "language_info": ("name", "pygments_lexer", "file_extension", "mimetype"),
}
NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
#: The book's pages a student edition carries beside the notebooks (the instructor notes not).
COURSE_PAGES = ("syllabus.md", "notation.md")
MAX_BYTES = 50_000_000  # a notebook stored without outputs is far smaller


@dataclass(frozen=True)
class Written:
    """One notebook of the student edition: its name, number of exercises and path."""

    name: str
    exercises: int
    path: Path


def one_line(text) -> str:
    return printable(" ".join(str(text).split()))


def _tags(cell) -> list:
    tags = cell.get("metadata", {}).get("tags", [])
    return list(tags) if isinstance(tags, (list, tuple)) else []


def strip_solution(source: str, where: str = "cell") -> str:
    """``source`` with each BEGIN/END SOLUTION block replaced by :data:`PLACEHOLDER`.

    Raises
    ------
    ValueError
        If the cell has no block, or a marker is unpaired, nested or misspelt.
    """
    out, inside, blocks = [], False, 0
    for number, line in enumerate(source.splitlines(), 1):
        marker = line.strip()
        if marker == BEGIN:
            if inside:
                raise ValueError(f"{where}, line {number}: {BEGIN!r} inside a solution block")
            inside, blocks = True, blocks + 1
            indent = line[: len(line) - len(line.lstrip())]
            out.extend(indent + p for p in PLACEHOLDER)
        elif marker == END:
            if not inside:
                raise ValueError(f"{where}, line {number}: {END!r} without {BEGIN!r}")
            inside = False
        elif leaks.looks_like_marker(line):
            raise ValueError(
                f"{where}, line {number}: a marker must read {BEGIN!r} or {END!r}, got {leaks.shown(line)}"
            )
        elif not inside:
            out.append(line)
    if inside:
        raise ValueError(f"{where}: {BEGIN!r} without {END!r}")
    if not blocks:
        raise ValueError(f"{where} is tagged {SOLUTION!r} but holds no {BEGIN!r} ... {END!r} block")
    return "\n".join(out) + ("\n" if source.endswith("\n") else "")


def _number(name: str):
    digits = re.match(r"\d+", name)
    return int(digits.group()) if digits else None


def student_notebook(nb, name: str = "notebook"):
    """The student edition of one notebook and its number of exercises (see the module notes).

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The full notebook, version 4; it is not changed.
    name : str
        Its file name, for messages; a leading number is the ``N`` its exercises must carry.

    Returns
    -------
    (nbformat.NotebookNode, int)

    Raises
    ------
    ValueError
        In one line naming the notebook and the cell, if it breaks the exercise convention or
        its student edition would still show a solution line or a marker lookalike.
    """
    cells = nb.get("cells")
    if not isinstance(cells, list):
        raise ValueError(f"{name}: not a notebook (no list of cells)")
    want = _number(name)
    public = [_public_cell(cell) for cell in cells]
    headings = {}  # cell index -> "N.k"
    solved, secrets = set(), {}
    for index, cell in enumerate(cells):
        where = f"{name}, cell {index}"
        kind, tags, source = cell.get("cell_type"), _tags(cell), _text(cell)
        if ANSWER in tags:
            public[index]["source"] = _written_answer(where, kind, cells, index)
            continue
        if kind == "markdown":
            _add_heading(headings, index, _heading(where, source, tags, want), where)
        elif kind == "code" and SOLUTION in tags:
            if CHECK in tags:
                raise ValueError(f"{where}: a cell is either {SOLUTION!r} or {CHECK!r}, not both")
            public[index]["source"] = strip_solution(source, where)
            secrets.update((k, v) for k, v in _secrets(source, index).items() if k not in secrets)
            solved.add(_solved_heading(name, cells, index, headings, solved))
            continue
        elif kind == "code" and CHECK in tags:
            _follows_solution(where, cells, index)
        elif kind != "code" and (SOLUTION in tags or CHECK in tags):
            raise ValueError(f"{where}: only code cells may be tagged {SOLUTION!r} or {CHECK!r}")
        _no_markers(where, kind, source)
    unsolved = sorted(set(headings) - solved)
    if unsolved:
        raise ValueError(f"{name}, cell {unsolved[0]}: Exercise {headings[unsolved[0]]} has no solution cell")
    out = _public_notebook(nb, public)
    texts = [(f"{name}, cell {i}", text) for i, cell in enumerate(out.cells) for text in leaks.strings(cell)]
    texts += [(f"{name}, notebook metadata", text) for text in leaks.strings(out.metadata)]
    leak = leaks.first_leak(texts, secrets)
    if leak is not None:
        raise ValueError(f"{leak}, and the student edition would show it")
    return out, len(headings)


def _no_markers(where: str, kind, source: str) -> None:
    for number, line in enumerate(source.splitlines(), 1):
        if leaks.looks_like_marker(line):
            raise ValueError(
                f"{where}, line {number}: solution markers in a {kind} cell not tagged {SOLUTION!r}"
                f" ({leaks.shown(line)})"
            )


def _secrets(source: str, index: int) -> dict:
    """The solution lines of a solution cell that tell something, squashed, each mapped to
    where it comes from."""
    found, inside = {}, False
    for number, line in enumerate(source.splitlines(), 1):
        marker = line.strip()
        if marker in (BEGIN, END):
            inside = marker == BEGIN
        elif inside and marker not in PLACEHOLDER:
            for text in (line, leaks.code_of(line)):
                if leaks.tells(text):
                    found.setdefault(leaks.squash(text), f"line {number} of the solution in cell {index}")
    return found


def _public_cell(cell) -> dict:
    """What a student gets of a cell: its kind, id, source and the tags the course uses;
    no other metadata, no attachments, no outputs."""
    kind = cell.get("cell_type")
    kept = {"cell_type": kind, "metadata": {}, "source": _text(cell)}
    if "id" in cell:
        kept["id"] = cell["id"]
    tags = [tag for tag in _tags(cell) if tag in KEPT_TAGS]
    if tags:
        kept["metadata"]["tags"] = tags
    if kind == "code":
        kept.update(outputs=[], execution_count=None)
    return kept


def _public_notebook(nb, cells: list):
    """The notebook of the public ``cells`` with only the metadata that picks its kernel."""
    given = nb.get("metadata", {})
    metadata = {}
    for key, fields in KEPT_METADATA.items():
        value = given.get(key) if isinstance(given, dict) else None
        if isinstance(value, dict):
            metadata[key] = {k: v for k, v in value.items() if k in fields and isinstance(v, str)}
    return nbformat.from_dict(
        {
            "nbformat": nb.get("nbformat", 4),
            "nbformat_minor": nb.get("nbformat_minor", 5),
            "metadata": metadata,
            "cells": cells,
        }
    )


def _text(cell) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else str(source)


def _heading(where: str, source: str, tags: list, want: int | None) -> str | None:
    """The label "N.k" of a Markdown cell's exercise heading, None if it is none."""
    if SOLUTION in tags or CHECK in tags:
        raise ValueError(f"{where}: only code cells may be tagged {SOLUTION!r} or {CHECK!r}")
    if not source.startswith("### Exercise"):
        return None
    found = HEADING.match(source)
    if not found:
        raise ValueError(f"{where}: an exercise heading must read '### Exercise N.k — <title>'")
    label = f"{int(found.group(1))}.{int(found.group(2))}"
    if want is not None and int(found.group(1)) != want:
        raise ValueError(f"{where}: Exercise {label} in notebook {want:02d} must be numbered {want}.k")
    return label


def _add_heading(headings: dict, index: int, label: str | None, where: str) -> None:
    if label is not None:
        if label in headings.values():
            raise ValueError(f"{where}: a second Exercise {label}")
        headings[index] = label


def _written_answer(where: str, kind, cells: list, index: int) -> str:
    """What the student sees of a written answer, a Markdown cell right after its exercise's
    check (or another answer): :data:`TEXT_STUB`."""
    if kind != "markdown":
        raise ValueError(f"{where}: only Markdown cells may be tagged {ANSWER!r}")
    tags = _tags(cells[index - 1]) if index else []
    if SOLUTION in _tags(cells[index]) or CHECK in _tags(cells[index]):
        raise ValueError(f"{where}: a cell is either {ANSWER!r} or {SOLUTION!r}/{CHECK!r}, not both")
    if CHECK not in tags and ANSWER not in tags:
        raise ValueError(f"{where}: an {ANSWER!r} cell must follow its exercise's {CHECK!r} cell")
    _no_markers(where, kind, _text(cells[index]))
    return TEXT_STUB


def _follows_solution(where: str, cells: list, index: int) -> None:
    before = cells[index - 1] if index else None
    if before is None or before.get("cell_type") != "code" or SOLUTION not in _tags(before):
        raise ValueError(f"{where}: a {CHECK!r} cell must follow its {SOLUTION!r} cell")


def _solved_heading(name: str, cells: list, index: int, headings: dict, solved: set) -> int:
    """The heading cell the solution cell ``index`` solves; checks that a heading of its own
    precedes it and its check cell, ending with the exercise's print, follows it."""
    where = f"{name}, cell {index}"
    heading = max((k for k in range(index) if cells[k].get("cell_type") == "markdown"), default=None)
    if heading not in headings or heading in solved:
        raise ValueError(f"{where}: a solution cell must follow its own '### Exercise N.k — ' heading")
    after = cells[index + 1] if index + 1 < len(cells) else None
    if after is None or after.get("cell_type") != "code" or CHECK not in _tags(after):
        raise ValueError(f"{where}: a solution cell must be followed by its {CHECK!r} cell")
    last = (_text(after).strip().splitlines() or [""])[-1].strip()
    expected = f'print("Exercise {headings[heading]}: correct")'
    if last != expected:
        raise ValueError(f"{name}, cell {index + 1}: a check cell must end with {expected}")
    return heading


def notebook_paths(notebooks, out, apart_why: str) -> list[Path]:
    """The notebooks of the folder ``notebooks`` an edition is made from into the folder ``out``;
    a one-line ValueError if either is not a folder, there is no notebook, or ``out`` is not apart
    from them (``apart_why`` ends that message)."""
    source, target = Path(notebooks), Path(out)
    if not source.is_dir():
        raise ValueError(f"notebooks must be a folder of notebooks, got {str(source)!r}")
    if target.exists() and not target.is_dir():
        raise ValueError(f"out must be a folder, got the file {str(target)!r}")
    paths = sorted(source.glob("*.ipynb"))
    if not paths:
        raise ValueError(f"notebooks: no .ipynb file in {str(source)!r}")
    why = apart.overlap(source, target, [p.name for p in paths])
    if why is not None:
        raise ValueError(f"out {str(target)!r}, notebooks {str(source)!r}: {why}; {apart_why}")
    return paths


def load_chapter(path: Path):
    text = read_bounded(path, MAX_BYTES, "notebook").decode("utf-8", errors="strict")
    try:
        nb = nbformat.reads(text, as_version=4)
        nbformat.validate(nb)
    except Exception as exc:  # nbformat raises several kinds (JSON, validation, version)
        raise ValueError(f"{path.name}: not a valid notebook ({one_line(exc)[:200]})") from None
    return nb


def build_edition(out, notebooks=NOTEBOOKS) -> list[Written]:
    """Write the student edition of every notebook of ``notebooks`` into the folder ``out``.

    Every notebook is read and converted before anything is written, so a notebook that
    breaks the convention leaves ``out`` as it was. ``out`` is created if missing.

    Returns
    -------
    list of Written
        One per notebook, in name order.

    Raises
    ------
    ValueError
        In one line: ``out`` is not a folder, ``notebooks`` holds no notebook, or a notebook
        is unreadable or breaks the exercise convention.
    """
    paths = notebook_paths(
        notebooks,
        out,
        "the student edition needs a folder apart from the full notebooks, or it would "
        "overwrite their solutions",
    )
    source, target = Path(notebooks), Path(out)
    editions = []
    for path in paths:
        try:
            editions.append((path.name, *student_notebook(load_chapter(path), path.name)))
        except UnicodeDecodeError:
            raise ValueError(f"{path.name}: not UTF-8 text") from None
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"out: cannot create the folder {str(target)!r} ({exc.strerror or exc})") from None
    written = []
    for name, nb, count in editions:
        text = nbformat.writes(nb)
        path = atomic_write(target / name, (text if text.endswith("\n") else text + "\n").encode("utf-8"))
        written.append(Written(name, count, path))
    for page in COURSE_PAGES:  # the syllabus and the notation, as they are
        if (source / page).is_file():
            atomic_write(target / page, (source / page).read_bytes())
    atomic_write(target / "README.md", index_page(written).encode("utf-8"))
    return written


def index_page(written: list[Written]) -> str:
    """The student edition's front page: how to start, and each chapter with its exercises."""
    lines = [
        "# formation-lab, student edition",
        "",
        "The chapters of the course on *Cooperative On-line Object Detection using Multi-Robot",
        "Formation* ([HAL hal-01714851](https://hal.science/hal-01714851)), one notebook each, in",
        "order. Open a chapter, run it top to bottom (Run All): its figures come first, its",
        "exercises last. Complete each cell marked `# YOUR CODE HERE` (delete the",
        "`raise NotImplementedError()` line) and run the check cell after it; a cell that reads",
        f"`{TEXT_STUB}` takes a written answer. `syllabus.md` gives the order, the time each",
        "chapter takes and what it needs; `notation.md` the symbols.",
        "",
    ]
    for w in written:
        lines.append(f"- [{w.name}]({w.name}): {w.exercises} exercise{'' if w.exercises == 1 else 's'}")
    return "\n".join(lines) + "\n"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        print(f"{PROG}: error: {one_line(message)}", file=sys.stderr)
        raise SystemExit(2)


def main(argv=None) -> int:
    """Entry point; returns the exit status (2 and one line on standard error for a mistake)."""
    parser = _Parser(prog=PROG, description="Write the student edition of the notebooks.")
    parser.add_argument("--out", required=True, help="folder for the student edition (created if missing)")
    parser.add_argument("--notebooks", default=str(NOTEBOOKS), help="folder of the full notebooks")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        written = build_edition(args.out, args.notebooks)
    except (ValueError, OSError) as exc:
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    for w in written:
        print(printable(f"{w.name}: {w.exercises} exercise{'' if w.exercises == 1 else 's'} -> {w.path}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
