"""Compiled kernels of the fast engine: the closed loop of :mod:`formation_lib.simulation`.

Every function here is the compiled twin of a reference function, written with the same
operations in the same order (same sums, same products, same branches), so that the two
engines differ only where the compiled code calls the C library's ``exp``, ``atan2``,
``asin`` and ``hypot`` while NumPy uses its own vectorised versions (a few units in the last
place). The twins are named in each docstring; ``tests/test_fast_engine.py`` holds them to
1e-9 m.

Detection keeps the reference's semantics exactly: the store is the convex hull of all the
points, rebuilt from the old hull and the new points by Andrew's monotone chain in
lexicographic order (:func:`formation_lib.detection.convex_hull`), and the heuristic ellipse
is taken on the hull (:func:`formation_lib.detection.hull_ellipse`) with the reference's tie
rule (pairs within ``TIE_RTOL`` of the farthest; several such go to the reference's own
choice, called back in Python). Two things make a step cost O(h) in the hull size h rather
than O(h log h) or O(h^2):

* the carried hull is still a convex polygon, so its vertices form two chains that are
  sorted already (but for rounding): they are merged with the few new points in one pass
  instead of being sorted from scratch;
* the farthest distance comes from rotating calipers over the antipodal pairs of the hull
  (all pairs on small hulls, where that is cheaper), and only vertices that can end a tied
  pair are paired (:func:`farthest_pair_hull`).

The kernels release the GIL (``nogil``), so threads can run simulations side by side, and
are cached on disk (``cache=True``) so that only the first use on a machine compiles them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, objmode

from .ellipse import TIE_RTOL

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}

_SMALL_TURN = 1e-6  # [rad] as kinematics._SMALL_TURN
_PARALLEL = 1e-15  # as in sensing.cast_rays
_D_S_MIN = 1e-9  # [m] as controller.D_S_MIN
_BRUTE_MAX = 24  # hulls up to this size: all pairs (cheaper than calipers)
_WINDOWS_MIN = 200  # and above this, only vertices in angular windows (see farthest_pair_hull)
_WINDOW_SLACK = 1e-7  # [rad] margin of the angular windows of farthest_pair_hull, far above rounding


# --------------------------------------------------------------------------- kinematics


@njit(**_JIT)
def wrap(a):
    """Twin of :func:`formation_lib.kinematics.wrap_angle` for a float."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@njit(**_JIT)
def arc(theta, v, omega, dt):
    """Twin of :func:`formation_lib.kinematics.arc_displacement` for floats."""
    dtheta = omega * dt
    half = 0.5 * dtheta
    if abs(half) < _SMALL_TURN:
        ratio = 1.0 - half * half / 6.0
    else:
        ratio = math.sin(half) / half
    chord = v * dt * ratio
    mid = theta + half
    return chord * math.cos(mid), chord * math.sin(mid), dtheta


@njit(**_JIT)
def leader_poses(start, v, omega, dt):
    """The leader's poses, shape (T, 3): twin of the loop of ``leader.leader_trajectory``."""
    T = v.shape[0]
    pose = np.empty((T, 3))
    pose[0, 0], pose[0, 1], pose[0, 2] = start[0], start[1], start[2]
    for k in range(T - 1):
        dx, dy, dth = arc(pose[k, 2], v[k], omega[k], dt)
        pose[k + 1, 0] = pose[k, 0] + dx
        pose[k + 1, 1] = pose[k, 1] + dy
        pose[k + 1, 2] = wrap(pose[k, 2] + dth)
    return pose


# --------------------------------------------------------------------------- convex hull


@njit(**_JIT)
def _lex_less(ax, ay, bx, by):
    return ax < bx or (ax == bx and ay < by)


@njit(**_JIT)
def _insertion_sort(x, y, lo, hi):
    """Sort rows lo..hi-1 lexicographically, in place; linear on (nearly) sorted input."""
    for i in range(lo + 1, hi):
        px, py = x[i], y[i]
        j = i - 1
        while j >= lo and _lex_less(px, py, x[j], y[j]):
            x[j + 1], y[j + 1] = x[j], y[j]
            j -= 1
        x[j + 1], y[j + 1] = px, py


