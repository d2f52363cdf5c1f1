"""The slider explorer of notebook 05, its fast redraw and the animation beside it."""

import base64
import dataclasses
import functools
import html
import io
import time

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.text import Text
from PIL import Image

from formation_lib import scenarios, simulate
from formation_lib.avoidance import AVOIDANCE
from formation_lib.bodies import WITH_OBSTACLE
from formation_lib.parameters import ControllerParams
from formation_lib.studies import obstacles as study
from formation_lib.view.animation import FormationAnimation
from formation_lib.view.interactive import (
    ANIMATION_SIZE,
    PLOT_DPI,
    PLOT_HEIGHT,
    PLOT_WIDTH,
    RANGES,
    WORLD_SEED,
    FormationExplorer,
    timing_summary,
)
from formation_lib.view.plotting import ErrorsPlot, TrajectoryPlot
from formation_lib.view.rendering import BlitRenderer

DURATION = 6.0  # [s] short runs: the explorer's behaviour does not depend on the length
#: 15 obstacles of half-size up to 15 cm: in a 10 s run robot 1 avoids one for 0.6 s and the
#: group detects two (none within 6 s).
CLUTTER = {"obstacles": 15, "obstacle_size": 0.15}
CLUTTER_DURATION = 10.0  # [s]


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")  # the plots made here with pyplot


@pytest.fixture(scope="module")
def explorer():
    return FormationExplorer(duration=DURATION)


def pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def test_update_redraws_the_new_run(explorer):
    path_before = explorer.trajectory.robot_paths[0].get_xydata().copy()
    error_before = explorer.errors.distance_lines[1].get_ydata().copy()
    png_before = explorer.png()
    result = explorer.update(sigma=0.12, k_p=3.0)
    assert result is explorer.result
    assert result.scenario.controller == ControllerParams(sigma=0.12, k_p=3.0)
    # the plotted data are the new run's, and they differ from the old run's
    for i, line in enumerate(explorer.trajectory.robot_paths):
        assert np.array_equal(line.get_xydata(), result.pose[:, i, :2])
    for i, line in enumerate(explorer.errors.distance_lines):
        assert np.array_equal(line.get_ydata(), result.d_S[:, i])
    assert not np.array_equal(path_before, explorer.trajectory.robot_paths[0].get_xydata())
    assert not np.array_equal(error_before, explorer.errors.distance_lines[1].get_ydata())
    assert explorer.png() != png_before
    t0 = time.perf_counter()
    explorer.update(sigma=0.13)
    wall = time.perf_counter() - t0
    timing = explorer.timings[-1]
    assert timing.simulate > 0.0 and timing.draw > 0.0
    assert 0.8 * wall <= timing.total <= wall  # its parts account for the update's time


@pytest.mark.parametrize(
    "key, value, read",
    [
        ("D1", 0.4, lambda sc: sc.formation.D[0]),
        ("D2", 0.3, lambda sc: sc.formation.D[1]),
        ("phi1", -100.0, lambda sc: sc.formation.phi_deg[0]),
        ("phi2", 135.0, lambda sc: sc.formation.phi_deg[1]),
        ("sigma", 0.08, lambda sc: sc.controller.sigma),
        ("k_p", 7.5, lambda sc: sc.controller.k_p),
        ("mode", "separate", lambda sc: sc.mode),
    ],
)
def test_every_parameter_reaches_the_simulation(explorer, key, value, read):
    result = explorer.update(**{key: value})
    assert read(result.scenario) == value
    assert explorer.values[key] == value
    # the initial poses follow the formation, as the documented defaults do
    again = scenarios.paper(result.scenario.mode, formation=result.scenario.formation)
    assert result.scenario.initial_poses == again.initial_poses


