"""The paper's loop in IR-SIM, a second simulator (formation_lib.irsim_adapter), and worlds
both ways between this library and IR-SIM's YAML (formation_lib.irsim_worlds).

IR-SIM moves the robots with its own kinematics, casts its own lidar and runs its own
collision test; the detection and the controller are this library's. The cooperative run
must converge there too (claim C3's bound), and its detection error must stay within a
bound of ours measured on the paper's run.
"""

import math

import numpy as np
import pytest

from formation_lib import scenarios
from formation_lib.claims import C3_BOUND
from formation_lib.irsim_adapter import check_expressible, irsim_world
from formation_lib.irsim_worlds import irsim_world_text, load_irsim_world, world_from_irsim
from formation_lib.parameters import SensorParams, khepera3_sensors
from formation_lib.world import Circle, Polygon, Rectangle, World

yaml = pytest.importorskip("yaml", reason="PyYAML reads and writes IR-SIM's worlds")

#: [m] the detection error of the IR-SIM run (worse robot, last 10 %) may differ from ours by
#: this much. Measured: 0.03 mm on the paper's cooperative run; over the agreement study's 50
#: random starts (data/study_irsim.md) the cooperative difference lies in [-0.74, +0.41] mm
#: (95 %), at most 1.5 mm. The bound is 1 mm: a tenth of C3's, thirty times the paper's run.
DETECTION_AGREEMENT = 1e-3

WORLD = World(
    (
        Circle(1.2, 0.45, 0.05),
        Rectangle(0.5, -0.6, 0.12, 0.05, 0.3),
        Polygon(((2.0, 1.0), (2.2, 1.05), (2.1, 1.3))),
    ),
    "three",
)


def _irsim():
    return pytest.importorskip("irsim", reason="IR-SIM is not installed: pip install ir-sim==2.12.0")


def test_cooperative_run_converges_in_irsim_and_detects_as_ours(paper_results):
    _irsim()
    from formation_lib.irsim_adapter import simulate_irsim

    theirs = simulate_irsim(scenarios.paper("cooperative"))
    ours = paper_results["cooperative"]
    window = slice(-len(ours.t) // 10, None)
    assert theirs.steady_state_error().max() < C3_BOUND  # C3 holds in IR-SIM
    assert not theirs.collision.any()
    detect = theirs.estimate_error[window].mean(axis=0).max()
    assert abs(detect - ours.estimate_error[window].mean(axis=0).max()) < DETECTION_AGREEMENT
    # the leader is IR-SIM's: the same commands, integrated by IR-SIM (not our exact arc)
    assert 0.0 < np.abs(theirs.leader - ours.leader).max() < 0.005
    assert theirs.first_detection().max() < ours.t[-1]


def test_irsim_world_of_a_scenario_places_every_body():
    sc = scenarios.paper("separate").replace(world=WORLD)
    config = irsim_world(sc)
    leader, followers = config["robot"]
    assert leader["shape"] == {"name": "rectangle", "length": 0.13, "width": 0.13}
    assert followers["number"] == 2 and followers["unobstructed"]
    lidar = followers["sensors"][0]
    assert lidar["number"] == 6 and math.isclose(lidar["angle_range"], math.radians(150.0))
    assert math.isclose(lidar["range_max"], 0.065 + 0.30)  # from the centre, through the rim
    # the wheel limits as IR-SIM's box: top wheel speed, and both wheels opposite for the turn
    assert followers["vel_max"] == pytest.approx([0.405, 2 * 0.405 / 0.0916])
    assert len(config["obstacle"]) == 3


def test_world_round_trip_through_irsim_yaml(tmp_path):
    text = irsim_world_text(WORLD)
    back = world_from_irsim(yaml.safe_load(text), "three")
    assert back == WORLD
    path = tmp_path / "three.yaml"
    path.write_text(text)
    assert load_irsim_world(path).obstacles == WORLD.obstacles


def test_irsim_reads_our_world_as_we_do(tmp_path):
    """IR-SIM's own geometry of the written world against ours: the same bodies."""
    _irsim()
    from formation_lib.irsim_adapter import irsim_environment

    config = yaml.safe_load(irsim_world_text(WORLD))
    config["robot"] = [{"kinematics": {"name": "diff"}, "shape": {"name": "circle", "radius": 0.05}}]
    config["robot"][0]["state"] = [-3.0, -3.0, 0.0]
    with irsim_environment(config) as env:
        bodies = [o.geometry for o in env.obstacle_list]
    for shape, body in zip(WORLD.obstacles, bodies):
        edge = np.asarray(body.exterior.coords)
        assert np.abs(shape.distance(edge)).max() < 1e-9  # IR-SIM's boundary lies on ours
        assert abs(body.area - shape.area) < 0.01 * shape.area  # a circle is IR-SIM's polygon


def test_an_irsim_polygon_is_placed_by_its_state():
    triangle = {"name": "polygon", "vertices": [[0, 0], [1, 0], [0, 1]]}
    posts = {"number": 2, "distribution": {"name": "manual"}, "shape": {"name": "circle", "radius": 0.1}}
    config = {"obstacle": [{"shape": triangle, "state": [2.0, 1.0, math.pi]}, posts]}
    posts["state"] = [[0, 0, 0], [1, 1, 0]]
    w = world_from_irsim(config)
    assert np.allclose(w.obstacles[0].polygon(), [[2, 1], [1, 1], [2, 0]], atol=1e-12)
    assert [o.x for o in w.obstacles[1:]] == [0.0, 1.0]


@pytest.mark.parametrize(
    "config, names",
    [
        ({"obstacle": [{"shape": {"name": "linestring", "vertices": [[0, 0], [1, 1]]}}]}, "shape.name"),
        ({"obstacle": [{"shape": {"name": "circle"}, "behavior": {"name": "dash"}}]}, "behavior"),
        ({"obstacle": [{"number": 3, "distribution": {"name": "random"}}]}, "distribution"),
        ({"obstacle": [{"shape": {"name": "circle", "radius": -1.0}}]}, "radius"),
        ({"obstacle": "circle"}, "obstacle"),
    ],
)
def test_irsim_worlds_we_cannot_hold_are_refused_in_one_line(config, names):
    with pytest.raises(ValueError, match=names) as err:
        world_from_irsim(config)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "sensors, names",
    [
        (khepera3_sensors(), "sensors.model.*Khepera III"),
        (SensorParams(outlier_prob=0.1), "sensors.outlier_prob"),
        (SensorParams(noise_std=0.001), "sensors.noise_std"),
        (SensorParams(directions_deg=(-60.0, 0.0, 30.0)), "sensors.directions_deg"),
    ],
)
def test_what_irsim_lacks_is_refused_in_one_line(sensors, names):
    with pytest.raises(ValueError, match=names) as err:
        check_expressible(scenarios.paper("cooperative").replace(sensors=sensors))
    assert "\n" not in str(err.value)
