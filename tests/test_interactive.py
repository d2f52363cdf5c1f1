"""The slider explorer of notebook 05, its fast redraw and the animation beside it."""

import io
import time

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from formation_lib import scenarios, simulate
from formation_lib.parameters import ControllerParams
from formation_lib.view.animation import FormationAnimation
from formation_lib.view.interactive import FormationExplorer
from formation_lib.view.plotting import ErrorsPlot, TrajectoryPlot
from formation_lib.view.rendering import BlitRenderer

DURATION = 6.0  # [s] short runs: the explorer's behaviour does not depend on the length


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
    assert explorer.values == before


def test_sliders_drive_the_explorer():
    ex = FormationExplorer(duration=DURATION, mode="exact")
    ui = ex.ui
    assert ui is ex.ui  # built once
    sliders = [w for key, w in ex.controls.items() if key != "mode"]
    assert len(sliders) == 6 and all(s.continuous_update is False for s in sliders)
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


def test_fast_redraw_shows_what_a_full_draw_shows():
    ex = FormationExplorer(duration=DURATION)
    for change in ({"sigma": 0.07}, {"mode": "separate"}, {"phi1": -100.0}, {"mode": "exact"}, {"D1": 0.4}):
        ex.update(**change)
    blitted = pixels(ex.png())
    full = pixels(BlitRenderer(ex.figure).render())  # a new renderer draws everything
    differ = (np.abs(blitted - full).sum(axis=-1) > 30).mean()
    assert differ < 0.001  # < 0.1 % of the pixels visibly differ (antialiasing at most)
    assert ex._renderer.background_draws < len(ex.timings)  # some updates drew only the data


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
