"""Independent methods that check the library's: the test oracles.

The library finds the heuristic's farthest pair on the convex hull by rotating calipers
(:mod:`formation_lib.ellipse`, :mod:`formation_lib.hull`); the oracle here is the paper's own
description, every pair of points (section IV-A: "computes the distance between all the
points"), O(n^2) in blocks. Both hand their tied candidates to the same tie rule
(``formation_lib.ellipse.choose_pair``): what is checked is the search, not the rule.
"""

import numpy as np

from formation_lib.ellipse import TIE_RTOL, choose_pair, ellipse_from_pair

_BLOCK = 2048  # rows per block of the pairwise search, to bound its memory


def farthest_pair_all_pairs(points) -> tuple[int, int]:
    """Indices (i, j) of the farthest pair of ``points`` (n, 2) from all n (n - 1) / 2 pairs."""
    p = np.asarray(points, dtype=float)
    n = len(p)
    # Squared distances of coordinates shifted to >= 0 and scaled by a power of two to below 1.
    q = p - p.min(axis=0)
    q = np.ldexp(q, -int(np.frexp(q.max())[1])) if q.max() > 0.0 else q
    best, found = 0.0, []
    keep = 1.0 - 2.0 * TIE_RTOL
    for start in range(0, n, _BLOCK):
        blk = q[start : start + _BLOCK]
        d2 = (blk[:, None, 0] - q[None, :, 0]) ** 2 + (blk[:, None, 1] - q[None, :, 1]) ** 2
        best = max(best, float(d2.max()))
        if best == 0.0:
            continue
        ii, jj = np.nonzero(d2 >= best * keep)
        ii = ii + start
        upper = ii < jj
        found.append((ii[upper], jj[upper], d2[ii[upper] - start, jj[upper]]))
    if best == 0.0:
        return 0, 0
    ii = np.concatenate([f[0] for f in found])
    jj = np.concatenate([f[1] for f in found])
    d2 = np.concatenate([f[2] for f in found])
    tied = d2 >= best * keep
    x, y = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])
    i, j = choose_pair(x, y, n, np.ascontiguousarray(ii[tied]), np.ascontiguousarray(jj[tied]))
    return int(i), int(j)


def heuristic_all_pairs(points, eps=1e-9):
    """The heuristic ellipse of section IV-A with the farthest pair from all pairs."""
    i, j = farthest_pair_all_pairs(points)
    return ellipse_from_pair(points, i, j, eps)
