"""Convex hulls of range data: Andrew's monotone chain, incremental merging, the diameter.

The heuristic of section IV-A needs only the convex hull of the range data (see
:mod:`formation_lib.detection` for why), so the point stores keep the hull alone. Three
kernels do the work:

* :func:`monotone_chain` builds the hull of lexicographically sorted, distinct points, with
  an exact orientation test (:func:`orientation`), so that the hull is the exact convex hull
  of the floating-point points: no vertex is dropped because a cross product rounds to zero;
* :func:`sorted_union` merges a carried hull with a sample's new points in one pass: the
  hull's lower and upper chains are sorted runs already (a rigid motion keeps them sorted but
  for rounding near vertical edges, which is detected and repaired), so a step costs O(h);
* :func:`diameter` finds the largest distance of a convex polygon by rotating calipers.

:func:`convex_hull` is the validated function for any point set.
"""

from __future__ import annotations

import numpy as np

from . import _validate as check
from .jit import kernel

#: Shewchuk's bound on the rounding of a 2-D orientation determinant computed in floating
#: point (ccwerrboundA, "Adaptive precision floating-point arithmetic", 1997): a determinant
#: larger than this times the sum of its two products' magnitudes has the sign it shows.
_ORIENT_BOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53
_SPLITTER = 2.0**27 + 1.0  # Dekker's split of a double into two 26-bit halves


@kernel
def lex_less(ax, ay, bx, by):
    return ax < bx or (ax == bx and ay < by)


@kernel
def two_sum(a, b):
    """``a + b`` as ``(s, e)`` with ``s + e`` exact (Knuth)."""
    s = a + b
    bv = s - a
    return s, (a - (s - bv)) + (b - bv)


@kernel
def two_product(a, b):
    """``a * b`` as ``(p, e)`` with ``p + e`` exact (Dekker; exact unless it underflows)."""
    p = a * b
    c = _SPLITTER * a
    ahi = c - (c - a)
    alo = a - ahi
    c = _SPLITTER * b
    bhi = c - (c - b)
    blo = b - bhi
    return p, alo * blo - (((p - ahi * bhi) - alo * bhi) - ahi * blo)


@kernel
def product_terms(terms, k, a, b, c, d):
    """Append the exact terms of ``(a - b) (c - d)`` (eight floats) to ``terms`` at k."""
    s, e = two_sum(a, -b)
    t, f = two_sum(c, -d)
    for u, v in ((s, t), (s, f), (e, t), (e, f)):
        terms[k], terms[k + 1] = two_product(u, v)
        k += 2
    return k


@kernel
def sign_of_sum(terms, k):
    """The exact sign (-1, 0, 1) of the sum of ``terms[:k]``.

    The terms are added into a nonoverlapping expansion (Shewchuk's grow-expansion), whose
    largest nonzero component has the sign of the whole sum.
    """
    h = np.zeros(k)
    m = 0
    for t in range(k):
        q = terms[t]
        for c in range(m):
            q, h[c] = two_sum(q, h[c])
        h[m] = q
        m += 1
    for c in range(m - 1, -1, -1):
        if h[c] != 0.0:
            return 1 if h[c] > 0.0 else -1
    return 0


@kernel
def orientation(ox, oy, ax, ay, qx, qy):
    """The exact sign of the cross product ``(a - o) x (q - o)``: 1 for a left turn o, a, q.

    The floating-point determinant where its sign is certain (:data:`_ORIENT_BOUND`), which
    is almost always; the exact sum of its terms otherwise, for points (nearly) collinear.
    """
    left = (ax - ox) * (qy - oy)
    right = (ay - oy) * (qx - ox)
    det = left - right
    if abs(det) > _ORIENT_BOUND * (abs(left) + abs(right)):
        return 1 if det > 0.0 else -1
    return exact_orientation(ox, oy, ax, ay, qx, qy)


@kernel
def exact_orientation(ox, oy, ax, ay, qx, qy):
    """The sign of ``(a - o) x (q - o)`` from the exact sum of its terms (the rare path of
    :func:`orientation`, a kernel of its own so that the common path stays small enough to
    inline into the hull's loops)."""
    terms = np.empty(16)
    k = product_terms(terms, 0, ax, ox, qy, oy)
    k = product_terms(terms, k, -ay, -oy, qx, ox)
    return sign_of_sum(terms, k)


@kernel
def insertion_sort(x, y, lo, hi):
    """Sort rows lo..hi-1 lexicographically, in place; linear on (nearly) sorted input."""
    for i in range(lo + 1, hi):
        px, py = x[i], y[i]
        j = i - 1
        while j >= lo and lex_less(px, py, x[j], y[j]):
            x[j + 1], y[j + 1] = x[j], y[j]
            j -= 1
        x[j + 1], y[j + 1] = px, py


