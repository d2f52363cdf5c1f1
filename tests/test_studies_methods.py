"""Enclosing methods side by side: the same data, the square and the elongated leader."""

import numpy as np
import pytest

from formation_lib import Scenario
from formation_lib.studies import methods


@pytest.fixture(scope="module")
def comparison():
    return methods.compare_methods(times=(2.0, 5.0, 10.0, 15.0), timing_calls=1)


def test_every_method_sees_the_same_data(comparison):
    s = comparison.scores
    per_snapshot = s.groupby(["body", "source", "t"])
    assert (per_snapshot["method"].nunique() == len(methods.METHODS)).all()
    assert (per_snapshot["n_points"].nunique() == 1).all()
    # the data lie on the bodies' outlines, in the leader's frame
    for (body, _, _), pts in comparison.data.items():
        hx, hy = np.asarray(methods.BODIES[body]) / 2
        on_x = np.isclose(np.abs(pts[:, 0]), hx, atol=1e-9) & (np.abs(pts[:, 1]) <= hy + 1e-9)
        on_y = np.isclose(np.abs(pts[:, 1]), hy, atol=1e-9) & (np.abs(pts[:, 0]) <= hx + 1e-9)
        assert (on_x | on_y).all()


def test_enclosure_and_minimality(comparison):
    s = comparison.scores
    for m in ("heuristic", "mvee", "circle"):
        assert s.loc[s["method"] == m, "encloses"].all(), m
    assert not s.loc[s["method"] == "pca", "encloses"].all()  # a description of spread, not a bound
    assert (s["area_ratio"][s["encloses"]] >= 1 - 1e-6).all()  # nothing that encloses beats the MVEE


def test_an_ellipse_fits_the_elongated_leader_a_circle_does_not(comparison):
    """Headline (the paper's reason for ellipses, section IV): on the elongated body the circle
    is at least twice the minimum-volume ellipse, on the square far less; and the paper's
    heuristic, which takes the farthest pair (the diagonal), behaves like the circle."""
    t = methods.method_table(comparison)
    assert t.loc[("rectangle", "circle"), "area / MVEE, median"] > 2.0
    assert t.loc[("square", "circle"), "area / MVEE, median"] < 1.5
    assert t.loc[("rectangle", "heuristic"), "area / MVEE, median"] > 2.0


def test_figures(comparison):
    fig = methods.plot_snapshot(comparison, "rectangle", "pooled")
    assert "rectangle" in fig.axes[0].get_title()
    fig = methods.plot_method_scores(comparison)
    assert len(fig.axes) == 2
    with pytest.raises(ValueError, match="body and source must name a snapshot"):
        methods.plot_snapshot(comparison, "circle", "pooled")


def test_methods_in_the_loop():
    frame = methods.methods_in_simulation(
        methods=("heuristic", "circle"), modes=("cooperative",), base=Scenario(duration=4.0)
    )
    assert list(frame["method"]) == ["heuristic", "circle"]
    assert (frame["estimate_error"] < 0.05).all()