@njit(**_JIT)
def _merge(ax, ay, a0, a1, bx, by, b0, b1, ox, oy, o0):
    """Merge two sorted runs into ox/oy from o0; returns the end index."""
    i, j, o = a0, b0, o0
    while i < a1 and j < b1:
        if _lex_less(bx[j], by[j], ax[i], ay[i]):
            ox[o], oy[o] = bx[j], by[j]
            j += 1
        else:
            ox[o], oy[o] = ax[i], ay[i]
            i += 1
        o += 1
    while i < a1:
        ox[o], oy[o] = ax[i], ay[i]
        i += 1
        o += 1
    while j < b1:
        ox[o], oy[o] = bx[j], by[j]
        j += 1
        o += 1
    return o


@njit(**_JIT)
def _dedup(x, y, n):
    """Drop repeated rows of a sorted run (np.unique); returns the new length."""
    if n == 0:
        return 0
    u = 1
    for i in range(1, n):
        if x[i] != x[u - 1] or y[i] != y[u - 1]:
            x[u], y[u] = x[i], y[i]
            u += 1
    return u


@njit(**_JIT)
def _half_chain(x, y, start, stop, step, sx, sy):
    """One half of the monotone chain over rows start, start + step, ... (stop excluded),
    kept in sx/sy; returns its length (its last vertex is the next half's first)."""
    m = 0
    for i in range(start, stop, step):
        qx, qy = x[i], y[i]
        while m >= 2:
            ox, oy, ax, ay = sx[m - 2], sy[m - 2], sx[m - 1], sy[m - 1]
            if (ax - ox) * (qy - oy) - (ay - oy) * (qx - ox) > 0.0:
                break
            m -= 1
        sx[m], sy[m] = qx, qy
        m += 1
    return m


@njit(**_JIT)
def _chain(x, y, n, hx, hy, sx, sy):
    """Andrew's monotone chain on sorted unique rows; the hull goes to hx/hy.

    Twin of the body of :func:`formation_lib.detection.convex_hull` (same cross product,
    same ``> 0`` test, same order of the output: lower chain then upper chain). Returns the
    hull's size and the index of its lexicographically largest vertex, where the lower
    chain ends (vertex 0 is the smallest).
    """
    if n <= 2:
        for i in range(n):
            hx[i], hy[i] = x[i], y[i]
        return n, max(n - 1, 0)
    h = 0
    m = _half_chain(x, y, 0, n, 1, sx, sy)  # lower chain
    for i in range(m - 1):
        hx[h], hy[h] = sx[i], sy[i]
        h += 1
    split = h
    m = _half_chain(x, y, n - 1, -1, -1, sx, sy)  # upper chain
    for i in range(m - 1):
        hx[h], hy[h] = sx[i], sy[i]
        h += 1
    return h, split


@njit(**_JIT)
def convex_hull(points):
    """Twin of :func:`formation_lib.detection.convex_hull` for any point set (n, 2).

    Lexicographic order in O(n log n) (a stable merge sort on y, then on x), then the
    monotone chain.
    """
    n = points.shape[0]
    by_y = np.argsort(points[:, 1], kind="mergesort")
    order = by_y[np.argsort(points[by_y, 0], kind="mergesort")]
    x = np.empty(n)
    y = np.empty(n)
    for i in range(n):
        x[i], y[i] = points[order[i], 0], points[order[i], 1]
    u = _dedup(x, y, n)
    hx, hy, sx, sy = np.empty(u), np.empty(u), np.empty(u), np.empty(u)
    h, _ = _chain(x, y, u, hx, hy, sx, sy)
    out = np.empty((h, 2))
    for i in range(h):
        out[i, 0], out[i, 1] = hx[i], hy[i]
    return out


@njit(**_JIT)
def _sorted_union(hx, hy, n, split, nx, ny, m, ax, ay, bx, by, ox, oy):
    """Sorted unique rows of a carried hull (n vertices) and m new points, into ox/oy.

    The hull was built as its lower chain, vertex 0 to vertex ``split``, then its upper
    chain back: two sorted runs, and a rigid motion keeps them sorted but for rounding near
    vertical edges. They are merged with the sorted new points in one pass, dropping
    repeats as ``np.unique`` does. If the output goes out of order, a run was not sorted,
    and everything is insertion-sorted instead. Returns the number of rows; ax..by are
    scratch space.
    """
    for i in range(m):
        ax[i], ay[i] = nx[i], ny[i]
    _insertion_sort(ax, ay, 0, m)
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
        if ib < nb and (src < 0 or _lex_less(hx[n - 1 - ib], hy[n - 1 - ib], qx, qy)):
            qx, qy, src = hx[n - 1 - ib], hy[n - 1 - ib], 1
        if ic < m and (src < 0 or _lex_less(ax[ic], ay[ic], qx, qy)):
            qx, qy, src = ax[ic], ay[ic], 2
        if src == 0:
            ia += 1
        elif src == 1:
            ib += 1
        else:
            ic += 1
        if u > 0 and _lex_less(qx, qy, ox[u - 1], oy[u - 1]):
            ordered = False  # a run out of order
            break
        if u == 0 or qx != ox[u - 1] or qy != oy[u - 1]:
            ox[u], oy[u] = qx, qy
            u += 1
    if ordered:
        return u
    for i in range(n):
        bx[i], by[i] = hx[i], hy[i]
    _insertion_sort(bx, by, 0, n)
    return _dedup(ox, oy, _merge(bx, by, 0, n, ax, ay, 0, m, ox, oy, 0))