def test_bad_input_is_named_and_changes_nothing(explorer):
    before = explorer.values
    with pytest.raises(ValueError, match="unknown parameter 'Phi1'; allowed: D1, phi1, D2, phi2"):
        explorer.update(Phi1=10.0)
    with pytest.raises(ValueError, match="sigma must be > 0"):
        explorer.update(sigma=-0.1)
    with pytest.raises(ValueError, match="mode must be one of 'exact', 'separate', 'cooperative'"):
        explorer.update(mode="joint")
    with pytest.raises(ValueError, match="D2 must be a finite number"):
        explorer.update(D2=float("nan"))
    # the obstacles' ranges are enforced: a whole number 0 to 20, a half-size 0.03 to 0.15 m
    for bad in (2.5, -1, 21, True):
        with pytest.raises(ValueError, match=r"^obstacles must be an integer >= 0 and <= 20, got"):
            explorer.update(obstacles=bad)
    for bad in (0.02, 0.2, float("inf")):
        with pytest.raises(ValueError, match=r"^obstacle_size must be (in \[0.03, 0.15\]|a finite number)"):
            explorer.update(obstacle_size=bad)
    with pytest.raises(
        ValueError, match="parameter must be one of D1, phi1, D2, phi2, sigma, k_p, got 'obstacles'"
    ):
        explorer.measure(parameter="obstacles")
    assert explorer.values == before
    with pytest.raises(ValueError, match="scenario must have an empty world"):
        FormationExplorer(scenarios.paper().replace(world=study.cluttered_worlds(1)[0]))


def test_obstacles_are_the_study_s_world_clear_of_the_paths(explorer):
    # the paper's empty world by default
    assert explorer.values["obstacles"] == 0 and explorer.values["obstacle_size"] == 0.1
    for formation in ({"D1": 0.325, "phi1": -120.0}, {"D1": 0.5, "phi1": -60.0}):
        result = explorer.update(obstacles=10, obstacle_size=0.12, **formation)
        sc = result.scenario
        want = study.cluttered_worlds(
            1, WORLD_SEED, 10, (0.03, 0.12), base=sc.replace(world=type(sc.world)())
        )
        assert sc.world == want[0] and len(sc.world) == 10
        # clear of this formation's starts and of the leader's path, by the study's margin
        keep = study.keep_clear_points(sc)
        assert sc.world.distance(keep).min() >= study.KEEP_CLEAR
        assert result.detected is not None
    assert len(explorer.update(obstacles=0, D1=0.325, phi1=-120.0).scenario.world) == 0
    assert explorer.result.detected is None and explorer.world_artists["obstacles"] == []


def test_sliders_drive_the_explorer():
    ex = FormationExplorer(duration=DURATION, mode="exact")
    ui = ex.ui
    assert ui is ex.ui  # built once
    sliders = [w for key, w in ex.controls.items() if key != "mode"]
    assert len(sliders) == 8 and all(s.continuous_update is False for s in sliders)
    count, size = ex.controls["obstacles"], ex.controls["obstacle_size"]
    assert (count.min, count.max, count.step) == RANGES["obstacles"] == (0, 20, 1)
    assert isinstance(count.value, int) and count.value == 0
    assert (size.min, size.max, size.value) == (0.03, 0.15, 0.1)
    for key, value in (("sigma", 0.1), ("phi1", -90.0), ("mode", "cooperative"), ("D2", 0.45)):
        png, path = ex.image.value, ex.trajectory.robot_paths[0].get_xydata().copy()
        node = ex.trajectory.node_paths[1].get_xydata().copy()
        ex.controls[key].value = value
        assert ex.values[key] == value
        assert ex.image.value != png  # the widget shows the new picture
        assert not (
            np.array_equal(path, ex.trajectory.robot_paths[0].get_xydata())
            and np.array_equal(node, ex.trajectory.node_paths[1].get_xydata())
        )
    assert ex.result.scenario.formation.phi_deg[0] == -90.0
    # the obstacle sliders: a new world, drawn
    for key, value, shown in (("obstacles", 12, "12"), ("obstacle_size", 0.06, "0.06")):
        png = ex.image.value
        ex.controls[key].value = value
        assert ex.values[key] == value and ex.readouts[key].value == shown and ex.image.value != png
        assert len(ex.world_artists["obstacles"]) == len(ex.result.scenario.world) == 12
    assert (
        ex.result.scenario.world
        == study.cluttered_worlds(
            1,
            WORLD_SEED,
            12,
            (0.03, 0.06),
            base=ex.result.scenario.replace(world=type(ex.result.scenario.world)()),
        )[0]
    )
    assert "update" in ex.status.value and "simulation" in ex.status.value
    # and code moves the sliders without simulating twice
    runs = len(ex.timings)
    ex.update(k_p=8.0)
    assert ex.controls["k_p"].value == 8.0 and len(ex.timings) == runs + 1


