"""The notebooks: stored clean, and run top to bottom in a fresh kernel.

Every notebook runs top to bottom in the book's build (``tests/test_book.py``), with
``FORMATION_LAB_SHORT=1``, which shortens their simulations (the notebooks take their sizes
from ``formation_lib.studies.figures``); there a run fails on any error and on a warning.
Here notebook 05 runs once more in a kernel of its own and then gets its sliders moved from
code in that kernel, as a reader would with the mouse. No notebook reads the environment
itself, and no cell the book shows holds the words of that machinery.

The helpers the notebooks display (the heuristic taken apart, the leader's frame) are tested
here too.
"""

import re
from pathlib import Path

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

from formation_lib import heuristic_ellipse, scenarios, simulate
from formation_lib.view.heuristic_steps import heuristic_steps
from formation_lib.view.leader_frame import range_points, to_leader_frame

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
RUN = sorted(NOTEBOOKS.glob("0[1-5]_*.ipynb"))
TIMEOUT = 300  # [s] per cell: generous for a shared machine; a short run takes a few seconds

#: Run in the kernel of notebook 05 after its last cell: move two sliders and the mode from
#: code, as a reader would with the mouse, and check that the plotted data changed.
SLIDER_CHECK = """
import numpy as np
png = explorer.image.value
path = explorer.trajectory.robot_paths[0].get_xydata().copy()
errors = explorer.errors.distance_lines[0].get_ydata().copy()
explorer.controls["sigma"].value = 0.1
explorer.controls["phi1"].value = -90.0
explorer.controls["mode"].value = "separate"
assert explorer.values["sigma"] == 0.1 and explorer.values["phi1"] == -90.0
assert explorer.result.scenario.mode == "separate"
assert explorer.result.scenario.formation.phi_deg[0] == -90.0
assert not np.array_equal(path, explorer.trajectory.robot_paths[0].get_xydata())
assert not np.array_equal(errors, explorer.errors.distance_lines[0].get_ydata())
assert explorer.image.value != png
print("sliders ok")
"""


def test_the_five_notebooks_are_there():
    names = [p.stem for p in RUN]
    assert names == [
        "01_setpoint_derivation",
        "02_formation_exact",
        "03_ellipse_heuristic",
        "04_separate_vs_cooperative",
        "05_interactive",
    ]


@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.name)
def test_notebook_is_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"cell {i} has outputs"
            assert cell.execution_count is None, f"cell {i} has an execution count"
    assert "widgets" not in nb.metadata, "widget state is stored"


#: Words of the test harness and of the library's machinery that the book must not show: the
#: variable that asks for the short sizes, a flag read from it, the executor classes, talk of
#: the test suite. A notebook takes its sizes from ``formation_lib.studies.figures``
#: (``run_sizes``, ``short_run``, ``sweep_executor``), in cells the book hides (``remove-cell``).
DEVELOPER_WORDS = re.compile(r"\bSHORT\b|Executor|under test|test suite|the suite|test harness")
#: What no cell holds, hidden or not: the notebooks do not read the environment themselves.
ENVIRONMENT = re.compile(r"FORMATION_LAB_SHORT|os\.environ|getenv")


@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.name)
def test_the_book_shows_no_developer_words(path):
    nb = nbformat.read(path, as_version=4)
    for i, cell in enumerate(nb.cells):
        shown = "remove-cell" not in cell.metadata.get("tags", [])
        for line in cell.source.splitlines():
            assert not ENVIRONMENT.search(line), f"cell {i} reads the environment: {line.strip()!r}"
            assert not (shown and DEVELOPER_WORDS.search(line)), f"cell {i}: {line.strip()!r}"


def test_the_notebooks_sizes_come_from_the_library(monkeypatch):
    from formation_lib.studies import SerialExecutor
    from formation_lib.studies.figures import SHORT_ENV, StudySizes, run_sizes, sweep_executor

    monkeypatch.setenv(SHORT_ENV, "1")
    assert run_sizes() == StudySizes.short() and isinstance(sweep_executor(), SerialExecutor)
    for value in ("0", ""):
        monkeypatch.setenv(SHORT_ENV, value)
        assert run_sizes() == StudySizes() and sweep_executor() is None
    monkeypatch.delenv(SHORT_ENV)
    assert run_sizes() == StudySizes() and sweep_executor() is None