# --------------------------------------------------------------------------- heuristic ellipse


def _choose_reference(p, ii, jj):
    """The reference's choice among tied pairs, :func:`formation_lib.ellipse._choose` (Python)."""
    from .ellipse import _choose

    i, j = _choose(p, ii, jj)
    return i, j


@njit(cache=True, error_model="numpy")  # holds the GIL for the call back
def _choose(x, y, n, ii, jj):
    with objmode(i="int64", j="int64"):
        p = np.column_stack([x[:n], y[:n]])
        i, j = _choose_reference(p, ii, jj)
    return i, j


@njit(**_JIT)
def _antipodal_max(qx, qy, n):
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
        for _ in range(n):
            jn = j + 1 if j + 1 < n else 0
            if ex * (qy[jn] - qy[i]) - ey * (qx[jn] - qx[i]) > ex * (qy[j] - qy[i]) - ey * (qx[j] - qx[i]):
                j = jn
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


@njit(**_JIT)
def _pairs(qx, qy, n, ws, m, windowed, mode, thr, ii, jj):
    """Go through the candidate pairs (i < j) of :func:`farthest_pair_hull`.

    ``mode`` 0: the largest squared distance; 1: the number of pairs at ``thr`` or more and
    the last of them; 2: those pairs into ``ii, jj``. Without windows, the pairs of the m
    selected vertices ``ws[2]``; with them, each selected vertex i against the vertices
    whose angle about the centre (``ws[3]``, increasing along the polygon) lies in its
    window (start ``ws[4]``, length ``ws[5]``, or everything if the length is negative).
    """
    sel, phi, lo, wl = ws[2], ws[3], ws[4], ws[5]
    two_pi = 2.0 * np.pi
    best = 0.0
    count = 0
    bi, bj = 0, 0
    for a in range(m):
        i = int(sel[a])
        if windowed and wl[a] >= 0.0:
            k0 = np.searchsorted(phi[:n], lo[a]) - 2
            steps = n
        else:
            k0 = 0
            steps = n if windowed else m
        for t in range(steps):
            if windowed:
                k = (k0 + t) % n
                if wl[a] >= 0.0:
                    d = (phi[k] - lo[a]) % two_pi
                    if d > wl[a] + _WINDOW_SLACK and d < two_pi - _WINDOW_SLACK:
                        if t > 2:
                            break
                        continue
                j = k
            else:
                j = int(sel[t])
            if j <= i:
                continue
            dx = qx[i] - qx[j]
            dy = qy[i] - qy[j]
            d2 = dx * dx + dy * dy
            if mode == 0:
                best = max(best, d2)
            elif d2 >= thr:
                if mode == 2:
                    ii[count], jj[count] = i, j
                count += 1
                bi, bj = i, j
    return best, count, bi, bj


