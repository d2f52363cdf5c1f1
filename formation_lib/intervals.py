"""Confidence intervals for a fraction measured over a finite number of runs.

A study that counts in how many of ``n`` random starts a claim holds measures a binomial
proportion; with tens of starts its uncertainty is several times the resolution ``1 / n``
of the fraction. :func:`wilson` gives the Wilson score interval (E. B. Wilson, "Probable
inference, the law of succession, and statistical inference", J. Amer. Statist. Assoc. 22,
1927): unlike the normal ("Wald") interval it stays inside [0, 1] and does not collapse to
a point when every start, or none, succeeds, and its coverage stays close to the nominal
one down to a handful of starts (L. D. Brown, T. T. Cai and A. DasGupta, "Interval
estimation for a binomial proportion", Statist. Sci. 16, 2001).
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
