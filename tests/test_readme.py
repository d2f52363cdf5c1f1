"""The README is a landing page, and no page retypes a number that a study computed.

The rule for tables, in README.md and in the book's own Markdown pages (``book.PAGES``):

* a table that a study computed is never typed: the README holds it inside an include block
  (``<!-- include: data/NAME.md -->`` ... ``<!-- end include -->``, filled by
  ``formation_lib.course.includes`` at the end of ``make figures``), a book page includes the
  file with MyST's ``{include}`` directive;
* any other table holds no measured number (a decimal number, or a number with a unit, a
  per cent or a degree: ``0.95``, ``12 mm``, ``40 %``), unless the comment line just above it
  declares what its numbers are, one of ``DECLARED``: the paper's own words and values, the
  parameters set in ``formation_lib/parameters.py``, or the make targets and their run times.
  Notebook names, figure and equation numbers and references are not measured numbers.
"""

import re
from pathlib import Path

import pytest

from formation_lib.course import book, includes

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_LINES = 150  # room for the paper's claims and where they hold; the rest is the book's
HAL = "https://hal.science/hal-01714851"
#: What the comment above a typed table may declare its numbers to be.
DECLARED = ("the paper", "parameters", "commands", "the course plan")
DECLARATION = re.compile(r"^<!-- table: (?P<kind>[^()]+?)\s*(\(.*\))?\s*-->$")
#: A measured number: a decimal, or a whole number followed by a unit, per cent or degree.
UNITS = r"%|‰|×|°|(?:mm|cm|nm|µm|km|m|ms|µs|us|s|min|h|rad|MB|GB)\b"
MEASURED = re.compile(rf"(?<![\w.])(?:\d+\.\d+|\d+(?=\s?(?:{UNITS})))")
#: Outputs that the README links to before they exist, and the command that builds each.
BUILT = {"build/book/html/index.html": "make book", "build/student": "make student"}
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
PAGES = [ROOT / "notebooks" / name for name in book.PAGES]


def tables(text: str) -> list[tuple[int, list[str]]]:
    """The Markdown tables of ``text`` outside fenced code: (index of the first line, lines)."""
    found, lines, fence, start = [], text.splitlines(), None, None
    for i, line in enumerate([*lines, ""]):
        stripped = line.strip()
        if fence is None and stripped.startswith(("```", "~~~")):
            fence = stripped[:3]
        elif fence is not None and stripped.startswith(fence):
            fence = None
            continue
        is_row = fence is None and stripped.startswith("|")
        if is_row and start is None:
            start = i
        elif not is_row and start is not None:
            found.append((start, lines[start:i]))
            start = None
    return found


def measured(line: str) -> list[str]:
    """The measured numbers of a table row: code spans, link targets and references left out."""
    line = re.sub(r"`[^`]*`", "", line)
    line = re.sub(r"\]\([^)]*\)", "]", line)
    line = re.sub(r"(?:Figs?\.|eqs?\.|refs?\.|§)\s*[\[(]?\d+[\])]?(?:\s*[–-]\s*[\[(]?\d+[\])]?)*", "", line)
    return MEASURED.findall(line)


def in_blocks(text: str) -> set[int]:
    """The indices of the lines of ``text`` inside the README's include blocks."""
    inside, lines, current = set(), text.splitlines(), False
    for i, line in enumerate(lines):
        if includes.OPEN.match(line):
            current = True
        elif line.strip() == includes.END:
            current = False
        elif current:
            inside.add(i)
    return inside


def typed_tables_with_numbers(path: Path) -> list[str]:
    """The rows of typed, undeclared tables of ``path`` that hold a measured number."""
    text = path.read_text(encoding="utf-8")
    lines, included, bad = text.splitlines(), in_blocks(text), []
    for start, rows in tables(text):
        if start in included:
            continue
        above = lines[start - 1].strip() if start > 0 else ""
        declared = DECLARATION.match(above)
        if declared:
            assert declared["kind"] in DECLARED, f"{path.name}: unknown table declaration {above!r}"
            continue
        bad += [f"{path.name}: {row[:100]} ({', '.join(measured(row))})" for row in rows[2:] if measured(row)]
    return bad


# -- the landing page --------------------------------------------------------------------------


def test_the_readme_is_a_landing_page():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= MAX_LINES, f"README.md is over {MAX_LINES} lines: move it to the book"
    for must in ("make figures", "make test", HAL):
        assert must in text, f"README.md does not say {must!r}"
    assert re.search(r"!\[[^\]]*\]\(figures/[^)]+\.png\)", text), "README.md shows no figure"