@njit(**_JIT)
def farthest_pair_hull(x, y, n, ws):
    """Twin of :func:`formation_lib.ellipse.farthest_pair` on a convex polygon (CCW vertices).

    The same scaled coordinates and the same tie rule: the pairs within ``TIE_RTOL`` of the
    largest distance are tied; one is the answer (smaller point first), several go to the
    reference's own choice (:func:`formation_lib.ellipse._choose`, called back in Python;
    rare). Small polygons (``_BRUTE_MAX``) try all pairs. Larger ones take the largest
    distance from rotating calipers and then pair only what can be tied. About a centre (the
    middle of the longest pair), a vertex at radius r_i and one at r_j <= R at an angle D
    apart are sqrt(r_i^2 + r_j^2 - 2 r_i r_j cos D) apart, so an end of a tied pair (at
    least L long) has r_i + R >= L, and only such vertices are paired. Above
    ``_WINDOWS_MIN`` vertices (round sets, where most pass that test) the partners are also
    restricted to cos D <= (r_i^2 + R^2 - L^2) / (2 r_i R), a window of angles opposite
    each vertex, found by bisection (the angles increase along the polygon; if they do not,
    the centre lies on the boundary and the windows are given up). ``ws`` is scratch space
    of at least (6, n).
    """
    if n == 1:
        return 0, 0
    qx, qy, sel = ws[0], ws[1], ws[2]
    xmin, ymin = x[0], y[0]
    for i in range(1, n):
        xmin = min(xmin, x[i])
        ymin = min(ymin, y[i])
    qmax = 0.0
    for i in range(n):
        qx[i] = x[i] - xmin
        qy[i] = y[i] - ymin
        qmax = max(qmax, qx[i], qy[i])
    if qmax == 0.0:
        return 0, 0
    scale = math.ldexp(1.0, -math.frexp(qmax)[1])  # a power of two: exact, as np.ldexp
    for i in range(n):
        qx[i] = qx[i] * scale
        qy[i] = qy[i] * scale
    keep = 1.0 - 2.0 * TIE_RTOL
    m = 0
    windowed = n > _WINDOWS_MIN
    if n <= _BRUTE_MAX:
        for i in range(n):
            sel[i] = i
        m = n
    else:
        phi, lo, wl = ws[3], ws[4], ws[5]
        top, p, q = _antipodal_max(qx, qy, n)
        # The centre: the middle of the longest pair (tight windows for round sets); if the
        # angles about it do not increase along the polygon (a centre on its boundary), the
        # windows are given up: the bound on radii holds about any centre.
        cx = 0.5 * (qx[p] + qx[q])
        cy = 0.5 * (qy[p] + qy[q])
        big_r = 0.0
        for i in range(n):  # radii about the centre (in lo for now)
            lo[i] = math.sqrt((qx[i] - cx) ** 2 + (qy[i] - cy) ** 2)
            big_r = max(big_r, lo[i])
        if windowed:
            for i in range(n):  # angles from vertex 0's, in [0, 2 pi)
                phi[i] = math.atan2(qy[i] - cy, qx[i] - cx)
            for i in range(n - 1, -1, -1):
                phi[i] = (phi[i] - phi[0]) % (2.0 * np.pi)
            for i in range(1, n):
                if phi[i] < phi[i - 1]:
                    windowed = False
                    break
        big_r *= 1.0 + 1e-9
        length = math.sqrt(keep * top) * (1.0 - 1e-9)  # a tied pair is at least this long
        for i in range(n):
            r = lo[i]
            if r + big_r < length:
                continue
            # m <= i: the slots overwrite radii already used
            sel[m] = i
            if windowed:
                c = (r * r + big_r * big_r - length * length) / (2.0 * r * big_r) if r > 0.0 else 2.0
                half = math.acos(min(c, 1.0)) - _WINDOW_SLACK if c < 1.0 else -1.0
                if half > 0.0:
                    lo[m] = (phi[i] + half) % (2.0 * np.pi)
                    wl[m] = 2.0 * np.pi - 2.0 * half
                else:
                    wl[m] = -1.0  # every vertex
            m += 1
    none = np.empty(0, dtype=np.int64)
    best, _, _, _ = _pairs(qx, qy, n, ws, m, windowed, 0, 0.0, none, none)
    _, count, bi, bj = _pairs(qx, qy, n, ws, m, windowed, 1, best * keep, none, none)
    if count > 1:
        ii = np.empty(count, dtype=np.int64)
        jj = np.empty(count, dtype=np.int64)
        _pairs(qx, qy, n, ws, m, windowed, 2, best * keep, ii, jj)
        order = np.argsort(ii * n + jj)  # the reference lists pairs row by row
        return _choose(x, y, n, ii[order], jj[order])
    if _lex_less(x[bj], y[bj], x[bi], y[bi]):
        bi, bj = bj, bi
    return bi, bj


@njit(**_JIT)
def _reach(x, y, n, pax, pay, pbx, pby):
    """The largest distance (hypot) of any vertex from either end of the pair.

    Squared distances find the few candidates (within a relative 1e-12 of the largest, far
    above rounding); only those are measured with hypot, as the reference measures all.
    """
    top = 0.0
    for q in range(n):
        top = max(top, (x[q] - pax) ** 2 + (y[q] - pay) ** 2, (x[q] - pbx) ** 2 + (y[q] - pby) ** 2)
    low = top * (1.0 - 1e-12)
    reach = 0.0
    for q in range(n):
        if (x[q] - pax) ** 2 + (y[q] - pay) ** 2 >= low:
            reach = max(reach, math.hypot(x[q] - pax, y[q] - pay))
        if (x[q] - pbx) ** 2 + (y[q] - pby) ** 2 >= low:
            reach = max(reach, math.hypot(x[q] - pbx, y[q] - pby))
    return reach


