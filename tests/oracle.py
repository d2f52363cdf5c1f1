"""Independent methods that check the library's: the test oracles.

The library finds the heuristic's farthest pair on the convex hull by rotating calipers
(:mod:`formation_lib.ellipse`, :mod:`formation_lib.hull`); the oracle here is the paper's own
description, every pair of points (section IV-A: "computes the distance between all the
points"), O(n^2) in blocks. Both hand their tied candidates to the same tie rule
(``formation_lib.ellipse.choose_pair``): what is checked is the search, not the rule.

The tie rule chooses among tied pairs of vertices of the convex hull (the farthest pair is
always one; a tied pair a rounding shorter may end at a point inside an edge, which the hull
drops), and the largest b_i of eq. (20) is that of a vertex. Both facts hold in exact
arithmetic; in floating point a point inside an edge can round above a vertex (a length
that rounds alike, a b_i next to an end of the pair, ``ellipse.py``, "Conditioning"). So the
oracle takes both from the vertices of an exact hull of its own, in rational arithmetic
(:func:`exact_hull_vertices`), and checks the library's floating-point hull as well.
"""

from fractions import Fraction

import numpy as np

from formation_lib.ellipse import TIE_RTOL, choose_pair, ellipse_from_pair

_BLOCK = 2048  # rows per block of the pairwise search, to bound its memory


def exact_hull_vertices(points) -> np.ndarray:
    """Whether each of ``points`` (n, 2) is a vertex of their convex hull, in exact arithmetic.

    Andrew's monotone chain on the points as fractions; points on an edge are no vertices,
    repeated points all are if one is.
    """
    p = np.asarray(points, dtype=float)
    distinct = sorted({(Fraction(x), Fraction(y)) for x, y in p.tolist()})

    def left_turn(o, a, q):
        return (a[0] - o[0]) * (q[1] - o[1]) - (a[1] - o[1]) * (q[0] - o[0]) > 0

    def chain(rows):
        out = []
        for q in rows:
            while len(out) >= 2 and not left_turn(out[-2], out[-1], q):
                out.pop()
            out.append(q)
        return out

    vertices = set(chain(distinct) + chain(distinct[::-1])) if len(distinct) > 2 else set(distinct)
    return np.array([(Fraction(x), Fraction(y)) in vertices for x, y in p.tolist()])


def farthest_pair_all_pairs(points) -> tuple[int, int]:
    """Indices (i, j) of the farthest pair of ``points`` (n, 2) from all n (n - 1) / 2 pairs
    of hull vertices (:func:`exact_hull_vertices`)."""
    p = np.asarray(points, dtype=float)
    n = len(p)
    vertex = exact_hull_vertices(p)
    # Squared distances of coordinates shifted to >= 0 and scaled by a power of two to below 1.
    q = p - p.min(axis=0)
    q = np.ldexp(q, -int(np.frexp(q.max())[1])) if q.max() > 0.0 else q
    best, found = 0.0, []
    keep = 1.0 - 2.0 * TIE_RTOL
    for start in range(0, n, _BLOCK):
        blk = q[start : start + _BLOCK]
        d2 = (blk[:, None, 0] - q[None, :, 0]) ** 2 + (blk[:, None, 1] - q[None, :, 1]) ** 2
        d2[~vertex[start : start + _BLOCK]] = 0.0
        d2[:, ~vertex] = 0.0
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
    """The heuristic ellipse of section IV-A with the farthest pair from all pairs, and the
    b_i of the hull's vertices (:func:`exact_hull_vertices`)."""
    p = np.asarray(points, dtype=float)
    i, j = farthest_pair_all_pairs(p)
    vertex = exact_hull_vertices(p)
    index = np.cumsum(vertex) - 1  # of each vertex among the vertices
    return ellipse_from_pair(p[vertex], index[i], index[j], eps)
