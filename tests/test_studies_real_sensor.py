"""The real-sensor study: the pipeline at the short sizes, and its headline answer.

Headline, measured on the study's first 10 random starts of 30 s (and on 40, the full size,
in brackets): with the Khepera III's infrared sensors the cooperative formation error of the
worse robot has a median of 52 mm at the paper's D = 5 R_R and 24 mm at D = 3.5 R_R (51.5
and 23.7), against 0.4-0.5 mm with the ideal beam; each robot alone is 127 and 96 mm off (122,
108). Pooling still pays, by a factor of 2.4 and 4 (median cooperative / separate 0.41 and
0.25), and the closer formation halves the cooperative error (0.46). The thresholds below
leave a margin of 30 % or more on every one of these.
"""

import numpy as np
import pytest

from formation_lib import Scenario, simulate
from formation_lib.studies import SerialExecutor
from formation_lib.studies import real_sensor as rs
from formation_lib.studies.figures import StudySizes

HEADLINE_STARTS = 10
IDEAL_COOPERATIVE = 0.001  # [m] the ideal beam's cooperative median stays under 1 mm
REAL_COOPERATIVE = 0.010  # [m] the real sensor's is centimetres: over 1 cm at both formations
POOLING = 0.6  # real sensor: cooperative median under 0.6 x the separate one
CLOSER = 0.75  # real sensor: at 3.5 R_R the cooperative median is under 0.75 x that at 5 R_R
CLEARANCE = 0.005  # [m] at 3.5 R_R the followers' rims stay this far from the leader (measured >= 18 mm)


@pytest.fixture(scope="module")
def short_study():
    sizes = StudySizes.short()
    return rs.real_sensor_study(
        sizes.real_sensor_runs, base=Scenario(duration=sizes.duration), executor=SerialExecutor()
    )


def test_pipeline_at_short_sizes(short_study):
    import matplotlib.pyplot as plt

    n = StudySizes.short().real_sensor_runs
    runs = short_study.runs
    # per formation: exact once, then separate and cooperative with each sensor
    assert len(runs) == len(rs.FORMATIONS_RR) * 5 * n
    assert set(runs["sensor"]) == {"none", "ideal", "khepera3"}
    assert (runs.loc[runs["mode"] == "exact", "sensor"] == "none").all()
    table = rs.real_sensor_table(short_study)
    assert len(table) == len(rs.FORMATIONS_RR) * 5
    columns = (
        "error median [mm]",
        "error 10 % [mm]",
        "error 90 % [mm]",
        "detection median [mm]",
        "detecting [%]",
    )
    assert set(columns) <= set(table.columns)
    assert table["runs"].eq(n).all()
    fig = rs.plot_real_sensor(short_study)
    assert len(fig.axes) == len(rs.FORMATIONS_RR)
    plt.close(fig)
    f = rs.sensor_response([0.01, 0.25], draws=200).frame
    assert f["detect"].tolist() == [1.0, 0.0]  # always seen at 1 cm, never at 25 cm
    assert abs(f["inferred median"][0] - 0.01) < 0.001 and np.isnan(f["inferred median"][1])
    fig = rs.plot_response(rs.sensor_response(draws=200))
    assert len(fig.axes) == 3
    plt.close(fig)
    with pytest.raises(ValueError, match="n_runs must be a positive integer"):
        rs.real_sensor_study(0)
    with pytest.raises(ValueError, match="sensors must be one of"):
        rs.real_sensor_study(1, sensors=("sonar",))


def test_the_formations_gaps():
    """The paper's node is 17 cm from the leader, beyond the sensor; 3.5 R_R brings it to 7.6 cm."""
    gaps = {d: rs.node_gap(Scenario(formation=rs.formation_at(d))) for d in rs.FORMATIONS_RR}
    assert np.allclose(gaps[5.0], 0.1724, atol=5e-4)
    assert np.allclose(gaps[3.5], 0.0758, atol=5e-4)


@pytest.fixture(scope="module")
def headline():
    return rs.real_sensor_study(HEADLINE_STARTS)


def test_headline_a_real_sensor_costs_centimetres_and_pooling_still_pays(headline):
    med = {
        (d, mode, sensor): rs.median_error(headline, d, mode, sensor)
        for d in rs.FORMATIONS_RR
        for mode in ("separate", "cooperative")
        for sensor in rs.SENSORS
    }
    for d in rs.FORMATIONS_RR:
        assert med[d, "cooperative", "ideal"] < IDEAL_COOPERATIVE
        assert med[d, "cooperative", "khepera3"] > REAL_COOPERATIVE
        assert med[d, "cooperative", "khepera3"] < POOLING * med[d, "separate", "khepera3"]
    assert med[3.5, "cooperative", "khepera3"] < CLOSER * med[5.0, "cooperative", "khepera3"]


def test_the_closer_formation_keeps_the_followers_off_the_leader():
    from formation_lib.studies.montecarlo import random_scenarios

    cfg = Scenario(formation=rs.formation_at(3.5), sensors=rs.sensor_setup("khepera3"), mode="cooperative")
    for sc in random_scenarios(4, cfg, rs.SEED):
        r = simulate(sc, warn=False)
        radius, side = sc.robot.radius, sc.leader.side
        gaps = [rs.leader_gap(r.pose[k], r.leader[k], radius, side, fan=360) for k in range(0, len(r.t), 10)]
        assert np.nanmin(gaps) > CLEARANCE
