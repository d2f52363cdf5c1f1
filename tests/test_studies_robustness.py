"""Noise and outliers study: where the heuristic breaks, where the consensus detector helps and costs."""

from concurrent.futures import ProcessPoolExecutor

import pytest

from formation_lib.studies import robustness


@pytest.fixture(scope="module")
def study():
    with ProcessPoolExecutor(2) as pool:
        return robustness.noise_study(
            sigmas=(0.0, 0.005),
            outlier_probs=(0.003,),
            detectors=robustness.Detectors(modes=("separate", "cooperative")),
            reps=1,
            executor=pool,
        )


def error(study, sweep, mode, method, sigma=0.0, p=0.0):
    r = study.runs
    sel = (
        (r["sweep"] == sweep)
        & (r["mode"] == mode)
        & (r["method"] == method)
        & (r["sigma"] == sigma)
        & (r["outlier_prob"] == p)
    )
    assert sel.sum() == 1
    return float(r.loc[sel, "error"].iloc[0])


def test_outliers_ruin_the_heuristic_and_the_consensus_detector_survives(study):
    """Headline: at 0.3 % outliers per beam and sample the heuristic's formation is decimetres
    off, the consensus detector keeps it within 1 cm."""
    heuristic = error(study, "outliers", "cooperative", "heuristic", p=0.003)
    consensus = error(study, "outliers", "cooperative", "consensus", p=0.003)
    assert heuristic > 0.05  # 5 cm
    assert consensus < 0.01  # 1 cm
    assert heuristic > 10 * consensus


def test_the_consensus_detector_costs_with_noise_not_on_clean_data(study):
    """Its price is noise: at sigma_r = 5 mm it drops true points whose cells the noise spreads,
    and the pooled estimate is farther off than the heuristic's (measured 19 against 5 mm);
    on clean data the two are about even (measured 0.28 against 0.42 mm pooled)."""
    noisy = {m: error(study, "noise", "cooperative", m, sigma=0.005) for m in ("consensus", "heuristic")}
    assert noisy["consensus"] > 2.0 * noisy["heuristic"]
    clean = {m: error(study, "noise", "cooperative", m) for m in ("consensus", "heuristic")}
    assert abs(clean["consensus"] - clean["heuristic"]) < 1e-3  # [m] within a millimetre


def test_range_noise_degrades_the_heuristic_gracefully(study):
    clean = error(study, "noise", "cooperative", "heuristic")
    noisy = error(study, "noise", "cooperative", "heuristic", sigma=0.005)
    assert noisy > 5 * clean  # noise on the extreme points moves the farthest pair
    assert noisy < 0.02  # but sigma_r = 5 mm still keeps the formation within 2 cm
    assert study.exact_error < 0.001


def test_tables_and_figure(study):
    table = robustness.median_table(study, "outliers")
    assert list(table.index) == [0.003]
    fig = robustness.plot_noise_study(study)
    assert len(fig.axes) == 2
    with pytest.raises(ValueError, match="sweep must be one of"):
        robustness.median_table(study, "bias")
    with pytest.raises(ValueError, match="reps must be a positive integer"):
        robustness.noise_study(reps=0)