def _stderr(nb) -> list[str]:
    return [
        out.text
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.outputs
        if out.output_type == "stream" and out.name == "stderr"
    ]


def test_the_sliders_of_notebook_05_move_in_its_kernel(monkeypatch):
    monkeypatch.setenv("FORMATION_LAB_SHORT", "1")  # the kernel inherits the environment
    nb = nbformat.read(NOTEBOOKS / "05_interactive.ipynb", as_version=4)
    client = NotebookClient(
        nb, timeout=TIMEOUT, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}
    )
    with client.setup_kernel():
        for index, cell in enumerate(nb.cells):
            client.execute_cell(cell, index)  # raises CellExecutionError on an error
        check = nbformat.v4.new_code_cell(SLIDER_CHECK)
        nb.cells.append(check)
        client.execute_cell(check, len(nb.cells) - 1)
        assert "sliders ok" in "".join(o.get("text", "") for o in check.outputs)
    assert _stderr(nb) == []


# -- helpers behind notebook 03 ---------------------------------------------------------------


@pytest.fixture(scope="module")
def approach():
    return simulate(scenarios.paper("cooperative", duration=4.0))


def test_range_points_lie_on_the_leaders_body(approach):
    pts = range_points(approach, np.arange(0, 400, 2))
    h = 0.5 * approach.scenario.leader.side
    assert len(pts) > 50
    assert np.all(np.abs(pts) <= h + 1e-9)  # inside the square of side l
    assert np.allclose(np.abs(pts).max(axis=1), h, atol=1e-9)  # on its boundary
    own = range_points(approach, np.arange(0, 400, 2), robots=[0])
    assert 0 < len(own) < len(pts)
    with pytest.raises(ValueError, match="samples must be sample indices"):
        range_points(approach, [len(approach.t)])
    with pytest.raises(ValueError, match="robots must be indices"):
        range_points(approach, [0], robots=[2])


def test_leader_frame_puts_the_nodes_at_their_eq1_place(approach):
    sc = approach.scenario
    nodes = to_leader_frame(approach.target, approach.leader)
    want = np.asarray(sc.formation.D)[:, None] * np.stack(
        [np.cos(sc.formation.phi), np.sin(sc.formation.phi)], -1
    )
    assert np.allclose(nodes, want[None], atol=1e-12)


@pytest.mark.parametrize("seed", range(20))
def test_heuristic_steps_are_the_detectors_steps(seed):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(int(rng.integers(3, 60)), 2)) * rng.uniform(0.01, 1.0, 2)
    steps = heuristic_steps(pts)
    e = heuristic_ellipse(pts)
    assert steps.ellipse == e  # the same ellipse as the detector's
    assert np.allclose(steps.center, e.center, atol=1e-12)
    # eq. (22): a and b are a1 and a2 in order
    assert np.isclose(max(steps.a1, steps.a2), e.a, rtol=1e-9) and np.isclose(
        min(steps.a1, steps.a2), e.b, rtol=1e-9
    )
    # eq. (21): the pair lies on the x' axis at +-a1, every point within the ellipse of a1, a2
    i, j = steps.pair
    assert np.allclose(steps.rotated[[i, j]], [[-steps.a1, 0.0], [steps.a1, 0.0]], atol=1e-12)
    x, y = steps.rotated.T
    assert np.all((x / steps.a1) ** 2 + (y / steps.a2) ** 2 <= 1.0 + 1e-9)
    assert np.nanmax(steps.b) == steps.a2


def test_heuristic_steps_of_the_square_leader(approach):
    pts = range_points(approach, np.arange(0, 400, 2))
    steps = heuristic_steps(pts)
    assert steps.ellipse.contains(pts).all()
    h = 0.5 * approach.scenario.leader.side
    assert steps.d_max <= 2 * np.sqrt(2) * h + 1e-12  # no pair is farther apart than the diagonal
