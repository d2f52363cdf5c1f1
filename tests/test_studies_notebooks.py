"""The study notebooks (06 onwards) run top to bottom with the short-run switch.

Notebooks 01-05 are run by tests/test_notebooks.py.
"""

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
STUDIES = sorted(p for p in NOTEBOOKS.glob("*.ipynb") if re.match(r"(0[6-9]|[1-9]\d)_", p.name))
TIMEOUT = 120  # [s] per cell
#: Notebooks that write nothing at all to standard error (no progress bar either).
QUIET = ("11_obstacle_detection", "12_avoidance_in_formation")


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
    ):
        assert f"{stem}.ipynb" in names


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_notebook_is_committed_clean(path):
    book = nbformat.read(path, as_version=4)
    for cell in book.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "commit notebooks without outputs"
            assert "sys.path" not in cell.source, "import the installed package"


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_notebook_runs(path, monkeypatch):
    monkeypatch.setenv("FORMATION_LAB_SHORT", "1")
    book = nbformat.read(path, as_version=4)
    client = NotebookClient(
        book, timeout=TIMEOUT, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}
    )
    client.execute()
    outputs = [o for c in book.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert not [
        o for o in outputs if o.get("name") == "stderr" and "Warning" in o.get("text", "")
    ]  # no warning
    if path.stem in QUIET:
        assert not [o.get("text", "") for o in outputs if o.get("name") == "stderr"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert images, "the notebook shows its figures"
