"""More robots: the rear-arc formations and whether pooling more robots' data helps."""

import numpy as np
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
    """Headline: with 3 beams per robot the pooled detection error is under a quarter of each
    robot's own, at N = 2 and at N = 6 (measured: a ninth and a fortieth)."""
    study = robots.robots_study(robots=(2, 6), modes=("separate", "cooperative"), beams=(3,), reps=4)
    med = study.runs.groupby(["mode", "n_robots"])["estimate_error"].median()
    for n in (2, 6):
        assert med["cooperative", n] < 0.25 * med["separate", n]
    fig = robots.plot_robots(study, n_beams=3)
    assert len(fig.axes) == 2
    assert robots.robots_table(study).shape == (2, 2)
