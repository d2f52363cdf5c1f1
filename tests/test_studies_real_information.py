"""The real-information study: the pipeline at the short sizes, and its headline claims.

Headline, measured by the full study (100 random starts a point, seed 23; each fraction with its
95 % Wilson interval, each median with its 95 % order-statistic interval):

* a GPS fix with a drifting bias of 5 mm (standard deviation, each coordinate): the cooperative
  worse robot beats the separate one in 68 % [58, 76] of the starts (medians 7.05 [6.06, 7.95]
  against 10.6 [8.59, 12] mm); at 10 mm in 33 % [25, 43] (14.1 [12.8, 15.1] against
  12 [9.99, 13.4] mm): each robot alone cancels its own bias, the pooled estimate mixes both;
* 90 % of the messages lost, independently: C3 in 98 % [93, 99] of the starts;
* the partner's points 25 samples late (0.25 s): C3 in 0 % [0, 4];
* the Khepera III's sensors, cooperative: the heuristic's median 57.8 [53.4, 62.5] mm, the
  shape-agnostic (disc) tracker's 18.5 [16.9, 21.7] mm, better in 92 % [85, 96] of the starts;
  the square tracker's 45.9 [39.6, 51.7] mm, better in 63 % [53, 72].

The thresholds below sit inside those intervals: "beats for most starts" is the Wilson interval
above one half (below it: the separate mode wins), C3 under loss must keep 90 % of the starts,
and with the real sensor the disc tracker's median interval lies wholly below the heuristic's.
"""

import numpy as np
import pandas as pd
import pytest

from formation_lib import Scenario
from formation_lib.parameters import CommunicationParams, DetectionParams
from formation_lib.studies import SerialExecutor
from formation_lib.studies import real_information as ri
from formation_lib.studies.batch import run_summaries
from formation_lib.studies.figures import StudySizes, make_study_figures, markdown_table
from formation_lib.studies.montecarlo import random_scenarios
from formation_lib.studies.validity import verdict

HEADLINE_STARTS = 100  # the least number of starts per point
BEATS_TO = 5.0  # [mm] the cooperative mode beats the separate one for most starts up to this GPS bias
SEPARATE_FROM = 10.0  # [mm] ... and from this one the separate mode wins for most starts
LOSS = 90.0  # [%] of the messages lost, independently ...
C3_UNDER_LOSS = 0.90  # ... C3 still holds in at least this share of the starts
DELAY = 25.0  # [samples] a delay of 0.25 s ...
C3_UNDER_DELAY = 0.5  # ... loses C3 for most starts: its Wilson interval lies below one half
REAL_SENSOR = "khepera3"  # with the real sensor, cooperative: ...
SHAPE_AGNOSTIC = (
    "disc tracker"  # ... the disc tracker beats the heuristic for most starts, its median interval below
)
KNOWN_SHAPE = "square tracker"  # ... the square tracker beats it in more than half of the starts


@pytest.fixture(scope="module")
def headline():
    curves = ri.Curves(
        biases=(BEATS_TO / 1000.0, SEPARATE_FROM / 1000.0),
        noises=(),
        delays=(int(DELAY),),
        losses=(LOSS / 100.0,),
        bursts=(),
        sensors=(REAL_SENSOR,),
    )
    return ri.real_information_study(HEADLINE_STARTS, curves=curves)


def _row(study, curve, level):
    table = ri.point_table(study)
    rows = table[(table["curve"] == curve) & np.isclose(table["level"], level)]
    assert len(rows) == 1, f"the study has no single point {curve} {level}"
    row = rows.iloc[0]
    assert row["starts"] >= HEADLINE_STARTS
    return row