def test_animation_frames_follow_the_play_slider():
    ex = FormationExplorer(duration=DURATION)
    assert ex.ui is not None
    png = ex.animation_image.value
    ex.frame.value = 300
    assert ex.animation.k == 300 and ex.animation_image.value != png
    assert ex.play.max == ex.frame.max == len(ex.result.t) - 1


def test_updated_plots_equal_fresh_ones():
    a = simulate(scenarios.paper("separate", duration=DURATION))
    b = simulate(scenarios.paper("cooperative", duration=DURATION, controller=ControllerParams(sigma=0.1)))
    kept, fresh = TrajectoryPlot(a, ellipses=6), TrajectoryPlot(b, ellipses=6)
    kept.update(b)
    assert len(kept.ax.lines) == len(fresh.ax.lines) and len(kept.ax.patches) == len(fresh.ax.patches)
    for x, y in zip(kept.ax.lines, fresh.ax.lines):
        assert np.array_equal(x.get_xydata(), y.get_xydata(), equal_nan=True)
    assert [t.get_text() for t in kept.ax.get_legend().get_texts()] == [
        t.get_text() for t in fresh.ax.get_legend().get_texts()
    ]
    assert kept.title.get_text() == fresh.title.get_text()
    # limits hold all data: at most 0.5 % wider than matplotlib's own fit
    for got, want in ((kept.ax.get_xlim(), fresh.ax.get_xlim()), (kept.ax.get_ylim(), fresh.ax.get_ylim())):
        span = want[1] - want[0]
        assert got[0] <= want[0] + 1e-12 and got[1] >= want[1] - 1e-12
        assert (got[1] - got[0]) < 1.005 * span
    errors, fresh_errors = ErrorsPlot(a), ErrorsPlot(b)
    errors.update(b)
    for x, y in zip(errors.axes[0].lines, fresh_errors.axes[0].lines):
        assert np.array_equal(x.get_xydata(), y.get_xydata())
    assert errors.axes[0].get_ylim() == fresh_errors.axes[0].get_ylim()
    with pytest.raises(ValueError, match="robots and samples"):
        kept.update(simulate(scenarios.paper("exact", duration=1.0)))


def drawn(ex) -> dict:
    """What the explorer's trajectory shows, in data coordinates, and its status lines but the time."""
    ax = ex.trajectory.ax
    return {
        # a line's colour where it shows: a legend key (no line style) shows its marker alone
        "lines": [
            (
                x.get_label(),
                x.get_xydata(),
                x.get_color() if x.get_linestyle() != "None" else None,
                x.get_linewidth(),
            )
            + (x.get_markeredgecolor(),)
            for x in ax.lines
        ],
        "patches": [
            (type(p).__name__, p.get_patch_transform().transform(p.get_path().vertices), p.get_edgecolor())
            for p in ax.patches
        ],
        "legend": [t.get_text() for t in ax.get_legend().get_texts()],
        "status": ex.status.value.split("<br>")[1:],
    }


def assert_same_drawing(got: dict, want: dict) -> None:
    assert got["legend"] == want["legend"] and got["status"] == want["status"]
    assert len(got["lines"]) == len(want["lines"]) and len(got["patches"]) == len(want["patches"])
    for (label, xy, *style), (label2, xy2, *style2) in zip(got["lines"], want["lines"]):
        assert (label, style) == (label2, style2) and np.array_equal(xy, xy2, equal_nan=True)
    for (kind, xy, edge), (kind2, xy2, edge2) in zip(got["patches"], want["patches"]):
        assert kind == kind2 and edge == edge2 and np.array_equal(xy, xy2)


