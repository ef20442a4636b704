"""The distance from a point to the boundary of a convex hull, and its volume, compiled.

:func:`hull_metrics` gives, for the convex hull of N points in R^d (d small, the hull full-
dimensional), the distance from the origin to its nearest facet plane (negative when the
origin lies outside that facet's half-space) and its volume: the ε and volume of the
Ferrari–Canny wrench space (:mod:`prehensile.quality.metrics`).

Wrench spaces are degenerate by construction: the k pyramid edges of one contact lie on a
2-plane, so most facets hold more than d points. The hull is therefore built on the points
*perturbed* (a deterministic displacement of relative size :data:`PERTURBATION`, which
makes them general: every facet a simplex) by the beneath–beyond method (each point in turn
replaces the facets it sees by cones from it over their horizon), and then *polished* on the
points as given: each simplex's hyperplane is recomputed through its own d unperturbed
vertices, and must support all N points to :data:`SUPPORT_TOL`. For a perturbation small
enough every simplex of the perturbed hull lies in a facet of the true one, so these planes
are the true facet planes (exact to rounding; simplices whose unperturbed vertices span less
than a hyperplane are skipped for the distance), and the volumes of the cones from the
centroid over the simplices, computed from the unperturbed vertices, add up to the true
volume. Where a plane fails to support the points (the perturbation did change the
combinatorics), or the construction meets a rounding problem, the result says so and the
caller takes another method.

The work is in whitened coordinates (centroid at 0, unit singular values), where the
perturbation and the tolerances are relative to the cloud's own shape; the caller passes the
map back.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation
from .dense_kernel import det, null_vector

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]

#: Displacement of each whitened point (in a deterministic pseudo-random direction), relative
#: to the cloud's radius: large enough that the perturbed hull's predicates stay decidable
#: (a rounding failure is reported, not hidden), small enough that nearly coplanar facets of
#: fine pyramids (12 edges) keep their combinatorics (1e-6 changed it in 2% of random grasps,
#: 1e-8 in 0.1%; either way the polished check catches it).
PERTURBATION = 1e-8
#: A whitened point this far (relative to the radius) beyond a perturbed facet sees it.
VISIBLE_TOL = 1e-13
#: A facet's plane from the pencil of its neighbours' planes must pass through its own
#: vertices to this (relative to the radius), else it is recomputed from them.
PENCIL_TOL = 1e-12
#: A polished facet plane must have every whitened point within this (relative) of it or inside.
SUPPORT_TOL = 1e-10
#: A simplex whose unperturbed vertices' differences have (a bound on) their smallest
#: singular value below this (relative) is degenerate: no hyperplane of its own.
FLAT_TOL = 1e-6

_PAIRED = -2  # a table slot whose two facets have been linked

#: Codes: the hull is valid; the points are flat (no full-dimensional simplex to start);
#: a ridge of new facets did not pair up (rounding); a polished plane did not support.
OK, FLAT, RIDGES, SUPPORT = 0, 1, 2, 3


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


@njit(cache=True)
def _splitmix(x: int) -> float:
    """A deterministic pseudo-random number in [−1, 1) from the integer x ≥ 0 (splitmix64)."""
    z = np.uint64(x + 1) * _GOLDEN  # unsigned: wraps modulo 2⁶⁴
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (2.0 / 9007199254740992.0) - 1.0


@njit(cache=True)
def _plane(X: F, verts: Ints, n: F, D: F, V: F, col: F, bound: bool) -> float:
    """A unit normal n of the hyperplane through the d points X[verts] (and a rank bound).

    :func:`~prehensile.numerics.dense_kernel.null_vector` of the d − 1 differences
    X[v_j] − X[v_0] (columns of D); with ``bound``, 1/‖R⁻¹‖_F, a lower bound on their
    smallest singular value (0 when they are dependent), else 1. D (d x (d − 1)),
    V ((d − 1) x d) and col (d − 1) are workspace; R is left in D.
    """
    d = n.shape[0]
    v0 = verts[0]
    for j in range(d - 1):
        vj = verts[j + 1]
        for a in range(d):
            D[a, j] = X[vj, a] - X[v0, a]
    return null_vector(D, n, V, col, bound)


@njit(cache=True)
def _start(Y: F) -> tuple[Ints, bool]:
    """D + 1 points of Y spanning a d-simplex, greedily (farthest from the affine hull so far)."""
    N, d = Y.shape
    chosen = np.empty(d + 1, np.int64)
    basis = np.zeros((d, d))
    best = 0
    top = -1.0
    for i in range(N):  # the point farthest from the centroid (0)
        acc = 0.0
        for a in range(d):
            acc += Y[i, a] * Y[i, a]
        if acc > top:
            top = acc
            best = i
    chosen[0] = best
    radius = math.sqrt(top)
    res = np.empty(d)
    for s in range(1, d + 1):
        best = -1
        top = 0.0
        for i in range(N):
            r2 = _residual(Y, i, chosen[0], basis, s - 1, res)
            if r2 > top:
                top = r2
                best = i
        if best < 0 or math.sqrt(top) <= 1e-9 * radius:
            return chosen, False
        chosen[s] = best
        norm = math.sqrt(_residual(Y, best, chosen[0], basis, s - 1, res))
        for a in range(d):
            basis[s - 1, a] = res[a] / norm
    return chosen, True


@njit(cache=True)
def _residual(Y: F, i: int, o: int, basis: F, count: int, res: F) -> float:
    """The residual res ← Y[i] − Y[o] less its parts on basis[:count]; returns ‖res‖²."""
    d = Y.shape[1]
    for a in range(d):
        res[a] = Y[i, a] - Y[o, a]
    for t in range(count):
        acc = 0.0
        for a in range(d):
            acc += res[a] * basis[t, a]
        for a in range(d):
            res[a] -= acc * basis[t, a]
    r2 = 0.0
    for a in range(d):
        r2 += res[a] * res[a]
    return r2


@njit(cache=True)
def _grow(fv: Ints, fn: F, fo: F, nb: Ints, flags: Ints, cap: int) -> tuple[Ints, F, F, Ints, Ints]:
    """The facet arrays with room for ``cap`` facets (the first rows copied)."""
    F0, d = fv.shape
    fv2 = np.empty((cap, d), np.int64)
    fn2 = np.empty((cap, d))
    fo2 = np.empty(cap)
    nb2 = np.empty((cap, d), np.int64)
    flags2 = np.zeros((cap, 2), np.int64)
    fv2[:F0] = fv
    fn2[:F0] = fn
    fo2[:F0] = fo
    nb2[:F0] = nb
    flags2[:F0] = flags
    return fv2, fn2, fo2, nb2, flags2


@njit(cache=True)
def _orient(Y: F, fv: Ints, fn: F, fo: F, f: int, centre: F, n: F, D: F, V: F, col: F) -> None:
    """Facet f's plane through its perturbed vertices, its normal pointing away from centre."""
    d = Y.shape[1]
    _plane(Y, fv[f], n, D, V, col, False)
    off = 0.0
    inside = 0.0
    v0 = fv[f, 0]
    for a in range(d):
        off += n[a] * Y[v0, a]
        inside += n[a] * centre[a]
    sign = 1.0 if inside <= off else -1.0
    for a in range(d):
        fn[f, a] = sign * n[a]
    fo[f] = sign * off


