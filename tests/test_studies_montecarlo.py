"""Monte Carlo study: seeded draws within their documented bounds, executors, the headline claim."""

from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from formation_lib import Scenario
from formation_lib.parameters import default_initial_poses
from formation_lib.studies import SerialExecutor, montecarlo, run_summaries


def test_draws_are_seeded_and_within_the_documented_bounds():
    dist = montecarlo.InitialConditions()
    a = montecarlo.random_scenarios(50, seed=4)
    b = montecarlo.random_scenarios(50, seed=4)
    assert [s.initial_poses for s in a] == [s.initial_poses for s in b]
    assert a[0].initial_poses != montecarlo.random_scenarios(1, seed=5)[0].initial_poses
    base = Scenario()
    nominal = np.asarray(default_initial_poses(base.formation, base.leader))
    poses = np.array([s.initial_poses for s in a])
    guesses = np.array([s.initial_guess for s in a])
    assert np.hypot(*(poses[..., :2] - nominal[:, :2]).transpose(2, 0, 1)).max() <= dist.start_radius
    assert np.abs(np.rad2deg(poses[..., 2] - nominal[:, 2])).max() <= dist.heading_spread_deg
    assert np.hypot(*guesses.transpose(2, 0, 1)).max() <= dist.guess_radius  # leader starts at 0


def test_executors_give_the_serial_results():
    runs = [s.replace(duration=3.0) for s in montecarlo.random_scenarios(3, seed=9)]
    runs += [s.replace(mode="separate") for s in runs]
    serial = run_summaries(runs, SerialExecutor())
    with ThreadPoolExecutor(2) as pool:
        assert run_summaries(runs, pool) == serial
    with ProcessPoolExecutor(2) as pool:
        assert run_summaries(runs, pool) == serial


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="n_runs must be a positive integer"):
        montecarlo.monte_carlo(0)
    with pytest.raises(ValueError, match="modes must be one of"):
        montecarlo.monte_carlo(2, modes=("pooled",))
    with pytest.raises(ValueError, match="executor must be a concurrent.futures.Executor"):
        run_summaries([Scenario(duration=0.1)], executor="local")
    with pytest.raises(ValueError, match="start_radius must be >= 0"):
        montecarlo.InitialConditions(start_radius=-1.0)


def test_cooperative_beats_separate_from_random_starts():
    """Headline: from random starts, cooperative detection beats separate detection in
    (nearly) every run and keeps the formation within 1 cm, where separate detection does not."""
    with ProcessPoolExecutor(2) as pool:
        mc = montecarlo.monte_carlo(12, modes=("separate", "cooperative"), executor=pool)
    assert montecarlo.cooperative_beats_separate(mc) >= 0.9
    table = montecarlo.summary_table(mc)
    assert table.loc["cooperative", "median [mm]"] < 10.0
    assert table.loc["separate", "median [mm]"] > 2 * table.loc["cooperative", "median [mm]"]
    fig = montecarlo.plot_error_distribution(mc)
    assert len(fig.axes[0].get_xticklabels()) == 2
