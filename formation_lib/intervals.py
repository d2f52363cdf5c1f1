"""Confidence intervals for a fraction measured over a finite number of runs.

A study that counts in how many of ``n`` random starts a claim holds measures a binomial
proportion; with tens of starts its uncertainty is several times the resolution ``1 / n``
of the fraction. :func:`wilson` gives the Wilson score interval (E. B. Wilson, "Probable
inference, the law of succession, and statistical inference", J. Amer. Statist. Assoc. 22,
1927): unlike the normal ("Wald") interval it stays inside [0, 1] and does not collapse to
a point when every start, or none, succeeds, and its coverage stays close to the nominal
one down to a handful of starts (L. D. Brown, T. T. Cai and A. DasGupta, "Interval
estimation for a binomial proportion", Statist. Sci. 16, 2001). :func:`median_interval`
gives the distribution-free interval of a median, from the sample's order statistics.
"""

from __future__ import annotations

import numpy as np

from . import _validate as check


def wilson(successes, n, z: float = 1.96):
    """The Wilson score interval of the fraction ``successes / n``.

    Parameters
    ----------
    successes : int or array of int
        How many of the ``n`` trials succeeded, each in 0..n.
    n : int or array of int
        Trials, each >= 1; broadcast against ``successes``.
    z : float
        The normal quantile of the interval: 1.96 (the default) for 95 %, 2.576 for 99 %.

    Returns
    -------
    (lo, hi) : tuple of float, or of arrays of the broadcast shape
        0 <= lo <= successes / n <= hi <= 1; lo is exactly 0 when no trial succeeded, hi
        exactly 1 when every trial did.

    Raises
    ------
    ValueError
        In one line naming the parameter: ``n`` < 1, ``successes`` outside 0..n, a count
        that is not a whole number, or ``z`` not positive.
    """
    z = check.positive("z", z)
    k = check.real_array("successes", successes)
    m = check.real_array("n", n)
    for name, a in (("successes", k), ("n", m)):
        if np.any(a != np.round(a)):
            raise ValueError(f"{name} must hold whole numbers, got {float(a[a != np.round(a)].flat[0])!r}")
    if np.any(m < 1):
        raise ValueError(f"n must be >= 1, got {int(np.min(m))}")
    try:
        k, m = np.broadcast_arrays(k, m)
    except ValueError:
        raise ValueError(f"successes and n must broadcast, got shapes {k.shape} and {m.shape}") from None
    if np.any((k < 0) | (k > m)):
        bad = (k < 0) | (k > m)
        raise ValueError(f"successes must be in 0..n, got {int(k[bad].flat[0])} of {int(m[bad].flat[0])}")
    p = k / m
    z2 = z * z
    centre = (p + z2 / (2 * m)) / (1 + z2 / m)
    half = z / (1 + z2 / m) * np.sqrt(p * (1 - p) / m + z2 / (4 * m * m))
    lo = np.where(k == 0, 0.0, np.clip(centre - half, 0.0, 1.0))
    hi = np.where(k == m, 1.0, np.clip(centre + half, 0.0, 1.0))
    if lo.ndim == 0:
        return float(lo), float(hi)
    return lo, hi


def median_interval(values, confidence: float = 0.95) -> tuple[float, float]:
    """A distribution-free confidence interval of the median of ``values``.

    The order statistics ``x_(j) <= x_(n+1-j)`` of the sorted sample bracket the population's
    median unless fewer than ``j`` of the ``n`` values fall on one side of it, which happens
    with probability ``2 P(B < j)`` for ``B ~ Binomial(n, 1/2)`` whatever the distribution
    (the interval of a quantile: W. J. Conover, *Practical Nonparametric Statistics*, 3rd ed.,
    Wiley 1999, chapter 3);
    ``j`` is the largest rank that keeps the coverage at least ``confidence``. No resampling,
    so the same values give the same interval on any machine.

    Parameters
    ----------
    values : array_like of float
        The sample, at least one finite value; NaN is refused.
    confidence : float
        The least coverage, in (0, 1): 0.95 by default.

    Returns
    -------
    (lo, hi) : tuple of float
        ``lo <= median(values) <= hi``. A sample too small for the coverage (fewer than 6
        values at 95 %) gives its whole range, whose coverage ``1 - 2^(1-n)`` is less.
    """
    from scipy.stats import binom

    x = np.sort(check.real_array("values", values, shape=(None,), what="(n,), a sample"))
    if x.size == 0:
        raise ValueError("values must hold at least one value")
    level = check.finite("confidence", confidence)
    if not 0.0 < level < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {level!r}")
    n = x.size
    # binom.ppf(q) is the least k with P(B <= k) >= q, so P(B <= j - 1) < q for j = k: the
    # largest such j but where P(B <= k) = q exactly; at least 1, the sample's range
    j = max(int(binom.ppf((1.0 - level) / 2.0, n, 0.5)), 1)
    return float(x[j - 1]), float(x[n - j])
