"""The study notebooks (06 onwards): each study has one, committed clean.

They run top to bottom, with the short-run switch, in the book's build (tests/test_book.py),
which checks their figures and that they do not warn.
"""

import re
from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
STUDIES = sorted(p for p in NOTEBOOKS.glob("*.ipynb") if re.match(r"(0[6-9]|[1-9]\d)_", p.name))


def test_every_study_has_a_notebook():
    names = [p.name for p in STUDIES]
    for stem in (
        "06_monte_carlo",
        "07_noise_and_outliers",
        "08_enclosing_methods",
        "09_more_robots",
        "10_validity_map",
        "11_obstacle_detection",
        "12_avoidance_in_formation",
        "13_real_information",
        "14_irsim",
    ):
        assert f"{stem}.ipynb" in names


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_notebook_is_committed_clean(path):
    book = nbformat.read(path, as_version=4)
    for cell in book.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "commit notebooks without outputs"
            assert "sys.path" not in cell.source, "import the installed package"
