"""The validity map: the pipeline, its paired draws, its bad input, and two robust facts of the map."""

import math

import numpy as np
import pytest

from formation_lib import Scenario, check_feasibility, simulate
from formation_lib.claims import C3_BOUND
from formation_lib.parameters import MODES
from formation_lib.studies import SerialExecutor, validity

FRACTIONS = list(validity.CLAIMS)


@pytest.fixture(scope="module")
def short_study():
    slices = (
        validity.Slice(x="phi", x_values=(90.0, 120.0), y="D", y_values=(5.0,)),
        validity.Slice(x="layout", x_values=("front fan", "ring"), y="turn_rate", y_values=(0.2, 1.2)),
    )
    return validity.validity_study(slices, starts=2, base=Scenario(duration=2.0), executor=SerialExecutor())


def test_pipeline_at_short_size(short_study):
    cells = short_study.cells
    assert len(cells) == 2 + 4
    for column in ("slice", *validity.AXES, "paper", "feasible", "excess", "starts", *FRACTIONS):
        assert column in cells.columns
    for mode in MODES:
        assert f"error_{mode}" in cells.columns
    assert ((cells[FRACTIONS] >= 0.0) & (cells[FRACTIONS] <= 1.0)).all().all()
    assert (cells["starts"] == 2).all()
    assert cells.groupby("slice")["paper"].sum().tolist() == [1, 1]  # the paper's cell in each slice
    assert len(short_study.runs) == len(cells) * 2
    # the fractions are the means of the per-start claims
    mean = short_study.runs.groupby(["slice", "layout", "turn_rate", "D", "phi"])[FRACTIONS].mean()
    key = cells.set_index(["slice", "layout", "turn_rate", "D", "phi"])[FRACTIONS]
    assert np.allclose(mean.loc[key.index].to_numpy(), key.to_numpy())
    table = validity.validity_table(short_study)
    assert list(table.columns[:3]) == ["cell", "feasible", "starts"]
    assert table["cell"].str.endswith("(paper)").sum() == 2
    fig = validity.plot_validity(short_study)
    assert len(fig.axes) == 2 * 4 + 1  # a panel per slice and claim, and the colour bar


def test_infeasible_cells_are_flagged_not_dropped():
    """At the paper's D the outer node of a 1.2 rad/s turn needs more than v_max; 0.2 rad/s does not."""
    assert not check_feasibility(validity.Point(turn_rate=1.2).scenario()).feasible
    assert check_feasibility(validity.PAPER.scenario()).feasible


def test_the_same_draws_in_every_mode_and_every_cell():
    runs = validity.cell_scenarios(validity.Point(D=3.0, phi=60.0), starts=4)
    assert sorted(runs) == sorted(MODES)
    for k in range(4):
        first = runs["exact"][k]
        for mode in MODES:
            assert runs[mode][k].mode == mode
            assert runs[mode][k].replace(mode="exact") == first  # they differ only in the mode
    other = validity.cell_scenarios(validity.Point(layout="ring", turn_rate=0.8), starts=4)["exact"]
    assert [s.initial_guess for s in other] == [s.initial_guess for s in runs["exact"]]  # common draws
    assert len({s.initial_poses for s in runs["exact"]}) == 4  # and different starts within a cell


def test_the_paper_point_is_the_paper_scenario():
    assert validity.PAPER.scenario() == Scenario()
    assert validity.leader_profile(0.2) == Scenario().leader.profile
    t = np.linspace(0.0, 30.0, 300_001)
    for rate in validity.TURN_RATES:
        _, omega = validity.leader_profile(rate).commands(t)
        turned = np.sum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))
        assert turned == pytest.approx(0.0 if rate == 0 else math.pi / 2, abs=1e-6)  # a 90-deg turn