@kernel
def merge_runs(ax, ay, na, bx, by, nb, ox, oy):
    """Merge two sorted runs (na and nb rows) into ox/oy; returns the number of rows."""
    i, j, o = 0, 0, 0
    while i < na and j < nb:
        if lex_less(bx[j], by[j], ax[i], ay[i]):
            ox[o], oy[o] = bx[j], by[j]
            j += 1
        else:
            ox[o], oy[o] = ax[i], ay[i]
            i += 1
        o += 1
    while i < na:
        ox[o], oy[o] = ax[i], ay[i]
        i += 1
        o += 1
    while j < nb:
        ox[o], oy[o] = bx[j], by[j]
        j += 1
        o += 1
    return o


@kernel
def dedup(x, y, n):
    """Drop repeated rows of a sorted run (np.unique); returns the new length."""
    if n == 0:
        return 0
    u = 1
    for i in range(1, n):
        if x[i] != x[u - 1] or y[i] != y[u - 1]:
            x[u], y[u] = x[i], y[i]
            u += 1
    return u


@kernel
def half_chain(x, y, start, stop, step, sx, sy):
    """One half of the monotone chain over rows start, start + step, ... (stop excluded),
    kept in sx/sy; returns its length (its last vertex is the next half's first)."""
    m = 0
    for i in range(start, stop, step):
        qx, qy = x[i], y[i]
        while m >= 2:
            if orientation(sx[m - 2], sy[m - 2], sx[m - 1], sy[m - 1], qx, qy) > 0:
                break
            m -= 1
        sx[m], sy[m] = qx, qy
        m += 1
    return m


@kernel
def monotone_chain(x, y, n, hx, hy, sx, sy):
    """Andrew's monotone chain on sorted unique rows; the hull goes to hx/hy.

    The output is the lower chain then the upper chain, counter-clockwise; points on an edge
    (cross product exactly 0, :func:`orientation`) are dropped. Returns the hull's size and the index of its
    lexicographically largest vertex, where the lower chain ends (vertex 0 is the smallest).
    """
    if n <= 2:
        for i in range(n):
            hx[i], hy[i] = x[i], y[i]
        return n, max(n - 1, 0)
    h = 0
    m = half_chain(x, y, 0, n, 1, sx, sy)  # lower chain
    for i in range(m - 1):
        hx[h], hy[h] = sx[i], sy[i]
        h += 1
    split = h
    m = half_chain(x, y, n - 1, -1, -1, sx, sy)  # upper chain
    for i in range(m - 1):
        hx[h], hy[h] = sx[i], sy[i]
        h += 1
    return h, split


@kernel
def still_the_hull(hx, hy, n, split, nx, ny, m):
    """Whether the hull of a carried hull (n vertices) and m new points is that hull, vertex for
    vertex: :func:`monotone_chain` on their union would return it unchanged.

    It is so when every new point lies strictly inside (a left turn from every edge) and the
    carried vertices are still the chain's own output: strictly convex counter-clockwise
    (rounding in the rigid motion can flatten a corner), vertex 0 the lexicographically
    smallest and vertex ``split`` the largest. With the exact :func:`orientation` both tests
    are exact, so skipping the union and the chain changes nothing. The new points are tested
    first: a sample that moves the hull usually fails at its first point outside.
    """
    if n < 3:
        return False
    for q in range(m):
        px, py = nx[q], ny[q]
        for i in range(n):
            j = i + 1 if i + 1 < n else 0
            if orientation(hx[i], hy[i], hx[j], hy[j], px, py) <= 0:
                return False
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        k = j + 1 if j + 1 < n else 0
        if orientation(hx[i], hy[i], hx[j], hy[j], hx[k], hy[k]) <= 0:
            return False
        if i > 0 and lex_less(hx[i], hy[i], hx[0], hy[0]):
            return False
        if i != split and lex_less(hx[split], hy[split], hx[i], hy[i]):
            return False
    return True


@kernel
def hull_of(points):
    """The convex hull of a point set (n, 2): its vertices (h, 2), counter-clockwise from the
    lexicographically smallest, without collinear or repeated points.

    Lexicographic order in O(n log n) (a stable merge sort on y, then on x), then the
    monotone chain. One or two distinct points are returned as they are.
    """
    n = points.shape[0]
    by_y = np.argsort(points[:, 1], kind="mergesort")
    order = by_y[np.argsort(points[by_y, 0], kind="mergesort")]
    x = np.empty(n)
    y = np.empty(n)
    for i in range(n):
        x[i], y[i] = points[order[i], 0], points[order[i], 1]
    u = dedup(x, y, n)
    hx, hy, sx, sy = np.empty(u), np.empty(u), np.empty(u), np.empty(u)
    h, _ = monotone_chain(x, y, u, hx, hy, sx, sy)
    out = np.empty((h, 2))
    for i in range(h):
        out[i, 0], out[i, 1] = hx[i], hy[i]
    return out