def test_every_include_block_holds_its_file_as_it_is():
    text = README.read_text(encoding="utf-8")
    found = includes.blocks(text)
    assert found, "README.md has no include block"
    for path, body in found:
        assert path.startswith(("data/", "benchmarks/")) and path.endswith(".md"), path
        current = (ROOT / path).read_text(encoding="utf-8").strip()
        assert body == current, f"the include block of {path} is stale: run make figures"
    assert includes.rewrite(text) == text


def test_every_relative_link_of_the_readme_leads_somewhere():
    text = README.read_text(encoding="utf-8")
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        path = target.split("#")[0]
        if path in BUILT:
            assert BUILT[path] in text, f"README.md links to {path} without saying how to build it"
        else:
            assert (ROOT / path).exists(), f"README.md links to {path}, which does not exist"


# -- no number typed twice ----------------------------------------------------------------------


@pytest.mark.parametrize("path", [README, *PAGES], ids=lambda p: p.name)
def test_no_table_retypes_a_study_number(path):
    assert typed_tables_with_numbers(path) == []


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_a_page_includes_files_of_data_and_links_to_pages_that_exist(path):
    text = path.read_text(encoding="utf-8")
    for target in re.findall(r"^```\{include\}\s+(\S+)\s*$", text, re.M):
        assert target.startswith("../data/") and target.endswith(".md"), f"{path.name} includes {target}"
        assert (path.parent / target).is_file(), f"{path.name} includes {target}, which does not exist"
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        assert (path.parent / target.split("#")[0]).exists(), f"{path.name} links to {target}"


def test_the_rule_tells_typed_numbers_from_names_and_references():
    assert measured("| [06_monte_carlo](notebooks/06_monte_carlo.ipynb) | Figs. 7–12, eq. (21) |") == []
    assert measured("| 12 | the elliptic cycle (ref. [25]), §IV-A, eqs. (14)–(19) |") == []
    assert measured("| 02 | d_S falls like 1/t; `0.13 m` in code |") == []
    assert measured("| exact | 0.25 | 19 mm | 40 % | 120° |") == ["0.25", "19", "40", "120"]


def test_a_typed_table_needs_a_declaration(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("| mode | error |\n| --- | --- |\n| separate | 19.7 mm |\n", encoding="utf-8")
    assert len(typed_tables_with_numbers(page)) == 1
    page.write_text("<!-- table: parameters -->\n" + page.read_text(encoding="utf-8"), encoding="utf-8")
    assert typed_tables_with_numbers(page) == []
    page.write_text("```\n| a | 1.5 |\n```\n", encoding="utf-8")  # a table in code is no table
    assert typed_tables_with_numbers(page) == []


# -- the include blocks ------------------------------------------------------------------------


def _repo(tmp_path, table="| a | b |\n| --- | --- |\n| 1 | 2 |\n"):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "t.md").write_text(table, encoding="utf-8")
    readme = tmp_path / "README.md"
    stale = "# x\n\n<!-- include: data/t.md -->\nold\n<!-- end include -->\n\nend\n"
    readme.write_text(stale, encoding="utf-8")
    return readme


def test_update_fills_a_stale_block_from_its_file(tmp_path):
    readme = _repo(tmp_path)
    assert includes.update(readme, tmp_path) is True
    text = readme.read_text(encoding="utf-8")
    table = "| a | b |\n| --- | --- |\n| 1 | 2 |"
    assert text == f"# x\n\n<!-- include: data/t.md -->\n\n{table}\n\n<!-- end include -->\n\nend\n"
    assert includes.blocks(text) == [("data/t.md", "| a | b |\n| --- | --- |\n| 1 | 2 |")]
    assert includes.update(readme, tmp_path) is False  # nothing to change: not rewritten
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md", "data"]  # no temporary left


@pytest.mark.parametrize(
    "text, message",
    [
        ("<!-- include: data/t.md -->\nx\n", "needs its own"),
        ("x\n<!-- end include -->\n", "needs its own"),
        ("<!-- include: data/none.md -->\n<!-- end include -->\n", "no such file"),
        ("<!-- include: ../outside.md -->\n<!-- end include -->\n", "inside the repository"),
    ],
)
def test_a_bad_block_is_refused_and_nothing_is_written(tmp_path, text, message):
    readme = _repo(tmp_path)
    readme.write_text(text, encoding="utf-8")
    (tmp_path.parent / "outside.md").write_text("| a |\n", encoding="utf-8")
    with pytest.raises(includes.IncludeError, match=message):
        includes.update(readme, tmp_path)
    assert readme.read_text(encoding="utf-8") == text


def test_the_command_answers_in_one_line(tmp_path, capsys):
    missing = tmp_path / "README.md"
    assert includes.main([str(missing)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("includes: error: ")
