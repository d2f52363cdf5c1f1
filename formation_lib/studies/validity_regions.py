"""What the validity map supports: its region statements, computed from its intervals.

A cell of the map (:mod:`~formation_lib.studies.validity`) measures the fraction of its random
starts for which a claim holds, and its 95 % Wilson interval. With that confidence a claim
*holds for most starts* in a cell whose interval lies above :data:`~.validity.MOST`, *fails*
in one whose interval lies below, and the cell is *undecided* otherwise
(:func:`~.validity.verdict`). Every statement of this module speaks of a set of cells that
share one verdict, and carries the bound it prints: "holds in at least x of the starts" means
that every one of its cells has a lower end >= x (rounded down), "in at most x" that every
upper end is <= x (rounded up). The statements are written into the study's Markdown
(:func:`summary_markdown`, :func:`regions_markdown`), which the README and the book include,
so that no number of the map is typed by hand and each is regenerated with the runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from .. import _validate as check
from .validity import AXIS_LABELS, CLAIMS, MOST, ValidityStudy, interval_text, round_down, round_up, verdict

#: The axis along which the regions are told, where a slice has it: the node distance.
ALONG = "D"
_UNITS = {"D": " R_R", "phi": "°", "turn_rate": " rad/s", "layout": "", "max_range": " m"}


@dataclass(frozen=True)
class Statement:
    """A statement about the cells of the map that share one verdict for one claim.

    Attributes
    ----------
    text : str
        As written into the tables.
    claim : str
        A key of :data:`~.validity.CLAIMS`.
    cells : tuple of int
        The rows of ``study.cells`` it speaks of, at least one.
    verdict : str
        ``"holds"``, ``"fails"`` or ``"undecided"``: every cell of ``cells`` has it.
    bound : float
        ``holds``: every cell's lower end is >= bound; ``fails``: every upper end is <= bound;
        NaN for ``undecided``.
    """

    text: str
    claim: str
    cells: tuple
    verdict: str
    bound: float


def verdicts(study: ValidityStudy) -> pd.DataFrame:
    """Each cell's verdict per claim: a frame like ``study.cells[CLAIMS]`` of ``holds``,
    ``fails`` or ``undecided``."""
    check.instance("study", study, ValidityStudy)
    c = study.cells
    return pd.DataFrame(
        {claim: [verdict(lo, hi) for lo, hi in zip(c[f"{claim}_lo"], c[f"{claim}_hi"])] for claim in CLAIMS},
        index=c.index,
    )


def _about(study: ValidityStudy, claim: str, rows, kind: str, text: str) -> Statement:
    """The statement ``text`` of ``rows`` (all of verdict ``kind``), with its bound; ``text``
    may hold ``{bound}``."""
    c = study.cells.loc[list(rows)]
    bound = (
        round_down(c[f"{claim}_lo"].min())
        if kind == "holds"
        else round_up(c[f"{claim}_hi"].max())
        if kind == "fails"
        else math.nan
    )
    return Statement(text.format(bound=f"{bound:.2f}"), claim, tuple(int(r) for r in rows), kind, bound)


def _fmt(axis: str, value) -> str:
    return f"{value}" if isinstance(value, str) else f"{value:g}{_UNITS[axis]}"


def paper_statements(study: ValidityStudy) -> list[Statement]:
    """One statement per claim at the paper's cell: its verdict, fraction and interval."""
    c, v = study.cells, verdicts(study)
    row = int(c.index[c["paper"]][0])
    out = []
    for claim, (short, _) in CLAIMS.items():
        cell = c.loc[row]
        kind = v.loc[row, claim]
        word = {"holds": "holds", "fails": "fails", "undecided": "is undecided"}[kind]
        text = f"{short} {word} ({interval_text(cell[claim], cell[f'{claim}_lo'], cell[f'{claim}_hi'])})"
        out.append(_about(study, claim, [row], kind, text))
    return out