def test_pooling_beats_each_robot_alone_only_up_to_a_few_millimetres_of_gps_bias(headline):
    near, far = _row(headline, "pose bias", BEATS_TO), _row(headline, "pose bias", SEPARATE_FROM)
    for row, said in ((near, "holds"), (far, "fails")):  # the fractions are in %
        lo, hi = row["beats lo"] / 100.0, row["beats hi"] / 100.0
        assert verdict(lo, hi) == said, row[["beats lo", "beats hi"]]
    # in the medians too: the pooled one below the separate one at 5 mm, above it at 10 mm
    assert near["cooperative [mm]"] < near["separate [mm]"]
    assert far["cooperative [mm]"] > far["separate [mm]"]
    boundary = ri.beats_boundary(headline)
    assert (boundary["holds_to"], boundary["fails_at"]) == (BEATS_TO, SEPARATE_FROM), boundary


def test_c3_survives_heavy_loss_but_not_a_quarter_second_delay(headline):
    lossy, late = _row(headline, "loss", LOSS), _row(headline, "delay", DELAY)
    assert lossy["c3 [%]"] >= 100.0 * C3_UNDER_LOSS, lossy[["c3 [%]", "c3 lo", "c3 hi"]]
    assert late["c3 hi"] < 100.0 * C3_UNDER_DELAY, late[["c3 [%]", "c3 lo", "c3 hi"]]
    # the separate runs of the channel's points are the ideal ones: the radio does not reach them
    runs = headline.runs
    for curve in ("loss", "delay"):
        assert np.array_equal(
            runs.loc[runs["curve"] == curve, "separate"], runs.loc[runs["curve"] == "loss", "separate"]
        )


def test_the_tracker_beats_the_heuristic_with_the_real_sensor(headline):
    table = ri.point_table(headline).set_index(["sensor", "detector"])
    heuristic, disc, square = (
        table.loc[(REAL_SENSOR, d)] for d in ("heuristic", SHAPE_AGNOSTIC, KNOWN_SHAPE)
    )
    assert min(heuristic["starts"], disc["starts"], square["starts"]) >= HEADLINE_STARTS
    assert disc["cooperative hi"] < heuristic["cooperative lo"], (
        disc["cooperative [mm]"],
        heuristic["cooperative [mm]"],
    )
    _, lo, _ = ri.beats_detector(headline, REAL_SENSOR, SHAPE_AGNOSTIC)
    assert lo > 50.0, ri.beats_detector(headline, REAL_SENSOR, SHAPE_AGNOSTIC)
    share, _, _ = ri.beats_detector(headline, REAL_SENSOR, KNOWN_SHAPE)
    assert share > 50.0, share
    assert square["cooperative [mm]"] < heuristic["cooperative [mm]"]


# --------------------------------------------------------------------------- the pipeline


def test_the_radio_does_not_reach_the_separate_or_exact_mode():
    """The study simulates a channel's separate and exact runs once, as the ideal ones: check it."""
    (start,) = random_scenarios(1, Scenario(duration=4.0), ri.SEED)
    lossy = CommunicationParams("bernoulli", loss=0.9, delay=7)
    for mode in ("separate", "exact"):
        ideal, over = run_summaries(
            [start.replace(mode=mode), start.replace(mode=mode, communication=lossy)], SerialExecutor()
        )
        assert ideal == over, mode
    ideal, over = run_summaries(
        [start.replace(mode="cooperative"), start.replace(mode="cooperative", communication=lossy)],
        SerialExecutor(),
    )
    assert ideal != over  # the cooperative mode does talk