@njit(**_JIT)
def ellipse_from_pair(x, y, n, i, j, eps, out):
    """Twin of :func:`formation_lib.ellipse.ellipse_from_pair`; writes (h, k, a, b, angle)."""
    pax, pay, pbx, pby = x[i], y[i], x[j], y[j]
    cx = 0.5 * (pax + pbx)
    cy = 0.5 * (pay + pby)
    half = 0.5 * math.hypot(pbx - pax, pby - pay)
    a1 = max(half, _reach(x, y, n, pax, pay, pbx, pby) - half)
    if a1 == 0.0:
        out[0], out[1], out[2], out[3], out[4] = cx, cy, 0.0, 0.0, 0.0
        return
    omega = math.atan2(pby - pay, pbx - pax)
    c, s = math.cos(omega), math.sin(omega)
    top = -1.0
    for q in range(n):
        rx = x[q] - cx
        ry = y[q] - cy
        xq = c * rx + s * ry
        yq = -s * rx + c * ry
        if abs(yq) > eps:
            xk = abs(xq) / a1
            yk = abs(yq) / a1
            den = max((1.0 - xk) * (1.0 + xk), yk * yk / 3.0)
            top = max(top, yk / math.sqrt(den))
    a2 = top * a1 if top >= 0.0 else 0.0
    if a1 >= a2:
        a, b, angle = a1, a2, omega
    else:
        a, b, angle = a2, a1, omega + 0.5 * np.pi
    out[0], out[1], out[2], out[3] = cx, cy, a, b
    out[4] = (angle + 0.5 * np.pi) % np.pi - 0.5 * np.pi


@njit(**_JIT)
def hull_ellipse(hull, eps):
    """Twin of :func:`formation_lib.detection.hull_ellipse`: (h, k, a, b, angle) of a hull."""
    n = hull.shape[0]
    x = np.ascontiguousarray(hull[:, 0])
    y = np.ascontiguousarray(hull[:, 1])
    i, j = farthest_pair_hull(x, y, n, np.empty((6, n)))
    out = np.empty(5)
    ellipse_from_pair(x, y, n, i, j, eps, out)
    return out


@njit(**_JIT)
def heuristic_ellipse(points, eps):
    """The heuristic ellipse of any point set, eqs. (20)-(22): hull, calipers, largest b_i."""
    return hull_ellipse(convex_hull(points), eps)


# --------------------------------------------------------------------------- point stores


@njit(**_JIT)
def _grow(a, size):
    if a.shape[-1] >= size:
        return a
    cap = max(size, 2 * a.shape[-1])
    b = np.empty(a.shape[:-1] + (cap,))
    b[..., : a.shape[-1]] = a
    return b


@njit(**_JIT)
def store_update(s, hx, hy, hn, hs, npts, nx, ny, m, current, ws):
    """One sample's points into store s; twin of :meth:`detection.PointStore.add`.

    ``hx, hy`` (stores, cap) hold the hulls, ``hn`` their sizes and ``hs`` the index of
    their largest vertex (see :func:`_chain`), ``npts`` the points gathered (n_data); ``ws``
    (6, cap) is scratch space. The arrays must have room for hn[s] + m rows. Returns whether
    the stored hull changed.
    """
    n_old = hn[s]
    if current:
        changed = m > 0 or n_old > 0
        npts[s] = m
        if m == 0:
            hn[s] = 0
            return changed
        u = _sorted_union(hx[s], hy[s], 0, 0, nx, ny, m, ws[0], ws[1], ws[2], ws[3], ws[4], ws[5])
        hn[s], hs[s] = _chain(ws[4], ws[5], u, hx[s], hy[s], ws[0], ws[1])
        return changed
    if m == 0:
        return False
    npts[s] += m
    u = _sorted_union(hx[s], hy[s], n_old, hs[s], nx, ny, m, ws[0], ws[1], ws[2], ws[3], ws[4], ws[5])
    h, split = _chain(ws[4], ws[5], u, ws[2], ws[3], ws[0], ws[1])
    changed = h != n_old
    if not changed:
        for i in range(h):
            if ws[2, i] != hx[s, i] or ws[3, i] != hy[s, i]:
                changed = True
                break
    if changed:
        for i in range(h):
            hx[s, i], hy[s, i] = ws[2, i], ws[3, i]
        hn[s], hs[s] = h, split
    return changed