#: How a count of cells of one verdict is written: the cells, and their bound.
COUNTS = {"holds": "{n}, each ≥ {{bound}}", "fails": "{n}, each ≤ {{bound}}", "undecided": "{n}"}


def count_statements(study: ValidityStudy) -> list[Statement]:
    """Per claim and verdict, the cells of the whole map that have it (none: no statement)."""
    v, out = verdicts(study), []
    for claim in CLAIMS:
        for kind, text in (
            ("holds", "{n}, each ≥ {{bound}}"),
            ("fails", "{n}, each ≤ {{bound}}"),
            ("undecided", "{n}"),
        ):
            rows = list(v.index[v[claim] == kind])
            if rows:
                out.append(_about(study, claim, rows, kind, text.format(n=len(rows))))
    return out


def lines(study: ValidityStudy) -> list[tuple[str, str, str, object, list[int]]]:
    """The lines of cells along :data:`ALONG` (or a slice's ``y`` where it lacks it): per slice
    and value of its other axis, ``(slice, along, other axis, value, rows sorted along the line)``."""
    c, out = study.cells, []
    for s in study.slices:
        along = ALONG if ALONG in (s.x, s.y) else s.y
        other = s.x if along == s.y else s.y
        order = s.y_values if along == s.y else s.x_values
        mine = c[c["slice"] == s.name]
        for value in s.x_values if other == s.x else s.y_values:
            on = mine[mine[other] == value]
            rows = [int(on.index[on[along] == a][0]) for a in order]
            out.append((s.name, along, other, value, rows))
    return out


def _runs(study: ValidityStudy, claim: str, rows: list[int]) -> list[tuple[str, list[int]]]:
    """``rows`` cut into runs of one verdict: ``(verdict, rows)`` in order along the line."""
    v = verdicts(study)[claim]
    out: list[tuple[str, list[int]]] = []
    for r in rows:
        if out and out[-1][0] == v[r]:
            out[-1][1].append(r)
        else:
            out.append((v[r], [r]))
    return out


def line_statements(study: ValidityStudy) -> list[tuple[str, str, object, str, list[Statement]]]:
    """Along each line of :func:`lines`, per claim, one statement per run of one verdict."""
    c, out = study.cells, []
    for name, along, other, value, rows in lines(study):
        for claim in CLAIMS:
            said = []
            for kind, run in _runs(study, claim, rows):
                first, last = c.loc[run[0], along], c.loc[run[-1], along]
                where = _fmt(along, first)
                if len(run) > 1:  # a range of numbers, its unit once; layouts, named
                    where = f"{first}–{last}" if isinstance(first, str) else f"{first:g}–{_fmt(along, last)}"
                text = {
                    "holds": f"{where}: holds (≥ {{bound}})",
                    "fails": f"{where}: fails (≤ {{bound}})",
                    "undecided": f"{where}: undecided",
                }[kind]
                said.append(_about(study, claim, run, kind, text))
            out.append((name, other, value, claim, said))
    return out


def _prefix(study: ValidityStudy, claim: str, rows: list[int]) -> list[int]:
    """The longest start of ``rows`` (along a line, the narrowest first) where ``claim`` holds."""
    runs = _runs(study, claim, rows)
    return runs[0][1] if runs and runs[0][0] == "holds" else []