def test_exact_runs_do_not_read_the_beams():
    """The study runs an exact-mode start once for every layout and range: check that it may."""
    a = validity.cell_scenarios(validity.PAPER, starts=1, base=Scenario(duration=3.0))["exact"][0]
    b = validity.cell_scenarios(
        validity.Point(layout="narrow fan", max_range=0.2), starts=1, base=Scenario(duration=3.0)
    )["exact"][0]
    assert a.sensors != b.sensors
    ra, rb = simulate(a), simulate(b)
    assert np.array_equal(ra.pose, rb.pose) and np.array_equal(ra.d_S, rb.d_S)


def test_bad_input_is_named(short_study):
    with pytest.raises(ValueError, match="D must be > 0"):
        validity.Point(D=0.0)
    with pytest.raises(ValueError, match=r"phi must be in \(0, 180\)"):
        validity.Point(phi=180.0)
    with pytest.raises(ValueError, match="layout must be one of"):
        validity.Point(layout="star")
    with pytest.raises(ValueError, match="max_range must be > 0"):
        validity.Point(max_range=-0.1)
    with pytest.raises(ValueError, match="turn_rate must be in"):
        validity.leader_profile(2.0)
    with pytest.raises(ValueError, match="x must be one of"):
        validity.Slice(x="speed", x_values=(1.0,), y="D", y_values=(5.0,))
    with pytest.raises(ValueError, match="x and y must be different axes"):
        validity.Slice(x="D", x_values=(3.0,), y="D", y_values=(5.0,))
    with pytest.raises(ValueError, match="y_values: D must be > 0"):
        validity.Slice(x="phi", x_values=(90.0,), y="D", y_values=(5.0, -1.0))
    with pytest.raises(ValueError, match="x_values must be a non-empty sequence"):
        validity.Slice(x="phi", x_values=(), y="D", y_values=(5.0,))
    with pytest.raises(ValueError, match="starts must be an integer >= 1"):
        validity.validity_study(starts=0)
    with pytest.raises(ValueError, match="slices must be a non-empty sequence"):
        validity.validity_study(slices=())
    with pytest.raises(ValueError, match=r"slices\[0\] must be a Slice"):
        validity.validity_study(slices=("D x phi",))
    with pytest.raises(ValueError, match="base must be a Scenario"):
        validity.validity_study(base={"duration": 2.0})
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        validity.validity_study(seed=-1)
    with pytest.raises(ValueError, match="study must be a ValidityStudy"):
        validity.plot_validity(short_study.cells)
    with pytest.raises(ValueError, match=r"axes must have shape \(2, 4\)"):
        validity.plot_validity(short_study, axes=np.empty((1, 4), dtype=object))


@pytest.fixture(scope="module")
def reach_study():
    """The paper's cell and the widest formation, at the paper's range and at 0.20 m."""
    sub = validity.Slice(x="D", x_values=(5.0, 8.0), y="max_range", y_values=(0.20, 0.30))
    return validity.validity_study((sub,), starts=validity.STARTS)


def cell(study, D, max_range):
    c = study.cells
    return c[(c["D"] == D) & np.isclose(c["max_range"], max_range)].iloc[0]


def test_at_the_paper_cell_the_claims_hold_in_most_starts(reach_study):
    """Measured with 20 starts: C1 1.00, C2 (worse robot) 0.95, C3 0.95."""
    paper = cell(reach_study, 5.0, 0.30)
    assert paper["paper"]
    assert paper["c1"] >= 0.95
    assert paper["c2_worse"] >= 0.8
    assert paper["c3"] >= 0.8


def test_cooperative_detection_fails_when_the_leader_is_out_of_reach(reach_study):
    """At D = 8 R_R the leader's nearest corner is 0.37 m from a robot's rim at its node, beyond
    the beams: measured C3 0.05 and a median pooled error over 4 cm, at 0.20 m and at 0.30 m."""
    for max_range in (0.20, 0.30):
        far = cell(reach_study, 8.0, max_range)
        assert far["c3"] <= 0.25
        assert far["error_cooperative"] > 2 * C3_BOUND
        assert far["c1"] >= 0.95  # the exact leader still brings the robots to their nodes
