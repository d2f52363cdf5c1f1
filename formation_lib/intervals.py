"""Confidence intervals of the studies' rates."""

from __future__ import annotations

import math

from . import _validate as check


def wilson(successes, n, z=1.96) -> tuple[float, float]:
    """The Wilson score interval ``(lo, hi)`` of a binomial proportion ``successes / n``, each
    in [0, 1]; ``z`` is the normal quantile (1.96: a two-sided 95 % interval). Unlike the
    normal approximation it stays inside [0, 1] and is not empty at 0 or n successes."""
    n = check.integer("n", n, minimum=1)
    successes = check.integer("successes", successes, minimum=0, maximum=n)
    z = check.positive("z", z)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)