def reach_statements(study: ValidityStudy, claim: str = "c3") -> list[Statement]:
    """How far in D a claim holds for most starts from the narrowest formation out.

    For every slice that varies D: if the claim holds on every line of the slice from the
    narrowest D out, the widest D to which it holds on all of them; then, per line, the widest
    D to which it holds on that line.
    """
    check.choice("claim", claim, tuple(CLAIMS))
    c, short, out = study.cells, CLAIMS[claim][0], []
    by_slice: dict[str, list] = {}
    for name, along, other, value, rows in lines(study):
        if along == ALONG:
            by_slice.setdefault(name, []).append((other, value, _prefix(study, claim, rows)))
    for found in by_slice.values():
        other = found[0][0]
        if all(p for _, _, p in found):
            widest = min(len(p) for _, _, p in found)
            rows = [r for _, _, p in found for r in p[:widest]]
            d = _fmt(ALONG, c.loc[found[0][2][widest - 1], ALONG])
            values = [_fmt(other, v) for _, v, _ in found]
            text = (
                f"{short} holds in at least {{bound}} of the starts for D ≤ {d} at every "
                f"{AXIS_LABELS[other].split(' [')[0]} mapped ({values[0]} to {values[-1]})"
            )
            out.append(_about(study, claim, rows, "holds", text))
        for _, value, p in found:
            if p:
                d = _fmt(ALONG, c.loc[p[-1], ALONG])
                label = AXIS_LABELS[other].split(" [")[0]
                text = f"{short} at {label} = {_fmt(other, value)}: holds in at least {{bound}} for D ≤ {d}"
                out.append(_about(study, claim, p, "holds", text))
    return out


def summary_markdown(study: ValidityStudy) -> str:
    """The map's headline statements and, per claim, how many cells hold, fail or are undecided."""
    check.instance("study", study, ValidityStudy)
    n, cells = study.starts, len(study.cells)
    head = (
        f"From {n} random starts a cell (seed {study.seed}), {cells} cells; each fraction with its "
        f"95 % Wilson interval. A claim holds for most starts in a cell when the interval lies "
        f"above {MOST:g}, fails when it lies below, and the cell is undecided otherwise "
        "(`formation_lib.studies.validity_regions`).\n\n"
    )
    paper = "; ".join(s.text for s in paper_statements(study))
    lines_ = [f"- At the paper's cell: {paper}."]
    lines_ += [f"- {s.text}." for s in reach_statements(study) if "every" in s.text]
    said = {(st.claim, st.verdict): st.text for st in count_statements(study)}
    kinds = ("holds", "fails", "undecided")
    table = ["| claim | holds for most starts | fails | undecided |", "| --- | --- | --- | --- |"]
    for claim, (short, label) in CLAIMS.items():
        table.append(f"| {short}: {label} | " + " | ".join(said.get((claim, k), "0") for k in kinds) + " |")
    return head + "\n".join(lines_) + f"\n\nCells of the {cells} per verdict:\n\n" + "\n".join(table) + "\n"


def regions_markdown(study: ValidityStudy) -> str:
    """Along each line of the map, where each claim holds, fails or is undecided."""
    check.instance("study", study, ValidityStudy)
    head = (
        "Along each line of the map, the runs of cells of one verdict (95 % Wilson intervals over "
        f"{study.starts} starts; ≥ x: every cell holds in at least x of its starts, ≤ x: in at "
        "most x):\n\n"
    )
    said = line_statements(study)
    header = ["slice", "line"] + [f"{short}" for short, _ in CLAIMS.values()]
    table = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    rows: dict = {}
    for name, other, value, claim, statements in said:
        rows.setdefault((name, other, value), {})[claim] = "; ".join(s.text for s in statements)
    for (name, other, value), per in rows.items():
        line = f"{other} = {_fmt(other, value)}"
        table.append(f"| {name} | {line} | " + " | ".join(per[c] for c in CLAIMS) + " |")
    reach = [s.text for s in reach_statements(study) if "every" not in s.text]
    tail = "\n\nHow far in D the pooled detection holds from the narrowest formation out:\n\n"
    tail += "\n".join(f"- {t}." for t in reach) if reach else "- at no line of the map."
    return head + "\n".join(table) + tail + "\n"


def all_statements(study: ValidityStudy) -> list[Statement]:
    """Every statement this module writes, for a test to hold against the intervals."""
    lined = [s for *_, said in line_statements(study) for s in said]
    return paper_statements(study) + count_statements(study) + lined + reach_statements(study)