def test_an_updated_explorer_equals_a_fresh_one_with_obstacles_and_without():
    ex = FormationExplorer(duration=CLUTTER_DURATION, mode="separate", D1=0.4)
    ex.update(mode="cooperative", D1=0.325, **CLUTTER)
    fresh = FormationExplorer(duration=CLUTTER_DURATION, **CLUTTER)
    assert ex.ui is not None and fresh.ui is not None
    assert ex.values == fresh.values
    assert_same_drawing(drawn(ex), drawn(fresh))
    # the world is drawn: every obstacle, the obstacle ellipses detected, the avoidance bands
    art = ex.world_artists
    assert len(art["obstacles"]) == CLUTTER["obstacles"]
    assert len(art["ellipses"]) == sum(len(e) for e in ex.result.detected.ellipses) + 1 > 1  # and the key
    assert len(art["avoidance"]) == 1 + (ex.result.controller == AVOIDANCE).any(axis=0).sum() > 1
    assert {"obstacles", "obstacle ellipses", "under avoidance"} <= set(drawn(ex)["legend"])
    # the limits held show all of it
    box = fresh.trajectory.ax.dataLim
    (x0, x1), (y0, y1) = ex.trajectory.ax.get_xlim(), ex.trajectory.ax.get_ylim()
    assert x0 <= box.x0 and x1 >= box.x1 and y0 <= box.y0 and y1 >= box.y1
    # and back to the empty world: nothing of it is left
    ex.update(obstacles=0)
    empty = FormationExplorer(duration=CLUTTER_DURATION, obstacle_size=0.15)
    assert empty.ui is not None
    assert_same_drawing(drawn(ex), drawn(empty))
    assert all(not artists for artists in ex.world_artists.values())


def test_fast_redraw_shows_what_a_full_draw_shows():
    ex = FormationExplorer(duration=CLUTTER_DURATION)
    for change in (
        {"sigma": 0.07},
        {"mode": "separate"},
        {"phi1": -100.0},
        {"mode": "exact"},
        {"D1": 0.4},
        # obstacles come and go; the same world under a new sigma; back to the paper's formation
        {"mode": "cooperative", "D1": 0.325, "phi1": -120.0, **CLUTTER},
        {"sigma": 0.05},
        {"obstacle_size": 0.1},
        {"obstacles": 0},
        {"obstacles": 15, "obstacle_size": 0.15},
    ):
        ex.update(**change)
    assert ex.world_artists["avoidance"] and ex.world_artists["ellipses"]  # all of the world is drawn
    figures = {
        "trajectory": ex.trajectory.figure,
        "errors": ex.errors.figure,
        "animation": ex.animation.figure,
    }
    for name, figure in figures.items():
        blitted = pixels(ex.png(name))
        full = pixels(BlitRenderer(figure).render())  # a new renderer draws everything
        differ = (np.abs(blitted - full).sum(axis=-1) > 30).mean()
        assert differ < 0.001, name  # < 0.1 % of the pixels visibly differ (antialiasing at most)
    # some updates drew only the data
    assert ex._renderers["trajectory"].background_draws < len(ex.timings)
    assert ex._renderers["errors"].background_draws < len(ex.timings)


def test_formation_animation_is_in_the_leader_frame():
    r = simulate(scenarios.paper("cooperative", duration=DURATION))
    anim = FormationAnimation(r)
    sc = r.scenario
    for k in (0, 250, len(r.t) - 1):
        anim.show(k)
        for i in range(sc.n_robots):
            # the nodes of eq. (1) stand still at D_i (cos Phi_i, sin Phi_i)
            node = np.array(anim._formation.nodes[i].get_xydata()[0])
            assert np.allclose(
                node, sc.formation.D[i] * np.array([np.cos(sc.formation.phi[i]), np.sin(sc.formation.phi[i])])
            )
            # and the robot sits at its distance d_S from the node, as in the world
            body = np.array(anim._formation.bodies[i].center)
            assert np.isclose(np.hypot(*(body - node)), r.d_S[k, i], atol=1e-12)
    with pytest.raises(ValueError, match="k must be an integer sample"):
        anim.show(len(r.t))


# -- what the page shows: sizes, text, typed values, the still --------------------------------


