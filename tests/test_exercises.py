"""Each exercise's check tells its plausible wrong methods apart (tests/exercise_cases.py): the
solution block replaced by a wrong method fails the check with an AssertionError, whose
message is a hint that shows no number of the right answer. The notebooks run in this process
up to each exercise, with ``FORMATION_LAB_SHORT=1`` as in tests/test_notebooks.py."""

import contextlib
import io
import re
from pathlib import Path

import matplotlib.pyplot as plt
import nbformat
import numpy as np
import pytest
from exercise_cases import WRONG, fill

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
CHAPTERS = sorted({label.split(".")[0] for label in WRONG}, key=int)


def _run(source, namespace):
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(source, "<cell>", "exec"), namespace)


def _numbers(value):
    """The ways a right answer's numbers could be printed in a message."""
    try:
        values = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    except (TypeError, ValueError):
        return set()
    texts = {f"{v:.4f}" for v in values} | {f"{v:.3g}" for v in values}
    return {t for t in texts if len(re.sub(r"\D|^0\.0*", "", t.lstrip("-"))) >= 3}  # three digits or more


@pytest.mark.parametrize("chapter", CHAPTERS)
def test_every_wrong_method_fails_its_check_with_a_hint(chapter, monkeypatch):
    monkeypatch.setenv("FORMATION_LAB_SHORT", "1")
    monkeypatch.chdir(NOTEBOOKS)
    (path,) = NOTEBOOKS.glob(f"{int(chapter):02d}_*.ipynb")
    cells = nbformat.read(path, as_version=4).cells
    namespace = {"__name__": "__main__"}
    heading = None
    try:
        for index, cell in enumerate(cells):
            tags = cell.metadata.get("tags", [])
            if cell.cell_type == "markdown" and cell.source.startswith("### Exercise"):
                heading = re.match(r"### Exercise (\d+\.\d+)", cell.source).group(1)
            if cell.cell_type != "code" or "check" in tags:
                continue
            if "solution" not in tags:
                _run(cell.source, namespace)
                continue
            check = cells[index + 1].source
            right = dict(namespace)
            _run(cell.source, right)
            _run(check, dict(right))  # the solution passes
            shown = set()
            for name, value in right.items():
                if name not in namespace and not name.startswith("_"):
                    shown |= _numbers(value)
            for method, block in WRONG.get(heading, {}).items():
                wrong = dict(namespace)
                with pytest.raises(AssertionError) as failed:
                    _run(fill(cell.source, block), wrong)
                    _run(check, wrong)
                message = str(failed.value)
                assert message, f"Exercise {heading}, {method}: the check fails without a hint"
                assert not [n for n in shown if n in message], f"Exercise {heading}, {method}: {message}"
            namespace = right
    finally:
        plt.close("all")
