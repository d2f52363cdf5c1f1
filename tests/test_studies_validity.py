"""The validity map: the pipeline, its paired draws, its intervals and statements, its cache, its
bad input, and two robust facts of the map."""

import math

import numpy as np
import pandas as pd
import pytest

from formation_lib import Scenario, check_feasibility, simulate
from formation_lib.claims import C3_BOUND
from formation_lib.intervals import wilson
from formation_lib.parameters import MODES
from formation_lib.studies import SerialExecutor, validity, validity_regions
from formation_lib.studies.figures import make_study_figures
from formation_lib.studies.sweep import keyed_store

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
    for claim in FRACTIONS:  # each fraction with its Wilson interval
        lo, hi = wilson(np.round(cells[claim] * cells["starts"]).to_numpy(), cells["starts"].to_numpy())
        assert np.array_equal(cells[f"{claim}_lo"], lo) and np.array_equal(cells[f"{claim}_hi"], hi)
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
    first = cells.iloc[0]
    assert table["C1"].iloc[0] == validity.interval_text(first["c1"], first["c1_lo"], first["c1_hi"])
    fig = validity.plot_validity(short_study)
    assert len(fig.axes) == 2 * 4 + 1  # a panel per slice and claim, and the colour bar
    fig = validity.plot_validity_intervals(short_study)
    assert len(fig.axes) == 1 * 4  # the one slice that varies D: a panel per claim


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


#: Starts of the two robust facts: enough for cells whose intervals lie clear of MOST, in the
#: test's time.
REACH_STARTS = 20


@pytest.fixture(scope="module")
def reach_study():
    """The paper's cell and the widest formation, at the paper's range and at 0.20 m."""
    sub = validity.Slice(x="D", x_values=(5.0, 8.0), y="max_range", y_values=(0.20, 0.30))
    return validity.validity_study((sub,), starts=REACH_STARTS)


def cell(study, D, max_range):
    c = study.cells
    return c[(c["D"] == D) & np.isclose(c["max_range"], max_range)].iloc[0]


def test_at_the_paper_cell_c1_c2_worse_and_c3_hold_for_most_starts(reach_study):
    """With 95 % confidence: each interval lies above MOST (C2 for both robots is not asked)."""
    paper = cell(reach_study, 5.0, 0.30)
    assert paper["paper"]
    for claim in ("c1", "c2_worse", "c3"):
        assert validity.verdict(paper[f"{claim}_lo"], paper[f"{claim}_hi"]) == "holds", claim


def test_cooperative_detection_fails_when_the_leader_is_out_of_reach(reach_study):
    """At D = 8 R_R the leader's nearest corner is 0.37 m from a robot's rim at its node, beyond
    the beams: C3 fails for most starts (its interval below MOST) and the median pooled error is
    over twice C3's bound, at 0.20 m and at 0.30 m."""
    for max_range in (0.20, 0.30):
        far = cell(reach_study, 8.0, max_range)
        assert validity.verdict(far["c3_lo"], far["c3_hi"]) == "fails"
        assert far["error_cooperative"] > 2 * C3_BOUND
        assert validity.verdict(far["c1_lo"], far["c1_hi"]) == "holds"  # the exact leader still brings them


# -- the statements, the intervals and the cache ---------------------------------------------------

SMALL = (
    validity.Slice(x="phi", x_values=(90.0, 120.0), y="D", y_values=(4.0, 5.0, 8.0)),
    validity.Slice(x="D", x_values=(5.0, 8.0), y="max_range", y_values=(0.20, 0.30)),
)


def small_study(**kw):
    return validity.validity_study(
        SMALL, starts=6, base=Scenario(duration=4.0), executor=SerialExecutor(), **kw
    )


@pytest.fixture(scope="module")
def small():
    return small_study()


def _holds_against_intervals(study, statement):
    c = study.cells.loc[list(statement.cells)]
    assert statement.cells and statement.claim in validity.CLAIMS
    assert (
        validity_regions.verdicts(study).loc[list(statement.cells), statement.claim] == statement.verdict
    ).all()
    lo, hi = c[f"{statement.claim}_lo"], c[f"{statement.claim}_hi"]
    if statement.verdict == "holds":
        assert (lo > validity.MOST).all() and (lo >= statement.bound).all()
        assert statement.bound > lo.min() - 0.01  # the bound printed is the least lower end, rounded down
        assert f"{statement.bound:.2f}" in statement.text
    elif statement.verdict == "fails":
        assert (hi < validity.MOST).all() and (hi <= statement.bound).all()
        assert statement.bound < hi.max() + 0.01
        assert f"{statement.bound:.2f}" in statement.text
    else:
        assert ((lo <= validity.MOST) & (hi >= validity.MOST)).all() and math.isnan(statement.bound)


def test_every_statement_lies_inside_the_intervals_it_was_computed_from(small):
    said = validity_regions.all_statements(small)
    assert said
    for statement in said:
        _holds_against_intervals(small, statement)
    summary, regions = validity_regions.summary_markdown(small), validity_regions.regions_markdown(small)
    for statement in validity_regions.paper_statements(small):
        assert statement.text in summary
    for *_, line in validity_regions.line_statements(small):
        for statement in line:
            assert statement.text in regions
    assert "| claim | holds for most starts | fails | undecided |" in summary  # a table, for the book