def test_pictures_are_drawn_at_their_shown_size_with_legible_text(explorer):
    ex = explorer
    assert ex.ui is not None
    sizes = {"trajectory": (PLOT_WIDTH, PLOT_HEIGHT), "errors": (PLOT_WIDTH, PLOT_HEIGHT)}
    sizes["animation"] = (ANIMATION_SIZE, ANIMATION_SIZE)
    for name, (width, height) in sizes.items():
        assert Image.open(io.BytesIO(ex.png(name))).size == (width, height), name
    # never wider than drawn, shrunk only to fit a narrower page
    for image in (ex.image, ex.errors_image):
        assert image.layout.max_width == f"min({PLOT_WIDTH}px, 100%)" and image.layout.height == "auto"
        assert image.layout.width == f"{PLOT_WIDTH}px"
    assert ex.animation_image.layout.width == f"{ANIMATION_SIZE}px"
    # every text is 8 pt or more: >= 11 CSS px as drawn, >= 9 px at the narrowest shown size
    figures = (ex.trajectory.figure, ex.errors.figure, ex.animation.figure)
    texts = [t for f in figures for t in f.findobj(Text) if t.get_visible() and t.get_text().strip()]
    assert len(texts) > 40  # tick labels, axis labels, titles, legends
    smallest = min(t.get_fontsize() for t in texts) * PLOT_DPI / 72.0  # [CSS px]
    assert smallest >= 11.0
    # nothing cut at a figure's edge: each axes with its tick labels, labels, title and legend
    for f in figures:
        renderer = f.canvas.get_renderer()
        for ax in f.axes:
            e = ax.get_tightbbox(renderer)
            assert e.x0 >= -1 and e.y0 >= -1 and e.x1 <= f.bbox.x1 + 1 and e.y1 <= f.bbox.y1 + 1, (
                ax.get_title()
            )


def test_pixel_ratio_draws_more_pixels_at_the_same_shown_size():
    ex = FormationExplorer(duration=2.0, pixel_ratio=2)
    assert Image.open(io.BytesIO(ex.png("trajectory"))).size == (2 * PLOT_WIDTH, 2 * PLOT_HEIGHT)
    assert ex.ui is not None and ex.image.layout.max_width == f"min({PLOT_WIDTH}px, 100%)"
    with pytest.raises(ValueError, match="pixel_ratio"):
        FormationExplorer(duration=2.0, pixel_ratio=0.5)


def shown(ex) -> str:
    """The message line's text as the page shows it."""
    return html.unescape(ex.message.value)


def test_typed_values_outside_a_range_are_clamped_and_said():
    ex = FormationExplorer(duration=DURATION)
    assert ex.ui is not None
    lo, hi, _ = RANGES["sigma"]
    # within the range: taken as typed
    ex.readouts["sigma"].value = "0.07"
    assert ex.values["sigma"] == 0.07 and ex.controls["sigma"].value == 0.07 and shown(ex) == ""
    # above it: set to the end, and the message line names the parameter, the value and the range
    runs = len(ex.timings)
    ex.readouts["sigma"].value = "5"
    assert ex.values["sigma"] == hi and ex.result.scenario.controller.sigma == hi
    assert len(ex.timings) == runs + 1
    for part in ("σ", "typed 5 m", f"{lo:g} to {hi:g} m", f"set to {hi:g} m"):
        assert part in shown(ex), part
    assert ex.readouts["sigma"].value == f"{hi:g}"
    # again, with the slider already at the end: no update, the message still
    ex.readouts["sigma"].value = "7"
    assert len(ex.timings) == runs + 1 and "typed 7 m" in shown(ex)
    assert ex.readouts["sigma"].value == f"{hi:g}"
    # below: Phi_1 to -180 deg
    ex.readouts["phi1"].value = "-400"
    assert ex.values["phi1"] == -180.0 and "Φ1: typed -400 deg" in shown(ex)
    assert "σ" not in shown(ex)  # a new change clears the old message
    # not a number: nothing changes, and it is said
    before = ex.values
    ex.readouts["k_p"].value = "fast"
    assert ex.values == before and "'fast' is not a number" in shown(ex)
    assert ex.readouts["k_p"].value == f"{before['k_p']:g}"
    # a slider move clears the message line
    ex.controls["D1"].value = 0.4
    assert ex.message.value == "" and ex.readouts["D1"].value == "0.4"
    # from code beyond the range: simulated as given, the readout says so, the slider at its end;
    # typing the end's value then runs it
    top = RANGES["k_p"][1]
    ex.update(k_p=25.0, sigma=0.05, phi1=-120.0)
    assert ex.controls["k_p"].value == top and ex.readouts["k_p"].value == "25"
    ex.readouts["k_p"].value = f"{top:g}"
    assert ex.values["k_p"] == top and ex.result.scenario.controller.k_p == top


