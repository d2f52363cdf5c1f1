"""The Wilson score interval against the published values of Newcombe (1998), Table I."""

import pytest

from formation_lib.intervals import wilson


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


def test_wilson_bounds_and_symmetry():
    assert wilson(10, 10)[1] == pytest.approx(1.0) and wilson(0, 10)[0] == 0.0
    lo, hi = wilson(3, 10)
    assert wilson(7, 10) == pytest.approx((1 - hi, 1 - lo))
    assert wilson(50, 100, z=2.576)[0] < wilson(50, 100)[0]  # 99 % is wider than 95 %


@pytest.mark.parametrize(
    ("args", "name"), [((5, 4), "successes"), ((-1, 4), "successes"), ((0, 0), "n"), ((1, 2, 0.0), "z")]
)
def test_wilson_bad_input(args, name):
    with pytest.raises(ValueError, match=f"^{name} must"):
        wilson(*args)