@kernel
def sorted_union(hx, hy, n, split, nx, ny, m, *scratch):
    """Sorted unique rows of a carried hull (n vertices) and m new points, into ox/oy.

    The hull was built as its lower chain, vertex 0 to vertex ``split``, then its upper
    chain back: two sorted runs, and a rigid motion keeps them sorted but for rounding near
    vertical edges. They are merged with the sorted new points in one pass, dropping
    repeats as ``np.unique`` does. If the output goes out of order, a run was not sorted,
    and everything is insertion-sorted instead. ``scratch`` is six arrays with room for
    n + m rows, ``ax, ay, bx, by, ox, oy``: the first four are work space, the last two
    receive the rows. Returns the number of rows.
    """
    ax, ay, bx, by, ox, oy = scratch
    for i in range(m):
        ax[i], ay[i] = nx[i], ny[i]
    insertion_sort(ax, ay, 0, m)
    # Three runs: forwards from 0 to split, backwards from n-1 to split+1, and the new points.
    na = split + 1 if n > 0 else 0
    nb = n - na
    ia = 0
    ib = 0
    ic = 0
    u = 0
    ordered = True
    while ia < na or ib < nb or ic < m:
        src = -1
        qx = qy = 0.0
        if ia < na:
            qx, qy, src = hx[ia], hy[ia], 0
        if ib < nb and (src < 0 or lex_less(hx[n - 1 - ib], hy[n - 1 - ib], qx, qy)):
            qx, qy, src = hx[n - 1 - ib], hy[n - 1 - ib], 1
        if ic < m and (src < 0 or lex_less(ax[ic], ay[ic], qx, qy)):
            qx, qy, src = ax[ic], ay[ic], 2
        if src == 0:
            ia += 1
        elif src == 1:
            ib += 1
        else:
            ic += 1
        if u > 0 and lex_less(qx, qy, ox[u - 1], oy[u - 1]):
            ordered = False  # a run out of order
            break
        if u == 0 or qx != ox[u - 1] or qy != oy[u - 1]:
            ox[u], oy[u] = qx, qy
            u += 1
    if ordered:
        return u
    for i in range(n):
        bx[i], by[i] = hx[i], hy[i]
    insertion_sort(bx, by, 0, n)
    return dedup(ox, oy, merge_runs(bx, by, n, ax, ay, m, ox, oy))


@kernel
def diameter(qx, qy, n):
    """Largest squared distance of a convex polygon (CCW vertices) by rotating calipers, and its pair.

    For every edge (i, i+1) the vertex j farthest from its line (j only moves forwards) and
    its two neighbours are paired with the edge's ends; every diametral pair is antipodal,
    so it is among these candidates, and the neighbours cover parallel edges and rounding in
    the area test.
    """
    top = 0.0
    bp, bq = 0, 0
    j = 1
    for i in range(n):
        i1 = i + 1 if i + 1 < n else 0
        ex = qx[i1] - qx[i]
        ey = qy[i1] - qy[i]
        area = ex * (qy[j] - qy[i]) - ey * (qx[j] - qx[i])
        for _ in range(n):
            jn = j + 1 if j + 1 < n else 0
            ahead = ex * (qy[jn] - qy[i]) - ey * (qx[jn] - qx[i])
            if ahead > area:
                j, area = jn, ahead
            else:
                break
        jp = j - 1 if j > 0 else n - 1
        jn = j + 1 if j + 1 < n else 0
        for a in range(2):
            p = i if a == 0 else i1
            for b in range(3):
                q = jp if b == 0 else (j if b == 1 else jn)
                dx = qx[p] - qx[q]
                dy = qy[p] - qy[q]
                d2 = dx * dx + dy * dy
                if d2 > top:
                    top, bp, bq = d2, p, q
    return top, bp, bq


def convex_hull(points) -> np.ndarray:
    """Vertices of the convex hull of ``points`` (..., 2), counter-clockwise, without collinear
    or repeated points (:func:`hull_of`). One or two distinct points are returned as they are."""
    p = check.real_array("points", points, trailing=(2,), what="(..., 2)").reshape(-1, 2)
    return hull_of(np.ascontiguousarray(p))