@njit(**_JIT)
def store_ellipse(s, hx, hy, hn, eps, out, ws):
    """The heuristic ellipse of store s's hull into out (h, k, a, b, angle); ws: scratch."""
    n = hn[s]
    x, y = hx[s], hy[s]
    i, j = farthest_pair_hull(x, y, n, ws)
    ellipse_from_pair(x, y, n, i, j, eps, out)


@njit(**_JIT)
def store_carry(s, hx, hy, hn, cx, cy, dx, dy, dth):
    """Twin of :meth:`detection.PointStore.carry`: rotate about (cx, cy) by dth, then shift."""
    n = hn[s]
    if n == 0:
        return
    c, sn = math.cos(dth), math.sin(dth)
    for i in range(n):
        rx = hx[s, i] - cx
        ry = hy[s, i] - cy
        hx[s, i] = (c * rx - sn * ry + cx) + dx
        hy[s, i] = (sn * rx + c * ry + cy) + dy


# --------------------------------------------------------------------------- the closed loop


@njit(**_JIT)
def closed_loop(
    lpose,  # (T, 3) leader poses
    lv,  # (T,) leader speed [m/s]
    lw,  # (T,) leader turn rate [rad/s]
    carry,  # (T, 3) leader's arc displacement (dx, dy, dtheta) over each sample
    v_s,  # (T, N) node speeds
    beta,  # (T, N) node headings relative to the leader's
    target,  # (T, N, 2) true secondary targets
    pose0,  # (N, 3) initial poses
    est0,  # (stores, 2) initial guesses
    directions,  # (m,) beam directions [rad]
    radius,
    max_range,
    half_x,  # [m] half the leader's body along its heading
    half_y,  # [m] and across it
    D,  # (N,)
    phi,  # (N,)
    v_max,
    sigma,
    k_p,
    dt,
    sensing,  # bool: not the exact mode
    cooperative,  # bool: one pooled store
    current,  # bool: memory="current"
    min_points,
    eps,
    noisy,  # bool: draw noise and outliers from rng
    rng,
    noise_std,
    outlier_prob,
    out_pose,  # (T, N, 3)
    out_est,  # (T, N, 2)
    out_d,  # (T, N)
    out_eth,  # (T, N)
    out_tt,  # (T, N)
    out_v,  # (T, N)
    out_w,  # (T, N)
    out_ell,  # (T, N, 5)
    out_np,  # (T, N) int64
    out_sat,  # (T, N) bool
):
    """The closed loop of :func:`formation_lib.simulation.simulate`, sample by sample."""
    T = lpose.shape[0]
    N = pose0.shape[0]
    M = directions.shape[0]
    S = est0.shape[0]
    reach = radius + max_range + half_x + half_y  # beyond this no beam can touch the body

    pose = pose0.copy()
    est = est0.copy()
    ell = np.full((S, 5), np.nan)
    sp_prev = np.full(N, np.nan)
    w_prev = np.zeros(N)
    sp = np.empty(N)
    wcmd = np.empty(N)
    vcmd = np.empty(N)

    cap = 64
    hx = np.empty((S, cap))
    hy = np.empty((S, cap))
    hn = np.zeros(S, dtype=np.int64)
    hs = np.zeros(S, dtype=np.int64)
    npts = np.zeros(S, dtype=np.int64)
    ws = np.empty((6, cap + N * M))
    ranges = np.empty((N, M))
    ux = np.empty((N, M))
    uy = np.empty((N, M))
    ox = np.empty((N, M))
    oy = np.empty((N, M))
    gauss = np.empty((N, M))
    draw = np.empty((N, M))
    spur = np.empty((N, M))
    px = np.empty(N * M)
    py = np.empty(N * M)
    ebuf = np.empty(5)

    for k in range(T):
        lx, ly, lth = lpose[k, 0], lpose[k, 1], lpose[k, 2]
        if sensing:
            # sensing.cast_rays: slab test in the body's frame
            c, s = math.cos(lth), math.sin(lth)
            for i in range(N):
                near = math.hypot(pose[i, 0] - lx, pose[i, 1] - ly) <= reach
                for j in range(M):
                    ranges[i, j] = np.nan
                    if not (near or noisy):
                        continue
                    ang = pose[i, 2] + directions[j]
                    ux[i, j] = math.cos(ang)
                    uy[i, j] = math.sin(ang)
                    ox[i, j] = pose[i, 0] + radius * ux[i, j]
                    oy[i, j] = pose[i, 1] + radius * uy[i, j]
                    if not near:
                        continue
                    qx = ox[i, j] - lx
                    qy = oy[i, j] - ly
                    pxl = c * qx + s * qy
                    pyl = -s * qx + c * qy
                    dxl = c * ux[i, j] + s * uy[i, j]
                    dyl = -s * ux[i, j] + c * uy[i, j]
                    t_near = -np.inf
                    t_far = np.inf
                    for axis in range(2):
                        p = pxl if axis == 0 else pyl
                        d = dxl if axis == 0 else dyl
                        h = half_x if axis == 0 else half_y
                        if abs(d) < _PARALLEL:
                            if abs(p) <= h:
                                lo, hi = -np.inf, np.inf
                            else:
                                lo, hi = np.inf, -np.inf
                        else:
                            t1 = (-h - p) / d
                            t2 = (h - p) / d
                            lo, hi = min(t1, t2), max(t1, t2)
                        t_near = max(t_near, lo)
                        t_far = min(t_far, hi)
                    t_hit = max(t_near, 0.0)
                    if t_near <= t_far and t_far >= 0.0 and t_hit <= max_range:
                        ranges[i, j] = t_hit
            if noisy:
                # sensing.corrupt_ranges: the same draws in the same order
                for i in range(N):
                    for j in range(M):
                        gauss[i, j] = rng.standard_normal()
                for i in range(N):
                    for j in range(M):
                        draw[i, j] = rng.random()
                for i in range(N):
                    for j in range(M):
                        spur[i, j] = rng.random() * max_range
                for i in range(N):
                    for j in range(M):
                        r = ranges[i, j]
                        if not math.isnan(r):
                            r = r + noise_std * gauss[i, j]
                            if r < 0.0:
                                r = 0.0
                            if not r <= max_range:
                                r = np.nan
                        if draw[i, j] < outlier_prob:
                            r = spur[i, j]
                        ranges[i, j] = r
            for st in range(S):
                m = 0
                for i in range(N):
                    if not cooperative and i != st:
                        continue
                    for j in range(M):
                        r = ranges[i, j]
                        if not math.isnan(r):
                            px[m] = ox[i, j] + r * ux[i, j]
                            py[m] = oy[i, j] + r * uy[i, j]
                            m += 1
                need = hn[st] + m
                if need > hx.shape[1]:
                    hx = _grow(hx, need)
                    hy = _grow(hy, need)
                    ws = _grow(ws, hx.shape[1] + N * M)
                before = npts[st]
                changed = store_update(st, hx, hy, hn, hs, npts, px, py, m, current, ws)
                # as PointStore.add: the first ellipse is due once n_data is reached
                if (changed or before < min_points) and npts[st] >= min_points:
                    store_ellipse(st, hx, hy, hn, eps, ebuf, ws)
                    for q in range(5):
                        ell[st, q] = ebuf[q]
                    est[st, 0], est[st, 1] = ebuf[0], ebuf[1]

        # controller.py in each robot's local frame
        for i in range(N):
            st = 0 if cooperative else i
            if sensing:
                ex, ey = est[st, 0], est[st, 1]
            else:
                ex, ey = lx, ly
            rx, ry, th = pose[i, 0], pose[i, 1], pose[i, 2]
            qx = ex - rx
            qy = ey - ry
            c, s = math.cos(th), math.sin(th)
            relx = c * qx + s * qy
            rely = -s * qx + c * qy
            rel_heading = wrap(lth - th)
            ang = rel_heading + phi[i]
            tx = relx + D[i] * math.cos(ang)
            ty = rely + D[i] * math.sin(ang)
            vs = v_s[k, i]
            theta_s = rel_heading + beta[k, i]
            d_est = math.hypot(tx, ty)
            v = v_max - (v_max - vs) * math.exp(-(d_est * d_est) / (sigma * sigma))
            # setpoint_angle, eq. (14)
            gamma = math.atan2(ty, tx)
            if vs > 0.0:
                ratio = vs / (v if v > 0.0 else 1.0)
                if v <= 0.0:
                    ratio = np.inf
            else:
                ratio = 0.0
            arg = ratio * math.sin(theta_s - gamma)
            sat = abs(arg) > 1.0
            clipped = 1.0 if arg > 1.0 else (-1.0 if arg < -1.0 else arg)
            spi = gamma + math.asin(clipped)
            if d_est < _D_S_MIN:
                spi = theta_s
            spi = wrap(spi)
            sat = sat and d_est >= _D_S_MIN
            # angular_velocity, eqs. (17)-(19)
            if math.isnan(sp_prev[i]):
                delta = wrap(0.0 + w_prev[i] * dt)
                omega_s = 0.0
            else:
                delta = wrap((spi - sp_prev[i]) + w_prev[i] * dt)
                omega_s = delta / dt
            w = omega_s + k_p * spi
            sp[i], vcmd[i], wcmd[i] = spi, v, w

            out_pose[k, i, 0], out_pose[k, i, 1], out_pose[k, i, 2] = rx, ry, th
            out_est[k, i, 0], out_est[k, i, 1] = ex, ey
            out_d[k, i] = math.hypot(target[k, i, 0] - rx, target[k, i, 1] - ry)
            out_eth[k, i] = wrap(th - (lth + beta[k, i]))
            out_tt[k, i] = spi
            out_v[k, i] = v
            out_w[k, i] = w
            for q in range(5):
                out_ell[k, i, q] = ell[st, q] if sensing else np.nan
            out_np[k, i] = npts[st] if sensing else 0
            out_sat[k, i] = sat
        if k == T - 1:
            break

        for i in range(N):  # kinematics.unicycle_step
            dx, dy, dth = arc(pose[i, 2], vcmd[i], wcmd[i], dt)
            pose[i, 0] = pose[i, 0] + dx
            pose[i, 1] = pose[i, 1] + dy
            pose[i, 2] = wrap(pose[i, 2] + dth)
            sp_prev[i] = sp[i]
            w_prev[i] = wcmd[i]
        if sensing:
            dx, dy, dth = carry[k, 0], carry[k, 1], carry[k, 2]
            for st in range(S):
                store_carry(st, hx, hy, hn, est[st, 0], est[st, 1], dx, dy, dth)
                est[st, 0] = est[st, 0] + dx
                est[st, 1] = est[st, 1] + dy
                ell[st, 0] = ell[st, 0] + dx
                ell[st, 1] = ell[st, 1] + dy
                ell[st, 4] = (ell[st, 4] + dth + 0.5 * np.pi) % np.pi - 0.5 * np.pi