def test_a_failed_update_is_said_and_the_sliders_go_back(monkeypatch):
    ex = FormationExplorer(duration=DURATION)
    assert ex.ui is not None
    before = ex.values

    def broken(scenario, **kw):
        raise RuntimeError("no run")

    monkeypatch.setattr("formation_lib.view.interactive.simulate", broken)
    with pytest.raises(RuntimeError, match="no run"):  # in a notebook its traceback goes to the log
        ex.controls["sigma"].value = 0.2
    assert ex.values == before and ex.controls["sigma"].value == before["sigma"]
    assert "σ = 0.2 was not simulated: RuntimeError: no run" in shown(ex)


def test_obstacles_that_do_not_fit_are_said_and_the_sliders_go_back(monkeypatch):
    ex = FormationExplorer(duration=DURATION, obstacles=5)
    assert ex.ui is not None
    before, world = ex.values, ex.result.scenario.world
    # in 20 draws random_world places fewer than 20 obstacles here: some come too near the paths
    monkeypatch.setattr(scenarios, "random_world", functools.partial(scenarios.random_world, max_tries=20))
    ex.controls["obstacles"].value = 20
    assert (
        ex.values == before and ex.controls["obstacles"].value == 5 and ex.readouts["obstacles"].value == "5"
    )
    assert ex.result.scenario.world is world
    said = shown(ex)
    assert said.count("\n") == 0 and said.count("<br>") == 0  # one line
    assert "obstacles = 20 was not simulated: ValueError: 20 obstacles of half-size 0.03 to 0.1 m" in said
    assert "lower the number or the size" in said
    # a typed count must be whole; it is kept otherwise
    ex.readouts["obstacles"].value = "2.5"
    assert (
        ex.values == before
        and "obstacles: typed '2.5' is not a whole number; the slider takes 0 to 20" in (shown(ex))
    )
    ex.readouts["obstacle_size"].value = "0.5"
    assert ex.values["obstacle_size"] == 0.15 and "set to 0.15 m" in shown(ex)


def test_the_status_says_the_obstacles_touches_and_time_under_avoidance():
    ex = FormationExplorer(duration=CLUTTER_DURATION)
    assert ex.ui is not None
    assert "obstacles: none (the paper's empty world)" in ex.status.value
    r = ex.update(**CLUTTER)
    avoiding = (r.controller == AVOIDANCE).sum(axis=0) * r.scenario.dt
    assert avoiding[0] > 0.3  # [s] robot 1 goes round an obstacle (measured 0.49 s)
    status = html.unescape(ex.status.value)
    assert "15 obstacles, half-size 3 to 15 cm: no robot touched one" in status
    assert f"under avoidance (pale bands), per robot [s]: {avoiding[0]:.2f}, {avoiding[1]:.2f}" in status
    assert "bodies: no overlap" in status
    # a robot's body on an obstacle (collision bit 4) is said apart from overlaps of bodies
    collision = r.collision.copy()
    collision[300:, 1] |= WITH_OBSTACLE
    ex.result = dataclasses.replace(r, log=r.log._replace(collision=collision))
    ex._refresh_status()
    status = html.unescape(ex.status.value)
    assert "<b>touched</b> (red x on the plot) by robot 2 from 3.00 s" in status
    assert "bodies: no overlap" in status


def test_the_display_carries_the_widgets_and_a_still(explorer):
    ex = explorer
    bundle = ex._repr_mimebundle_()
    view = bundle["application/vnd.jupyter.widget-view+json"]
    assert view["model_id"] == ex.ui.model_id  # the live widgets, which JupyterLab shows
    still = base64.b64decode(bundle["image/png"])  # what a page without a kernel shows
    assert still == ex.png("plots")
    picture = pixels(still)
    assert picture.shape == (2 * PLOT_HEIGHT, PLOT_WIDTH, 3)  # the trajectory over the errors, as shown live
    assert np.array_equal(picture[:PLOT_HEIGHT], pixels(ex.png("trajectory")))
    assert np.array_equal(picture[PLOT_HEIGHT:], pixels(ex.png("errors")))
    assert bundle["text/plain"].startswith("FormationExplorer(D1=")
    # the still follows the sliders
    ex.update(phi1=-60.0)
    assert base64.b64decode(ex._repr_mimebundle_()["image/png"]) != still
    # IPython's include / exclude
    assert set(ex._repr_mimebundle_(include=["image/png"])) == {"image/png"}
    assert "image/png" not in ex._repr_mimebundle_(exclude=["image/png"])