@njit(cache=True, inline="always")
def _height(fn: F, fo: F, f: int, Y: F, p: int) -> float:
    """How far point p lies beyond facet f's plane (negative inside)."""
    acc = -fo[f]
    for a in range(Y.shape[1]):
        acc += fn[f, a] * Y[p, a]
    return acc


@njit(cache=True)
def _hull(Y: F, keys: Ints, keys2: Ints) -> tuple[Ints, F, Ints, int]:
    """The facets (vertex indices, outward normals) of the hull of the general points Y.

    The beneath–beyond method: after a first simplex the points are added in their order;
    the facets a point sees are found among the live ones, their
    horizon ridges coned to it, and the new facets paired across their ridges through it.
    A new facet's plane comes from the pencil of the two facets at its horizon ridge when
    that passes through the new point and the ridge to rounding, else from its vertices.
    Returns (vertices of the live facets, their normals, their neighbours (across the
    ridge opposite each vertex), code).
    """
    N, d = Y.shape
    chosen, ok = _start(Y)
    if not ok:
        return np.zeros((0, d), np.int64), np.zeros((0, d)), np.zeros((0, d), np.int64), FLAT
    centre = np.zeros(d)
    for s in range(d + 1):
        for a in range(d):
            centre[a] += Y[chosen[s], a] / (d + 1)
    scale = 0.0
    for i in range(N):
        acc = 0.0
        for a in range(d):
            acc += Y[i, a] * Y[i, a]
        scale = max(scale, math.sqrt(acc))
    visible = VISIBLE_TOL * scale
    cap = 256
    fv = np.empty((cap, d), np.int64)
    fn = np.empty((cap, d))
    fo = np.empty(cap)
    nb = np.empty((cap, d), np.int64)
    flags = np.zeros((cap, 2), np.int64)  # [alive, the point whose visible set holds it + 1]
    live = np.empty(cap, np.int64)  # the live facets
    D = np.empty((d, d - 1))
    V = np.empty((d - 1, d))
    col = np.empty(d - 1)
    n = np.empty(d)
    # the simplex: facet i leaves out chosen[i]; across its j-th vertex chosen[k] lies facet k
    for i in range(d + 1):
        j = 0
        for s in range(d + 1):
            if s != i:
                fv[i, j] = chosen[s]
                nb[i, j] = s
                j += 1
        flags[i, 0] = 1
        live[i] = i
        _orient(Y, fv, fn, fo, i, centre, n, D, V, col)
    count = d + 1
    nlive = d + 1
    used = np.zeros(N, np.bool_)
    for s in range(d + 1):
        used[chosen[s]] = True
    dead = np.empty(16, np.int64)
    heights = np.empty(16)  # p's height above each dead facet
    table = np.empty(16, np.int64)
    table_keys = np.empty(16, np.int64)
    table_keys2 = np.empty(16, np.int64)
    table_stamp = np.zeros(16, np.int64)
    for p in range(N):  # in the order given (a wrench space: contact by contact)
        if used[p]:
            continue
        # the facets p sees
        mark = p + 1
        nd = 0
        for t in range(nlive):
            f = live[t]
            above = _height(fn, fo, f, Y, p)
            if above > visible:
                flags[f, 1] = mark
                if nd == dead.shape[0]:
                    dead = np.concatenate((dead, np.empty(nd, np.int64)))
                    heights = np.concatenate((heights, np.empty(nd)))
                dead[nd] = f
                heights[nd] = above
                nd += 1
        if nd == 0:
            continue  # inside (or on) the hull so far
        # cone the horizon to p
        start = count
        for t in range(nd):
            f = dead[t]
            for j in range(d):
                g = nb[f, j]
                if flags[g, 1] == mark:
                    continue
                if count == fv.shape[0]:
                    fv, fn, fo, nb, flags = _grow(fv, fn, fo, nb, flags, 2 * count)
                h = count
                count += 1
                for a in range(d):
                    fv[h, a] = fv[f, a]
                fv[h, j] = p
                nb[h, j] = g
                for a in range(d):
                    if nb[g, a] == f:
                        nb[g, a] = h
                flags[h, 0] = 1
                flags[h, 1] = 0
                # its hyperplane is in the pencil of f's and g's, which meet in the ridge:
                # (−s_g) H_f + s_f H_g passes through p, outward (s_f > 0 ≥ s_g)
                s_f = heights[t]
                s_g = _height(fn, fo, g, Y, p)
                norm = 0.0
                for a in range(d):
                    n[a] = s_f * fn[g, a] - s_g * fn[f, a]
                    norm += n[a] * n[a]
                norm = math.sqrt(norm)
                exact = norm > 0.0
                if exact:
                    for a in range(d):
                        fn[h, a] = n[a] / norm
                    fo[h] = (s_f * fo[g] - s_g * fo[f]) / norm
                    # through p and the ridge to rounding, else computed from the vertices
                    tol = PENCIL_TOL * scale
                    exact = abs(_height(fn, fo, h, Y, p)) <= tol
                    exact = exact and abs(_height(fn, fo, h, Y, fv[h, (j + 1) % d])) <= tol
                if not exact:
                    _orient(Y, fv, fn, fo, h, centre, n, D, V, col)
        # pair the new facets across their ridges through p: an open-addressing table on a
        # hash of the ridge's other vertices (a second hash confirms a match)
        m = count - start
        size = 16
        while size < 2 * m * d:
            size *= 2
        if table.shape[0] < size:
            table = np.empty(size, np.int64)
            table_keys = np.empty(size, np.int64)
            table_keys2 = np.empty(size, np.int64)
            table_stamp = np.zeros(size, np.int64)
        stamp = p + 1  # a slot is in use for this point when stamped with it: no clearing
        pending = 0
        for h in range(start, count):
            every = 0  # the hashes of all d vertices: a ridge's leave one out
            every2 = 0
            for a in range(d):
                every ^= keys[fv[h, a]]
                every2 += keys2[fv[h, a]]
            for i in range(d):
                if fv[h, i] == p:
                    continue
                key = every ^ keys[fv[h, i]]
                key2 = every2 - keys2[fv[h, i]]
                slot = key & (size - 1)
                while True:
                    if table_stamp[slot] != stamp:
                        table_stamp[slot] = stamp
                        table[slot] = h * d + i  # waits for its partner
                        table_keys[slot] = key
                        table_keys2[slot] = key2
                        pending += 1
                        break
                    if table_keys[slot] == key and table_keys2[slot] == key2:
                        other = table[slot]
                        if other == _PAIRED:
                            return fv[:0], fn[:0], nb[:0], RIDGES  # a third facet on one ridge
                        nb[h, i] = other // d
                        nb[other // d, other % d] = h
                        table[slot] = _PAIRED
                        pending -= 1
                        break
                    slot = (slot + 1) & (size - 1)
        if pending:
            return fv[:0], fn[:0], nb[:0], RIDGES
        # the live facets: the old ones p does not see, then the new ones
        for t in range(nd):
            flags[dead[t], 0] = 0
        if live.shape[0] < nlive + m:
            live = np.concatenate((live, np.empty(nlive + m, np.int64)))
        kept = 0
        for t in range(nlive):
            f = live[t]
            if flags[f, 0]:
                live[kept] = f
                kept += 1
        for h in range(start, count):
            live[kept] = h
            kept += 1
        nlive = kept
    index = np.full(count, -1, np.int64)
    total = 0
    for f in range(count):
        if flags[f, 0]:
            index[f] = total
            total += 1
    verts = np.empty((total, d), np.int64)
    normals = np.empty((total, d))
    adjacent = np.empty((total, d), np.int64)
    for f in range(count):
        if flags[f, 0]:
            t = index[f]
            verts[t] = fv[f]
            normals[t] = fn[f]
            for a in range(d):
                adjacent[t, a] = index[nb[f, a]]
    return verts, normals, adjacent, OK


@njit(cache=True)
def hull_metrics(X: F, T: F, c: F) -> tuple[float, float, int, int]:
    """Distance from the origin of the original frame to the nearest facet, and the volume.

    Args:
        X: (N, d) the points whitened, x = (p − c) T, centroid 0 and unit singular values.
        T: (d, d) the whitening map (invertible).
        c: (d,) the centroid of the original points.

    Returns:
        (signed distance from p = 0 to the nearest facet plane, positive inside; the volume
        of the hull of the original points; the number of facet simplices; a code: ``OK``,
        or why another method must decide).
    """
    N, d = X.shape
    radius = 0.0
    for i in range(N):
        acc = 0.0
        for a in range(d):
            acc += X[i, a] * X[i, a]
        radius = max(radius, math.sqrt(acc))
    Y = np.empty((N, d))
    keys = np.empty(N, np.int64)
    keys2 = np.empty(N, np.int64)
    for i in range(N):
        for a in range(d):
            Y[i, a] = X[i, a] + PERTURBATION * radius * _splitmix(i * d + a)
        keys[i] = np.int64(_splitmix(N * d + 2 * i) * 4.0e18)
        keys2[i] = np.int64(_splitmix(N * d + 2 * i + 1) * 4.0e18)
    verts, normals, adjacent, code = _hull(Y, keys, keys2)
    if code != OK:
        return 0.0, 0.0, 0, code
    nf = verts.shape[0]
    D = np.empty((d, d - 1))
    V = np.empty((d - 1, d))
    col = np.empty(d - 1)
    n = np.empty(d)
    M = np.empty((d, d))
    factorial = 1.0
    for a in range(2, d + 1):
        factorial *= a
    # the volume: cones from the centroid 0 over the simplices, from the unperturbed points
    volume = 0.0
    for f in range(nf):
        for a in range(d):
            for b in range(d):
                M[a, b] = X[verts[f, a], b]
        volume += abs(det(M)) / factorial
    # the facet planes: one per group of adjacent simplices on one unperturbed hyperplane
    group = np.full(nf, -1, np.int64)
    stack = np.empty(nf, np.int64)
    distance = math.inf
    limit = SUPPORT_TOL * radius
    for f in range(nf):
        if group[f] >= 0:
            continue
        if _plane(X, verts[f], n, D, V, col, True) <= FLAT_TOL * radius:
            continue  # a sliver: no hyperplane of its own (it joins a neighbour's group)
        off = 0.0
        dot = 0.0
        for a in range(d):
            off += n[a] * X[verts[f, 0], a]
            dot += n[a] * normals[f, a]
        if dot < 0:
            off = -off
            for a in range(d):
                n[a] = -n[a]
        for i in range(N):  # the plane supports every point
            acc = -off
            for a in range(d):
                acc += n[a] * X[i, a]
            if acc > limit:
                return 0.0, 0.0, nf, SUPPORT
        # its neighbours with every vertex on the plane share it (slivers too)
        group[f] = f
        top = 1
        stack[0] = f
        while top:
            top -= 1
            g = stack[top]
            for j in range(d):
                e = adjacent[g, j]
                if group[e] >= 0:
                    continue
                # e shares g's ridge (on the plane, as g is): its one other vertex decides
                k = 0
                while adjacent[e, k] != g:
                    k += 1
                acc = -off
                for a in range(d):
                    acc += n[a] * X[verts[e, k], a]
                if abs(acc) <= limit:
                    group[e] = f
                    stack[top] = e
                    top += 1
        # in the original frame: (T n)·p ≤ off + (T n)·c
        norm = 0.0
        shift = 0.0
        for a in range(d):
            acc = 0.0
            for b in range(d):
                acc += T[a, b] * n[b]
            norm += acc * acc
            shift += acc * c[a]
        distance = min(distance, (off + shift) / math.sqrt(norm))
    for f in range(nf):
        if group[f] < 0:
            return 0.0, 0.0, nf, FLAT  # a sliver on no facet's plane
    scale = abs(det(T.copy()))
    return distance, volume / scale, nf, OK