@njit(**_JIT)
def replay_detection(hits, carry, current, min_points, eps, hx, hy, hn, hs, npts, est, ell, est_out):
    """Detection alone, replayed on recorded hits (K, m, 2) of one pooled store.

    The state (hull ``hx, hy, hn, hs``, ``npts``, ``est``, ``ell``) is read and updated in
    place, so that a run can be replayed in slices and each slice timed (the benchmark's
    P2); ``est_out`` (K, 2) receives the estimate after each sample's update. ``carry``
    (K, 3) is the leader's displacement after each sample. Returns the hull arrays (they
    grow when needed).
    """
    K, M = hits.shape[0], hits.shape[1]
    ws = np.empty((6, hx.shape[1] + M))
    px = np.empty(M)
    py = np.empty(M)
    ebuf = np.empty(5)
    for k in range(K):
        m = 0
        for j in range(M):
            if not math.isnan(hits[k, j, 0]):
                px[m], py[m] = hits[k, j, 0], hits[k, j, 1]
                m += 1
        need = hn[0] + m
        if need > hx.shape[1]:
            hx = _grow(hx, need)
            hy = _grow(hy, need)
        if ws.shape[1] < hx.shape[1] + M:
            ws = _grow(ws, hx.shape[1] + M)
        if store_update(0, hx, hy, hn, hs, npts, px, py, m, current, ws) and npts[0] >= min_points:
            store_ellipse(0, hx, hy, hn, eps, ebuf, ws)
            for q in range(5):
                ell[q] = ebuf[q]
            est[0], est[1] = ebuf[0], ebuf[1]
        est_out[k, 0], est_out[k, 1] = est[0], est[1]
        dx, dy, dth = carry[k, 0], carry[k, 1], carry[k, 2]
        store_carry(0, hx, hy, hn, est[0], est[1], dx, dy, dth)
        est[0] = est[0] + dx
        est[1] = est[1] + dy
        ell[0] = ell[0] + dx
        ell[1] = ell[1] + dy
        ell[4] = (ell[4] + dth + 0.5 * np.pi) % np.pi - 0.5 * np.pi
    return hx, hy