def test_timing_is_reported_so_that_its_parts_add_up(explorer):
    timing = explorer.measure(repeats=3)
    assert list(timing.columns) == ["simulate", "draw", "total"] and len(timing) == 3
    assert np.allclose(timing["total"], timing["simulate"] + timing["draw"], rtol=0, atol=1e-12)
    # medians of the parts need not add up to the median total; the means do, and are reported
    frame = pd.DataFrame({"simulate": [0.01, 0.02, 0.10], "draw": [0.10, 0.05, 0.01]})
    frame["total"] = frame["simulate"] + frame["draw"]
    assert frame.median()["simulate"] + frame.median()["draw"] != pytest.approx(frame["total"].median())
    line = timing_summary(frame)
    assert "mean 0.097 s = simulation 0.043 s + drawing 0.053 s" in line
    assert "median update 0.110 s" in line and "3 updates" in line
    status = explorer.status.value if explorer._ui is not None else ""
    t = explorer.timings[-1]
    if status:
        assert f"update {t.total:.3f} s = simulation {t.simulate:.3f} s + drawing {t.draw:.3f} s" in status


def test_small_changes_redraw_only_the_data_and_show_all_of_it():
    # 10 s: the paths are wide, and fitting the limits to the box trims the autoscaled margins
    ex = FormationExplorer(duration=10.0)
    drawn = ex._renderers["trajectory"].background_draws
    for j in range(5):
        ex.update(sigma=0.05 * (1.0 + 0.02 * (j + 1)))
    # the equal-aspect trajectory keeps its frame through 2 % steps of sigma ...
    assert ex._renderers["trajectory"].background_draws == drawn
    # ... and still shows every point of every path, as shown (limits fitted to the box)
    ax = ex.trajectory.ax
    ax.apply_aspect()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for line in ax.lines:
        xy = line.get_xydata()
        xy = xy[np.isfinite(xy).all(axis=1)]
        if len(xy) and line.get_transform() == ax.transData:
            assert (xy[:, 0] >= x0).all() and (xy[:, 0] <= x1).all() and (xy[:, 1] >= y0).all(), line
            assert (xy[:, 1] <= y1).all(), line


def test_stacked_figures_are_one_over_the_other_aligned_left():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from formation_lib.view.rendering import side_by_side_png

    wide, narrow = Figure(figsize=(3.0, 1.0), dpi=100), Figure(figsize=(2.0, 1.5), dpi=100)
    for f, colour in ((wide, "red"), (narrow, "blue")):
        FigureCanvasAgg(f)
        f.patch.set_facecolor(colour)
        f.canvas.draw()
    wide.patch.set_facecolor("white")  # the padding takes the first figure's face colour
    picture = pixels(side_by_side_png([wide, narrow], stacked=True))
    assert picture.shape == (250, 300, 3)
    assert (picture[:100] == (255, 0, 0)).all() and (picture[100:, :200] == (0, 0, 255)).all()
    assert (picture[100:, 200:] == 255).all()


def test_the_pngs_keep_every_pixel_and_an_unchanged_picture_is_not_encoded_again():
    from formation_lib.view.rendering import encode_png

    rgb = np.random.default_rng(5).integers(0, 256, size=(37, 53, 3), dtype=np.uint8)
    assert np.array_equal(pixels(encode_png(rgb)), rgb)
    with pytest.raises(ValueError, match="uint8"):
        encode_png(rgb.astype(float))
    ex = FormationExplorer(duration=DURATION)
    still = ex.png("animation")
    ex.update(sigma=0.06)  # the view from the leader at the first sample: the same picture
    assert ex.png("animation") is still
