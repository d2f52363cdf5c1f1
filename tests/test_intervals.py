"""The Wilson score interval: known values, its shape on arrays, and its bad input."""

import numpy as np
import pytest

from formation_lib.intervals import median_interval, wilson


@pytest.mark.parametrize(
    "successes, n, lo, hi",
    [
        (0, 10, 0.0, 0.27754),  # Brown, Cai and DasGupta (2001), and statsmodels' "wilson"
        (5, 10, 0.23659, 0.76341),
        (60, 60, 0.93983, 1.0),
        (1, 20, 0.00888, 0.23614),
        (17, 20, 0.63958, 0.94763),
    ],
)
def test_known_values(successes, n, lo, hi):
    got = wilson(successes, n)
    assert got == pytest.approx((lo, hi), abs=5e-5)
    assert isinstance(got[0], float) and isinstance(got[1], float)


def test_the_interval_holds_the_fraction_and_stays_in_the_unit_interval():
    n = np.arange(1, 81)
    for k in (np.zeros_like(n), n // 3, n):
        lo, hi = wilson(k, n)
        assert lo.shape == hi.shape == n.shape
        assert np.all((0.0 <= lo) & (lo <= k / n) & (k / n <= hi) & (hi <= 1.0))
    assert np.all(wilson(np.zeros_like(n), n)[0] == 0.0) and np.all(wilson(n, n)[1] == 1.0)
    a, b = wilson(30, 60), wilson(10, 20)
    assert b[1] - b[0] > a[1] - a[0]  # more starts, a narrower interval
    assert wilson(30, 60, z=2.576)[0] < a[0]  # 99 % is wider than 95 %


def test_bad_input_is_named_in_one_line():
    for args, message in [
        ((1, 0), "n must be >= 1"),
        ((11, 10), "successes must be in 0..n, got 11 of 10"),
        ((-1, 10), "successes must be in 0..n"),
        ((0.5, 10), "successes must hold whole numbers"),
        ((1, 2.5), "n must hold whole numbers"),
        ((np.array([1, 2]), np.array([3, 4, 5])), "successes and n must broadcast"),
        (("3", 10), "successes must be an array of numbers"),
    ]:
        with pytest.raises(ValueError, match=message) as info:
            wilson(*args)
        assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="z must be > 0"):
        wilson(1, 10, z=0.0)


@pytest.mark.parametrize(
    ("successes", "n", "low", "high"),
    [
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_matches_newcombe(successes, n, low, high):
    # R. G. Newcombe, "Two-sided confidence intervals for the single proportion: comparison of
    # seven methods", Statistics in Medicine 17 (1998) 857-872, Table I, method 3 (95 %)
    lo, hi = wilson(successes, n)
    assert lo == pytest.approx(low, abs=5e-5) and hi == pytest.approx(high, abs=5e-5)


def test_wilson_bounds_and_symmetry_published():
    assert wilson(10, 10)[1] == pytest.approx(1.0) and wilson(0, 10)[0] == 0.0
    lo, hi = wilson(3, 10)
    assert wilson(7, 10) == pytest.approx((1 - hi, 1 - lo))
    assert wilson(50, 100, z=2.576)[0] < wilson(50, 100)[0]  # 99 % is wider than 95 %


@pytest.mark.parametrize(
    ("args", "name"), [((5, 4), "successes"), ((-1, 4), "successes"), ((0, 0), "n"), ((1, 2, 0.0), "z")]
)
def test_wilson_bad_input_names_the_parameter(args, name):
    with pytest.raises(ValueError, match=f"^{name} must"):
        wilson(*args)


def test_median_interval_takes_the_binomial_ranks():
    """At n = 100 the 95 % interval is the 40th to the 61st value (the textbook's ranks), and it
    brackets the median whatever the order of the values."""
    x = np.arange(1.0, 101.0)
    assert median_interval(x) == (40.0, 61.0)
    assert median_interval(np.random.default_rng(1).permutation(x)) == (40.0, 61.0)
    assert median_interval([3.0, 1.0, 2.0]) == (1.0, 3.0)  # too few for 95 %: the whole range


def test_median_interval_covers_the_median_at_least_as_often_as_it_says():
    rng = np.random.default_rng(5)
    true_median = np.log(2.0)  # of the unit exponential
    covered = [
        lo <= true_median <= hi for lo, hi in (median_interval(rng.exponential(size=60)) for _ in range(2000))
    ]
    assert 0.95 <= np.mean(covered) <= 0.99


@pytest.mark.parametrize(
    ("args", "name"), [(([],), "values"), (([1.0, np.nan],), "values"), (([1.0], 1.0), "confidence")]
)
def test_median_interval_bad_input_names_the_parameter(args, name):
    with pytest.raises(ValueError, match=f"^{name} must"):
        median_interval(*args)
