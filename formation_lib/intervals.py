"""Confidence intervals of the rates the studies report (a claim holds in k of n starts).

A rate measured over a few hundred random starts is a binomial proportion; the studies give
it with its Wilson score interval (E. B. Wilson, "Probable inference, the law of succession,
and statistical inference", J. Am. Stat. Assoc. 22 (1927) 209-212), which, unlike the normal
approximation ``p +/- z sqrt(p (1 - p) / n)``, stays inside [0, 1] and does not collapse to a
point at 0 or n successes.
"""

from __future__ import annotations

import math

from . import _validate as check

#: Two-sided 95 % quantile of the standard normal distribution (1.96 to three digits).
Z95 = 1.959963984540054


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of ``successes`` out of ``n``: ``(low, high)``, each in [0, 1].

    Parameters
    ----------
    successes : int
        Trials that succeeded, 0 <= successes <= n.
    n : int
        Trials, >= 1.
    z : float
        The normal quantile of the interval's confidence, > 0; default 95 % two-sided.
    """
    n = check.integer("n", n, minimum=1)
    successes = check.integer("successes", successes, minimum=0, maximum=n)
    z = check.positive("z", z)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)