def _made_up(fractions, starts=60):
    """A ValidityStudy of one D x phi slice whose C3 fractions are ``fractions[phi][D]``."""
    s = validity.Slice(x="phi", x_values=(90.0, 120.0), y="D", y_values=(3.0, 5.0, 8.0))
    rows = []
    for p in s.points():
        row = {"slice": s.name, **{a: getattr(p, a) for a in validity.AXES}, "paper": p == validity.PAPER}
        row |= {"feasible": True, "excess": 0.0, "starts": starts}
        for claim in validity.CLAIMS:
            held = round(fractions[p.phi][p.D] * starts) if claim == "c3" else starts
            lo, hi = wilson(held, starts)
            row |= {claim: held / starts, f"{claim}_lo": lo, f"{claim}_hi": hi}
        rows.append(row | {f"error_{m}": 0.0 for m in MODES})
    return validity.ValidityStudy(
        cells=pd.DataFrame(rows), runs=pd.DataFrame(), slices=(s,), starts=starts, seed=0
    )


def test_a_reach_statement_says_how_far_the_claim_holds_on_every_line():
    study = _made_up({90.0: {3.0: 1.0, 5.0: 0.9, 8.0: 0.1}, 120.0: {3.0: 0.95, 5.0: 0.5, 8.0: 0.0}})
    said = validity_regions.reach_statements(study)
    every = [s for s in said if "every" in s.text]
    assert len(every) == 1 and "D ≤ 3 R_R" in every[0].text  # at Phi = 120 deg, D = 5 is undecided
    assert every[0].bound == math.floor(100 * wilson(57, 60)[0]) / 100  # the least of the two lower ends
    per_line = {s.text.split(":")[0]: s for s in said if "every" not in s.text}
    assert "D ≤ 5 R_R" in per_line["C3 at Phi = 90°"].text
    regions = validity_regions.regions_markdown(study)
    assert "8 R_R: fails (≤ " in regions and "5 R_R: undecided" in regions
    for statement in validity_regions.all_statements(study):
        _holds_against_intervals(study, statement)


def test_the_cached_path_gives_the_fresh_table(small, tmp_path):
    cached = small_study(store=tmp_path)
    (folder,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert folder.name.startswith("validity-")
    stamps = {p.name: p.stat().st_mtime_ns for p in folder.iterdir()}
    again = small_study(store=tmp_path)  # read back: no batch written again
    assert {p.name: p.stat().st_mtime_ns for p in folder.iterdir()} == stamps
    for study in (cached, again):
        pd.testing.assert_frame_equal(validity.validity_table(study), validity.validity_table(small))
        pd.testing.assert_frame_equal(study.cells, small.cells)
    other = validity.validity_study(
        SMALL[1:], starts=2, base=Scenario(duration=2.0), executor=SerialExecutor(), store=tmp_path
    )  # other runs: a store of their own, the stale one removed
    assert len(other.cells) == 4
    assert [p.name for p in tmp_path.iterdir() if p.is_dir()] != [folder.name]
    assert not folder.exists()


def test_the_out_of_reach_runs_cover_the_seeds_they_name():
    frame = validity.out_of_reach(seeds=(0, 1), base=Scenario(duration=3.0), executor=SerialExecutor())
    assert list(frame.index) == [0, 1]
    assert {"exact 1", "separate 2", "cooperative 1"} <= set(frame.columns)
    text, table = validity.out_of_reach_table(frame)
    assert "over seeds 0–1" in text and f"D = {validity.FAR_D:g} R_R" in text
    worse = 1000.0 * frame[["separate 1", "separate 2"]].max(axis=1)
    assert f"{worse.min():.0f}–{worse.max():.0f} mm with separate detection" in text
    assert np.allclose(table["separate 1 [mm]"], 1000.0 * frame["separate 1"])


def test_bad_input_of_the_statements_and_the_cache_is_named(tmp_path):
    with pytest.raises(ValueError, match="seeds must be a non-empty sequence"):
        validity.out_of_reach(seeds=())
    with pytest.raises(ValueError, match=r"seeds\[1\] must be an integer >= 0"):
        validity.out_of_reach(seeds=(0, -1))
    with pytest.raises(ValueError, match="prefix must be letters"):
        keyed_store(tmp_path, [Scenario()], prefix="../x")
    with pytest.raises(ValueError, match="study must be a ValidityStudy"):
        validity_regions.summary_markdown(None)
    with pytest.raises(ValueError, match="claim must be one of"):
        validity_regions.reach_statements(
            _made_up({90.0: dict.fromkeys((3.0, 5.0, 8.0), 1.0), 120.0: dict.fromkeys((3.0, 5.0, 8.0), 1.0)}),
            claim="c4",
        )
    with pytest.raises(ValueError, match="only must be one of"):
        make_study_figures(tmp_path, only="montecarlo ")


def test_the_study_runs_alone_from_the_command_line(tmp_path, capsys):
    """``--only validity``: its outputs only, the statements among them, the runs cached."""
    from formation_lib.studies.__main__ import main

    out, data = tmp_path / "figures", tmp_path / "data"
    assert main(["figures", "--only", "validity", "--short", "--out", str(out), "--data", str(data)]) == 0
    written = sorted(p.name for p in data.glob("*.md"))
    assert written == [f"study_validity{s}.md" for s in ("", "_far", "_regions", "_summary")]
    assert {p.stem for p in out.glob("*.png")} == {"study_validity", "study_validity_intervals"}
    assert [p.name.split("-")[0] for p in (data / "cache").iterdir()] == ["validity"]
    assert main(["figures", "--only", "montecarlo", "--out", str(out)]) == 2
    assert "only must be one of" in capsys.readouterr().err
