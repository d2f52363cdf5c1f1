"""More robots: the rear-arc formations and whether pooling more robots' data helps."""

import numpy as np
import pandas as pd
import pytest

from formation_lib import Scenario
from formation_lib.simulation import check_feasibility
from formation_lib.studies import robots


def test_rear_arc_formations():
    two = robots.rear_arc_formation(2)
    assert two.phi_deg == (-120.0, 120.0) and two.D == (0.325, 0.325)  # the paper's triangle
    for n in range(2, 7):
        f = robots.rear_arc_formation(n)
        xy = np.column_stack([np.cos(f.phi), np.sin(f.phi)]) * 0.325
        gaps = np.hypot(*np.diff(xy, axis=0).T)
        assert gaps.min() > 2 * 0.065  # neighbours' bodies do not overlap at their nodes
        assert np.all(np.abs(np.abs(f.phi_deg) - 180.0) <= 60.0 + 1e-9)  # leader within the beam fan
        assert check_feasibility(Scenario(formation=f)).feasible
    assert robots.fan_directions(6) == Scenario().sensors.directions_deg  # the paper's beams
    with pytest.raises(ValueError, match="n_robots must be a positive integer"):
        robots.rear_arc_formation(0)


def test_pooling_beats_each_robot_alone_at_every_n():
    """Headline: with 3 beams per robot the pooled detection error is under a third of each
    robot's own, at N = 2 and at N = 6 (measured: 0.27 and 0.03 of it)."""
    study = robots.robots_study(
        robots=(2, 6), modes=("separate", "cooperative"), sensors=((3, 0.30),), reps=4
    )
    med = study.runs.groupby(["mode", "n_robots"])["estimate_error"].median()
    for n in (2, 6):
        assert med["cooperative", n] < med["separate", n] / 3
    fig = robots.plot_robots(study, n_beams=3)
    assert len(fig.axes) == 2
    assert robots.robots_table(study).shape == (2, 2)


def test_leader_bearing_lies_inside_the_beam_fan():
    """From every node of the rear arc the leader is within +/-60 deg of the heading; the beams
    span +/-75 deg (the paper scenario's six and the study's fans alike)."""
    for n in robots.ROBOTS:
        bearings = np.abs(robots.leader_bearing_deg(robots.rear_arc_formation(n)))
        assert bearings.max() == pytest.approx(60.0, abs=1e-9)
    for beams in (3, 6, 12):
        assert np.abs(robots.fan_directions(beams)).max() == pytest.approx(75.0, abs=1e-12)
    assert np.abs(Scenario().sensors.directions_deg).max() == 75.0


def _fake_study():
    """A study's frame made by hand: two N, two beam counts at one range, every mode."""
    rows = []
    for n in (2, 4):
        for nb in (3, 6):
            for mode, err, est in (
                ("exact", 4e-4, 0.0),
                ("separate", 0.02 * nb, 0.01 * n * nb),
                ("cooperative", 1e-3 * nb, 1e-3 * nb),
            ):
                for rep in range(2):
                    rows.append(
                        dict(
                            n_robots=n,
                            n_beams=nb,
                            max_range=0.3,
                            mode=mode,
                            rep=rep,
                            error=err + 1e-4 * rep,
                            estimate_error=est,
                            mean_estimate_error=est,
                            first_detection=0.1,
                        )
                    )
    return robots.RobotsStudy(runs=pd.DataFrame(rows))


def test_table_leaves_out_what_carries_no_information():
    study = _fake_study()
    detection = robots.robots_table(study, "estimate_error")
    assert "exact" not in detection.columns.get_level_values("mode")  # 0 by definition
    assert detection.columns.names == ["mode", "n_beams"] and detection.attrs["fixed"] == {"max_range": 0.3}
    assert detection.shape == (2, 4)
    assert detection.loc[4, ("cooperative", 6)] == pytest.approx(6.0)  # [mm], the median
    formation = robots.robots_table(study, "error")
    assert list(formation["exact"].columns) == ["any"]  # no sensor set-up changes the exact run
    assert formation.loc[2, ("exact", "any")] == pytest.approx(0.45)
    assert formation.shape == (2, 5)
    with pytest.raises(ValueError, match="value must be one of"):
        robots.robots_table(study, "speed")


def test_figure_labels_stay_clear_of_the_title_and_each_other():
    import matplotlib.pyplot as plt

    fig = robots.plot_robots(_fake_study(), n_beams=3, max_range=0.3)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    title = fig._suptitle.get_window_extent(renderer)
    for k, ax in enumerate(fig.axes[:2]):
        label = ax.yaxis.label.get_window_extent(renderer)
        frame = ax.get_window_extent(renderer)
        assert not label.overlaps(title)
        assert not label.overlaps(ax.title.get_window_extent(renderer))
        assert frame.y0 <= label.y0 and label.y1 <= frame.y1  # no longer than its axes
        if k:
            assert not label.overlaps(fig.axes[0].get_tightbbox(renderer))
    plt.close(fig)


def test_robots_and_ranges_study_is_robots_study_run_for_run():
    base = Scenario(duration=2.0)
    both = robots.robots_and_ranges_study(robots=(2,), beams=(3, 6), ranges=(0.2, 0.3), reps=1, base=base)
    runs = both.runs.set_index(["n_robots", "n_beams", "max_range", "mode", "rep"]).sort_index()
    assert len(runs) == 2 * 3 + 2  # 3 and 6 beams at 0.30 m in three modes, 6 beams at 0.20 m in two
    assert set(runs.xs(0.2, level="max_range").index.get_level_values("mode")) == {"separate", "cooperative"}
    assert set(runs.xs(0.2, level="max_range").index.get_level_values("n_beams")) == {6}
    keys = ["n_robots", "n_beams", "max_range", "mode", "rep"]
    one = robots.robots_study(
        robots=(2,), modes=("separate", "cooperative"), sensors=((6, 0.2),), reps=1, base=base
    )
    one = one.runs.set_index(keys).sort_index()
    pd.testing.assert_frame_equal(runs.loc[one.index], one)  # the same runs, the same numbers
