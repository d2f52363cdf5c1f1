"""Enclosing methods side by side: the same data, the square and the elongated leader."""

import numpy as np
import pandas as pd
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


def test_the_reproducible_table_is_the_table_without_its_timing(comparison):
    """``make figures`` tracks the table without the time per call, a measurement of the machine."""
    full = methods.method_table(comparison)
    tracked = methods.method_table(comparison, timing=False)
    assert methods.TIME_COLUMN in full and methods.TIME_COLUMN not in tracked
    pd.testing.assert_frame_equal(tracked, full.drop(columns=methods.TIME_COLUMN))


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


def _overlaps(boxes) -> list:
    return [
        (i, j) for i in range(len(boxes)) for j in range(i + 1, len(boxes)) if boxes[i].overlaps(boxes[j])
    ]


def _tick_label_boxes(axis, renderer):
    """Window boxes of the tick labels drawn (ticks inside the view), in order."""
    lo, hi = sorted(axis.get_view_interval())
    return [
        label.get_window_extent(renderer)
        for loc, label in zip(axis.get_majorticklocs(), axis.get_majorticklabels())
        if lo <= loc <= hi and label.get_text()
    ]


def test_outline_distance_and_coinciding():
    e = (0.01, -0.02, 0.05, 0.03, 0.4)
    assert methods.outline_distance(e, e) == 0.0
    moved = (0.01 + 0.002, -0.02, 0.05, 0.03, 0.4)
    assert abs(methods.outline_distance(e, moved) - 0.002) < 1e-12  # a shift moves every outline point
    # a circle has no orientation: its angle does not matter
    assert methods.outline_distance((0, 0, 0.05, 0.05, 0.0), (0, 0, 0.05, 0.05, 1.0)) < 1e-12
    tol = methods.COINCIDE_TOL
    near = (0.01 + 0.5 * tol, -0.02, 0.05, 0.03, 0.4)
    far = (0.01 + 3 * tol, -0.02, 0.05, 0.03, 0.4)
    groups = methods.coinciding({"a": e, "b": far, "c": near, "d": (np.nan,) * 5})
    assert groups == [["a", "c"], ["b"], ["d"]]
    with pytest.raises(ValueError, match="tol"):
        methods.coinciding({"a": e}, tol=-1.0)


@pytest.mark.parametrize("snapshot", [("square", "robot 1", 10.0), ("rectangle", "pooled", 15.0)])
def test_snapshot_shows_every_ellipse(comparison, snapshot):
    """Every method is named once in the legend; ellipses drawn apart are farther apart than the
    tolerance, those that coincide share one entry that says so (the heuristic and the circle
    lie within 1 mm of each other on these snapshots, the paper's heuristic being a circle
    whenever the farthest pair spans the data)."""
    import matplotlib.pyplot as plt

    body, source, t = snapshot
    fig, ax = plt.subplots(figsize=(4.8, 4.4), layout="constrained")
    methods.plot_snapshot(comparison, body, source, t, ax=ax)
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    entries = []  # the methods named by each legend entry of an ellipse
    for label in labels:
        names = label.split(" (")[0].split(" = ")
        if all(n in methods.METHODS for n in names):
            assert (len(names) > 1) == ("coincide within" in label), label
            entries.append(names)
    assert sorted(n for names in entries for n in names) == sorted(methods.METHODS)  # each once
    fits = {k[3]: v for k, v in comparison.ellipses.items() if k[:3] == (body, source, t)}
    for i, a in enumerate(entries):
        assert max(methods.outline_distance(fits[p], fits[q]) for p in a for q in a) <= methods.COINCIDE_TOL
        for b in entries[i + 1 :]:
            assert (
                min(methods.outline_distance(fits[p], fits[q]) for p in a for q in b) > methods.COINCIDE_TOL
            )
    assert any(len(a) > 1 for a in entries)  # there is something to merge on these snapshots
    plt.close(fig)


@pytest.mark.parametrize("figsize", [(9.6, 4.4), (9.0, 4.4)])  # as in `make studies` and notebook 08
def test_snapshot_tick_labels_do_not_overlap(comparison, figsize):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=figsize, layout="constrained")
    methods.plot_snapshot(comparison, "square", "robot 1", 10.0, ax=axes[0])
    methods.plot_snapshot(comparison, "rectangle", "pooled", ax=axes[1])
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in axes:
        for axis in (ax.xaxis, ax.yaxis):
            boxes = _tick_label_boxes(axis, renderer)
            assert len(boxes) >= 3
            assert not _overlaps(boxes), (ax.get_title(), axis.axis_name)
    plt.close(fig)