def test_every_point_at_the_short_sizes(tmp_path):
    import matplotlib.pyplot as plt

    sizes = StudySizes.short()
    two = (("heuristic", DetectionParams()), ("current memory", DetectionParams(memory="current")))
    study = ri.real_information_study(
        sizes.real_information_starts,
        detectors=two,
        base=Scenario(duration=sizes.duration),
        executor=SerialExecutor(),
    )
    n = sizes.real_information_starts
    points = ri.Curves().points(two)
    assert len(study.runs) == len(points) * n
    assert set(study.runs["curve"]) == set(ri.CURVES)
    assert study.detectors == ("heuristic", "current memory")
    sensor = study.runs[study.runs["curve"] == "sensor"]
    assert sorted(set(zip(sensor["sensor"], sensor["detector"]))) == [
        ("ideal", "current memory"),
        ("ideal", "heuristic"),
        ("khepera3", "current memory"),
        ("khepera3", "heuristic"),
    ]
    # every point's separate runs detect with the first detector: those of a sensor are equal
    for s in ("ideal", "khepera3"):
        at = sensor[sensor["sensor"] == s]
        assert np.array_equal(
            at.loc[at["detector"] == "heuristic", "separate"],
            at.loc[at["detector"] != "heuristic", "separate"],
        )
    detectors = ri.detector_table(study)
    assert list(detectors.index) == [
        "ideal, heuristic",
        "ideal, current memory",
        "khepera3, heuristic",
        "khepera3, current memory",
    ]
    assert detectors.loc["ideal, heuristic", "beats heuristic [%]"] == ""  # the first is the reference
    assert detectors.loc["khepera3, current memory", "beats heuristic [%]"].count("[") == 1
    assert "| sensor, detector |" in ri.information_markdown(study, markdown_table)
    summary = ri.point_summary(study)
    assert len(summary) == len(points)
    assert all(cell.count("[") == 1 for cell in summary.to_numpy().ravel())
    fig = ri.plot_real_information(study)
    assert len(fig.axes) == 2 * len(ri.PANELS)
    plt.close(fig)
    written = make_study_figures(
        tmp_path / "figures", tmp_path / "data", sizes, SerialExecutor(), only="real_information"
    )
    names = sorted(p.name for p in written)
    assert names == [
        "study_real_information.csv",
        "study_real_information.md",
        "study_real_information.pdf",
        "study_real_information.png",
        "study_real_information_summary.md",
    ]
    text = (tmp_path / "data" / "study_real_information_summary.md").read_text()
    assert "| assumption | relaxed to |" in text and "noiseless range" in text
    with pytest.raises(ValueError, match="starts must be"):
        ri.real_information_study(0)
    with pytest.raises(ValueError, match="sensors must be one of"):
        ri.real_information_study(1, curves=ri.Curves(sensors=("sonar",)))
    with pytest.raises(ValueError, match="detectors must be"):
        ri.real_information_study(1, detectors=(("heuristic",),))


def _synthetic(beats_by_level: dict[float, int], starts: int = 100) -> ri.RealInformationStudy:
    """A study of the GPS bias alone whose cooperative mode beats the separate one in the given
    number of starts at each level."""
    rows = []
    for level, wins in beats_by_level.items():
        for k in range(starts):
            win = k < wins
            rows.append(
                {"curve": "pose bias", "level": level, "sensor": "ideal", "detector": "heuristic", "start": k}
                | {"exact": 0.001, "separate": 0.01, "cooperative": 0.005 if win else 0.02}
                | {"cooperative_detection": 0.0, "c1": True, "c2": win, "c3": win, "beats": win}
            )
    return ri.RealInformationStudy(pd.DataFrame(rows), starts, 0, ("heuristic",))


@pytest.mark.parametrize(
    ("wins", "expected"),
    [
        ({0.0: 100, 5.0: 70, 10.0: 30}, {"holds_to": 5.0, "fails_at": 10.0, "undecided_at": np.nan}),
        ({0.0: 100, 5.0: 52, 10.0: 30}, {"holds_to": 0.0, "fails_at": np.nan, "undecided_at": 5.0}),
        ({0.0: 40, 5.0: 90}, {"holds_to": np.nan, "fails_at": 0.0, "undecided_at": np.nan}),
        ({0.0: 100, 5.0: 90}, {"holds_to": 5.0, "fails_at": np.nan, "undecided_at": np.nan}),
    ],
)
def test_the_boundary_is_read_from_the_intervals(wins, expected):
    got = ri.beats_boundary(_synthetic(wins))
    assert got.keys() == expected.keys()
    for key in expected:
        assert got[key] == expected[key] or (np.isnan(got[key]) and np.isnan(expected[key])), (key, got)
    assert ri.boundary_sentence(_synthetic(wins)).endswith(".")
