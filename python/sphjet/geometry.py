"""Particle positions from closed surface meshes, on a global lattice (numpy + meshio only).

A closed surface (3-D: triangles, quads split in two; 2-D: closed polylines) is turned into
the lattice points inside it (:func:`fill`) or into the lattice points within a few spacings
of it (:func:`wall_layers`).

Conventions
-----------
* The lattice is global: on every axis ``a`` its points are ``origin[a] + (i + 0.5) * dx``
  for any integer ``i`` (the formula the engine's box blocks use), so particles from
  different meshes and from box blocks anchored on the same origin line up.
* Positions come back as float64 arrays ``(k, dim)`` sorted in lattice order: axis 0
  fastest, then axis 1, then axis 2.
* Inside means crossing number: rays are cast along the last axis (z in 3-D, y in 2-D) and
  a point is inside when an odd number of surface crossings lie above it. The projected
  containment tests use exact orientation predicates (a floating-point filter with an exact
  ``fractions.Fraction`` fallback) and symbolic perturbation: a point is classified as if
  moved by ``(eps**2, eps**3, eps)`` (2-D: ``(eps**2, eps)``). So a ray through an edge or a
  vertex counts the surface once, and a point exactly on the surface goes to the side the
  perturbation puts it on: a box mesh whose faces lie on lattice points gives the half-open
  box ``lo <= x < hi`` on every axis, and two meshes sharing a face never both take a point.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from fractions import Fraction

import meshio
import numpy as np

__all__ = ["fill", "inside", "read_surface", "wall_layers"]

_CHUNK = 1 << 18  # candidate pairs handled per vectorised step (bounds memory)
_ERRBOUND = 4e-16  # relative error bound of the float orientation test (Shewchuk: 3.33e-16)
_MAX_INDEX = 2.0**50  # lattice indices beyond this lose exactness in (i + 0.5) * dx


# --------------------------------------------------------------------------- reading


def _label(mesh) -> str:
    return os.fspath(mesh) if isinstance(mesh, (str, os.PathLike)) else "mesh"


def _check_dim(dim) -> int:
    if dim not in (2, 3):
        raise ValueError(f"dim: expected 2 or 3, got {dim!r}")
    return int(dim)


def _check_closed(name, count, what, parts, cell, expected):
    """Raise unless every one of the `parts` (edges, vertices) belongs to exactly two cells."""
    one, many = int((count == 1).sum()), int((count > 2).sum())
    if one or many:
        found = []
        if one:
            found.append(f"{one} {parts} belong to one {cell} only")
        if many:
            found.append(f"{many} {parts} belong to more than two {cell}s")
        raise ValueError(f"{name}: the {what} is not closed: {', '.join(found)}; expected {expected}")


def read_surface(mesh, dim: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Read and validate a closed surface mesh.

    Parameters
    ----------
    mesh : str, os.PathLike or meshio.Mesh
        A file meshio can read, or a mesh already read.
    dim : {3, 2}
        3: triangles (quads are split in two). 2: closed polylines from ``line`` cells,
        in the x-y plane (a z coordinate, if any, must be ~0 and is dropped).

    Returns
    -------
    vertices : ndarray, float64, shape (n, dim)
        The referenced points, exact duplicates merged.
    cells : ndarray, int64, shape (m, dim)
        Triangles (3-D) or segments (2-D) indexing ``vertices``; cells with a repeated
        vertex are dropped.

    Raises
    ------
    ValueError
        One line naming the file, what is wrong and what is expected: a missing or
        unreadable file, no triangle/quad (line) cells, non-finite coordinates, or a
        surface that is not closed (3-D: every edge in exactly two triangles; 2-D: every
        vertex in exactly two segments).
    """
    dim = _check_dim(dim)
    name = _label(mesh)
    if isinstance(mesh, (str, os.PathLike)):
        if not os.path.isfile(mesh):
            raise ValueError(f"{name}: no such file; expected a surface mesh file meshio can read")
        try:
            with warnings.catch_warnings():
                # meshio's STL reader overflows a size check on ASCII files (harmless).
                warnings.simplefilter("ignore", RuntimeWarning)
                m = meshio.read(mesh)
        except Exception as exc:  # noqa: BLE001 (meshio raises many kinds)
            msg = " ".join(str(exc).split()) or type(exc).__name__
            raise ValueError(f"{name}: cannot be read by meshio ({msg}); expected a surface mesh file") from None
    elif isinstance(mesh, meshio.Mesh):
        m = mesh
    else:
        raise TypeError(f"mesh: expected a path or a meshio.Mesh, got {type(mesh).__name__}")

    pts = np.asarray(m.points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3) or (dim == 3 and pts.shape[1] != 3):
        raise ValueError(f"{name}: points have shape {pts.shape}; expected (n, {dim}) coordinates")
    if not np.isfinite(pts).all():
        bad = int((~np.isfinite(pts)).any(axis=1).sum())
        raise ValueError(f"{name}: {bad} points have non-finite coordinates; expected finite numbers")

    found = sorted({b.type for b in m.cells})
    blocks = []
    if dim == 3:
        for b in m.cells:
            data = np.asarray(b.data, dtype=np.int64)
            if b.type == "triangle":
                blocks.append(data.reshape(-1, 3))
            elif b.type == "quad":
                data = data.reshape(-1, 4)
                blocks += [data[:, [0, 1, 2]], data[:, [0, 2, 3]]]
        want = "triangle or quad"
    else:
        blocks = [np.asarray(b.data, dtype=np.int64).reshape(-1, 2) for b in m.cells if b.type == "line"]
        want = "line"
    cells = np.concatenate(blocks) if blocks else np.empty((0, dim), np.int64)
    if len(cells) == 0:
        raise ValueError(
            f"{name}: no {want} cells (found: {', '.join(found) or 'none'}); "
            f"expected a closed {'triangulated surface' if dim == 3 else 'polyline'}"
        )
    if cells.min() < 0 or cells.max() >= len(pts):
        raise ValueError(f"{name}: cells index points outside 0..{len(pts) - 1}; expected valid point indices")

    used, cells = np.unique(cells, return_inverse=True)
    cells = cells.reshape(-1, dim)
    pts = pts[used]
    if dim == 2:
        if pts.shape[1] == 3:
            scale = max(float(np.abs(pts[:, :2]).max()), np.finfo(float).tiny)
            if np.abs(pts[:, 2]).max() > 1e-9 * scale:
                raise ValueError(
                    f"{name}: points have z up to {np.abs(pts[:, 2]).max():.3g}; expected a curve in the plane z = 0"
                )
        pts = pts[:, :2]
    # merge exact duplicates (+ 0.0 turns -0.0 into 0.0), compact to referenced points
    verts, inv = np.unique(pts + 0.0, axis=0, return_inverse=True)
    cells = inv.reshape(-1)[cells]
    srt = np.sort(cells, axis=1)
    cells = cells[(np.diff(srt, axis=1) != 0).all(axis=1)]
    if len(cells) == 0:
        raise ValueError(f"{name}: all {want} cells are degenerate (repeated points); expected a closed surface")

    if dim == 3:
        edges = np.sort(cells[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        _, count = np.unique(edges, axis=0, return_counts=True)
        _check_closed(
            name,
            count,
            "surface",
            "edges",
            "triangle",
            "a closed (watertight) surface, every edge shared by exactly two triangles",
        )
    else:
        count = np.bincount(cells.reshape(-1))
        _check_closed(
            name,
            count[count > 0],
            "curve",
            "vertices",
            "segment",
            "closed polylines, every vertex shared by exactly two segments",
        )
    _, uv = np.unique(cells, return_inverse=True)  # compact again after dropping cells
    keep = np.unique(cells)
    return np.ascontiguousarray(verts[keep], dtype=np.float64), uv.reshape(-1, dim).astype(np.int64)


# --------------------------------------------------------------------------- predicates


def _exact_orient(ax, ay, bx, by, px, py) -> np.ndarray:
    """Exact sign of (b - a) x (p - a) for the few cases the float filter cannot decide."""
    out = np.empty(len(ax), dtype=np.int64)
    for n, (a1, a2, b1, b2, p1, p2) in enumerate(
        zip(ax.tolist(), ay.tolist(), bx.tolist(), by.tolist(), px.tolist(), py.tolist())
    ):
        f1, f2 = Fraction(a1), Fraction(a2)
        e = (Fraction(b1) - f1) * (Fraction(p2) - f2) - (Fraction(b2) - f2) * (Fraction(p1) - f1)
        out[n] = (e > 0) - (e < 0)
    return out


def _orient(ax, ay, bx, by, px, py) -> tuple[np.ndarray, np.ndarray]:
    """Perturbed sign (never 0 unless a == b) and float value of (b - a) x (p - a).

    The point is taken as ``p + (eps, eps**2)``: ties go to sign(ay - by), then sign(bx - ax).
    """
    t1 = (bx - ax) * (py - ay)
    t2 = (by - ay) * (px - ax)
    e = t1 - t2
    s = np.sign(e).astype(np.int64)
    bound = _ERRBOUND * (np.abs(t1) + np.abs(t2))
    amb = (np.abs(e) <= bound) & (bound > 0)
    if amb.any():
        s[amb] = _exact_orient(ax[amb], ay[amb], bx[amb], by[amb], px[amb], py[amb])
    z = s == 0
    if z.any():
        s[z] = np.sign(ay[z] - by[z]).astype(np.int64)
        z2 = z & (s == 0)
        s[z2] = np.sign(bx[z2] - ax[z2]).astype(np.int64)
    return s, e


class _Surface:
    """Per-cell data for the crossing tests (canonical edges so shared edges agree)."""

    def __init__(self, vertices: np.ndarray, cells: np.ndarray):
        self.v = vertices
        self.c = cells
        self.dim = vertices.shape[1]
        p = vertices[cells]  # (m, dim, dim)
        self.lo = p.min(axis=1)
        self.hi = p.max(axis=1)
        if self.dim == 3:
            e = cells[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 3, 2)
            self.flip = np.where(e[..., 0] > e[..., 1], -1, 1)  # (m, 3)
            a = np.minimum(e[..., 0], e[..., 1])
            b = np.maximum(e[..., 0], e[..., 1])
            self.a = vertices[a][..., :2]  # (m, 3, 2)
            self.b = vertices[b][..., :2]
            self.z = p[..., 2]  # (m, 3)
        else:
            left = p[:, 0, 0] <= p[:, 1, 0]
            self.l = np.where(left[:, None], p[:, 0], p[:, 1])  # (m, 2)
            self.r = np.where(left[:, None], p[:, 1], p[:, 0])

    def cross(self, elem: np.ndarray, col: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For pairs (cell, column position), whether the ray crosses the cell, and where.

        Returns the mask over pairs and the crossing heights of the masked pairs.
        """
        if self.dim == 2:
            px = col[:, 0]
            l, r = self.l[elem], self.r[elem]
            m = (l[:, 0] <= px) & (px < r[:, 0])
            l, r, px = l[m], r[m], px[m]
            h = l[:, 1] + (r[:, 1] - l[:, 1]) * ((px - l[:, 0]) / (r[:, 0] - l[:, 0]))
            return m, h
        px, py = col[:, 0], col[:, 1]
        sig, val = [], []
        for k in range(3):
            a, b = self.a[elem, k], self.b[elem, k]
            s, e = _orient(a[:, 0], a[:, 1], b[:, 0], b[:, 1], px, py)
            f = self.flip[elem, k]
            sig.append(s * f)
            val.append(e * f)
        m = (sig[0] == sig[1]) & (sig[1] == sig[2]) & (sig[0] != 0)
        w01, w12, w20 = val[0][m], val[1][m], val[2][m]
        z = self.z[elem[m]]
        tot = w01 + w12 + w20
        with np.errstate(invalid="ignore", divide="ignore"):
            h = z[:, 0] + (w20 * (z[:, 1] - z[:, 0]) + w01 * (z[:, 2] - z[:, 0])) / tot
        bad = ~np.isfinite(h)
        if bad.any():  # sliver with a float area of zero: any height of the cell will do
            h[bad] = z[bad].mean(axis=1)
        return m, h


def _box_pairs(lo: np.ndarray, cnt: np.ndarray) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Enumerate (element, integer index) for the boxes lo[e] + [0, cnt[e]) in chunks."""
    cnt = np.maximum(cnt, 0)
    size = np.prod(cnt, axis=1)
    end = np.cumsum(size)
    total = int(end[-1]) if len(end) else 0
    start = end - size
    for s in range(0, total, _CHUNK):
        g = np.arange(s, min(s + _CHUNK, total), dtype=np.int64)
        e = np.searchsorted(end, g, side="right")
        loc = g - start[e]
        idx = np.empty((len(g), lo.shape[1]), dtype=np.int64)
        for a in range(lo.shape[1]):
            c = cnt[e, a]
            idx[:, a] = lo[e, a] + loc % c
            loc //= c
        yield e, idx


# --------------------------------------------------------------------------- lattice helpers


def _coord(i, o, dx):
    return o + (i + 0.5) * dx


def _first_at_least(x, o, dx) -> np.ndarray:
    """Smallest integer i with o + (i + 0.5) * dx >= x (elementwise)."""
    i = np.ceil((x - o) / dx - 0.5)
    for _ in range(2):
        i = np.where(_coord(i - 1, o, dx) >= x, i - 1, i)
        i = np.where(_coord(i, o, dx) < x, i + 1, i)
    return i.astype(np.int64)


def _last_at_most(x, o, dx) -> np.ndarray:
    """Largest integer i with o + (i + 0.5) * dx <= x (elementwise)."""
    i = np.floor((x - o) / dx - 0.5)
    for _ in range(2):
        i = np.where(_coord(i + 1, o, dx) <= x, i + 1, i)
        i = np.where(_coord(i, o, dx) > x, i - 1, i)
    return i.astype(np.int64)


def _check_dx(dx) -> float:
    try:
        v = float(dx)
    except (TypeError, ValueError):
        raise ValueError(f"dx: expected a finite lattice spacing > 0, got {dx!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"dx: expected a finite lattice spacing > 0, got {dx!r}")
    return v


def _check_origin(origin, dim: int) -> np.ndarray:
    try:
        o = np.asarray(origin, dtype=np.float64)
    except (TypeError, ValueError):
        o = None
    if o is None or o.shape != (dim,) or not np.isfinite(o).all():
        raise ValueError(f"origin: expected {dim} finite coordinates (one per axis), got {origin!r}")
    return o


def _grid(lo, hi, o, dx, max_points, name) -> tuple[np.ndarray, np.ndarray]:
    """First lattice index and point count per axis of the lattice points in [lo, hi]."""
    try:
        cap = float(max_points)
    except (TypeError, ValueError):
        cap = float("nan")
    if not cap > 0:
        raise ValueError(f"max_points: expected a number of lattice points > 0, got {max_points!r}")
    reach = np.abs(np.concatenate([lo - o, hi - o])).max() / dx
    if reach > _MAX_INDEX:
        raise ValueError(
            f"origin: the mesh lies {reach:.3g} lattice spacings from it; expected at most 2**50 "
            "(lattice coordinates would lose exactness): use an origin nearer the mesh"
        )
    est = float(np.prod((hi - lo) / dx + 1.0))
    if est > 4.0 * cap + 1e6:
        raise ValueError(
            f"{name}: the bounding box needs about {est:.3g} lattice points at dx={dx:g}; "
            f"expected at most max_points={cap:.3g}: use a larger dx or max_points"
        )
    first = _first_at_least(lo, o, dx)
    n = np.maximum(_last_at_most(hi, o, dx) - first + 1, 0)
    total = int(np.prod(n.astype(object)))
    if total > cap:
        raise ValueError(
            f"{name}: the bounding box needs {total:.3g} lattice points at dx={dx:g}; "
            f"expected at most max_points={cap:.3g}: use a larger dx or max_points"
        )
    return first, n


def _flat(idx, first, n) -> np.ndarray:
    """Lattice-order flat index (axis 0 fastest) of integer indices within the grid."""
    f = np.zeros(len(idx), dtype=np.int64)
    for a in range(idx.shape[1] - 1, -1, -1):
        f = f * n[a] + (idx[:, a] - first[a])
    return f


def _positions(flat, first, n, o, dx) -> np.ndarray:
    out = np.empty((len(flat), len(n)), dtype=np.float64)
    rest = flat.copy()
    for a in range(len(n)):
        out[:, a] = _coord(first[a] + rest % n[a], o[a], dx)
        rest //= n[a]
    return out


def _lattice_crossings(surf: _Surface, o, dx, first, n) -> np.ndarray:
    """Sorted keys ``column * (n[-1] + 1) + kT`` of every crossing of a lattice column.

    ``column`` is the flat index of the column in the grid, ``kT`` the number of the
    column's grid points strictly below the crossing (those whose ray counts it).
    """
    d = surf.dim - 1
    lo = np.maximum(_first_at_least(surf.lo[:, :d], o[:d], dx), first[:d])
    hi = np.minimum(_last_at_most(surf.hi[:, :d], o[:d], dx), first[:d] + n[:d] - 1)
    keys = []
    for e, idx in _box_pairs(lo, hi - lo + 1):
        m, h = surf.cross(e, _coord(idx, o[:d], dx))
        kt = np.clip(_first_at_least(h, o[d], dx) - first[d], 0, n[d])
        keys.append(_flat(idx[m], first[:d], n[:d]) * (n[d] + 1) + kt)
    return np.sort(np.concatenate(keys)) if keys else np.empty(0, np.int64)


def _inside_flat(keys, flat, n) -> np.ndarray:
    """Inside flags for grid points (lattice-order flat index) from the crossing keys."""
    ncol = int(np.prod(n[:-1]))
    col, k = flat % ncol, flat // ncol
    base = col * (n[-1] + 1)
    above = np.searchsorted(keys, base + n[-1], side="right") - np.searchsorted(keys, base + k, side="right")
    return above % 2 == 1


def _prepare(dx, origin, dim):
    dim = _check_dim(dim)
    dx = _check_dx(dx)
    o = _check_origin(origin, dim)
    return dim, dx, o


# --------------------------------------------------------------------------- public API


def inside(points, vertices, cells) -> np.ndarray:
    """Which points lie inside a closed surface (crossing number along the last axis).

    Parameters
    ----------
    points : array_like, shape (N, dim)
    vertices : array_like, shape (n, dim)
        dim = 3: triangle mesh; dim = 2: polyline in the x-y plane.
    cells : array_like of int, shape (m, dim)
        Triangles (3-D) or segments (2-D), e.g. from :func:`read_surface`.

    Returns
    -------
    ndarray of bool, shape (N,)

    Notes
    -----
    Points are grouped into columns (equal coordinates but the last) and each cell is
    tested only against the columns in its projected bounding box (a bucket grid), so the
    cost is about the number of (cell, nearby column) pairs plus a sort of the points.
    Edge and vertex hits count once (exact predicates with symbolic perturbation, see the
    module docstring). The surface is not checked for closure here (:func:`read_surface`
    does); on an open surface the result is meaningless.
    """
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] not in (2, 3) or not np.isfinite(v).all():
        raise ValueError(f"vertices: expected an (n, 2) or (n, 3) array of finite numbers, got shape {v.shape}")
    dim = v.shape[1]
    c = np.asarray(cells)
    if c.ndim != 2 or c.shape[1] != dim or (c.size and (c.dtype.kind not in "iu" or c.min() < 0 or c.max() >= len(v))):
        raise ValueError(f"cells: expected an (m, {dim}) array of indices into vertices, got shape {c.shape}")
    c = c.astype(np.int64)
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != dim or not np.isfinite(p).all():
        raise ValueError(f"points: expected an (N, {dim}) array of finite numbers, got shape {p.shape}")
    if len(p) == 0 or len(c) == 0:
        return np.zeros(len(p), dtype=bool)
    d = dim - 1
    surf = _Surface(v, c)

    # columns: points with equal coordinates but the last (+ 0.0 turns -0.0 into 0.0);
    # exact grouping through integer ranks (numpy's float and integer sorts are fast)
    key = np.zeros(len(p), dtype=np.int64)
    uniq = []
    for a in range(d - 1, -1, -1):
        u, r = np.unique(p[:, a] + 0.0, return_inverse=True)
        key = key * len(u) + r.reshape(-1)
        uniq.append(u)
    ckey, pcol = np.unique(key, return_inverse=True)
    pcol = pcol.reshape(-1)
    cols = np.empty((len(ckey), d))
    for a, u in enumerate(uniq[::-1]):
        cols[:, a] = u[ckey % len(u)]
        ckey = ckey // len(u)
    ncol = len(cols)
    # bucket grid over the columns, about one column per bucket
    cmin, cmax = cols.min(axis=0), cols.max(axis=0)
    ext = cmax - cmin
    pos = ext[ext > 0]
    if len(pos) == 0:
        h = 1.0
    elif len(pos) == d:
        h = float(np.prod(pos) / ncol) ** (1.0 / d)
    else:
        h = float(pos.max() / ncol)
    h = max(h, float(ext.max()) * 1e-12, np.finfo(float).tiny)
    nb = np.minimum(np.floor(ext / h).astype(np.int64) + 1, 4 * ncol + 16)

    def bucket(x):
        return np.clip(np.floor((x - cmin) / h), 0, nb - 1).astype(np.int64)

    cb = _flat(bucket(cols), np.zeros(d, np.int64), nb)
    order = np.argsort(cb)
    bcount = np.bincount(cb, minlength=int(np.prod(nb)))
    bstart = np.cumsum(bcount) - bcount
    blo, bhi = bucket(surf.lo[:, :d]), bucket(surf.hi[:, :d])
    outside = ((surf.hi[:, :d] < cmin) | (surf.lo[:, :d] > cmax)).any(axis=1)
    cnt = np.where(outside[:, None], 0, bhi - blo + 1)

    ccol, cz = [], []
    for e, bidx in _box_pairs(blo, cnt):
        b = _flat(bidx, np.zeros(d, np.int64), nb)
        k = bcount[b]
        e2 = np.repeat(e, k)
        off = np.arange(len(e2)) - np.repeat(np.cumsum(k) - k, k)
        colid = order[np.repeat(bstart[b], k) + off]
        for s in range(0, len(e2), _CHUNK):
            ee, cc = e2[s : s + _CHUNK], colid[s : s + _CHUNK]
            m, z = surf.cross(ee, cols[cc])
            ccol.append(cc[m])
            cz.append(z)
    ccol = np.concatenate(ccol) if ccol else np.empty(0, np.int64)
    cz = np.concatenate(cz) if cz else np.empty(0)

    # count, per point, the crossings of its column strictly above it
    # heights as integer ranks (equal heights, equal ranks), then one sorted key per crossing
    u, r = np.unique(np.concatenate([cz, p[:, d]]), return_inverse=True)
    r = r.reshape(-1)
    nu = len(u)
    nc = len(ccol)
    # sort crossings (even keys) and points (odd keys) together: a crossing of the same
    # column sorts below a point unless it is strictly higher
    srt = np.argsort(np.concatenate([(ccol * nu + r[:nc]) * 2, (pcol * nu + r[nc:]) * 2 + 1]))
    is_pt = srt >= nc
    below = np.cumsum(~is_pt)[is_pt]  # crossings sorted below each point, all columns so far
    pt = srt[is_pt] - nc
    upto = np.cumsum(np.bincount(ccol, minlength=ncol))  # crossings in columns <= c
    above = np.empty(len(p), dtype=np.int64)
    above[pt] = upto[pcol[pt]] - below
    return above % 2 == 1


def fill(mesh, dx, origin, dim: int = 3, *, max_points: float = 5e7) -> np.ndarray:
    """Lattice points inside a closed surface.

    A lattice point exactly on the surface is not dropped but decided by the perturbation
    rule of the module docstring (a box mesh with faces on lattice points gives the
    half-open box), so meshes that share a face tile without gaps or doubles.

    Parameters
    ----------
    mesh : str, os.PathLike or meshio.Mesh
        Closed surface, see :func:`read_surface`.
    dx : float
        Lattice spacing (> 0).
    origin : sequence of float, length dim
        Lattice anchor: points are ``origin + (i + 0.5) * dx`` on each axis.
    dim : {3, 2}
    max_points : float, optional
        Largest number of lattice points the mesh's bounding box may hold.

    Returns
    -------
    ndarray, float64, shape (k, dim)
        Positions in lattice order (axis 0 fastest).

    Raises
    ------
    ValueError
        Bad dx, origin or dim, a mesh :func:`read_surface` rejects, or a bounding box of
        more than ``max_points`` lattice points.
    """
    dim, dx, o = _prepare(dx, origin, dim)
    v, c = read_surface(mesh, dim)
    first, n = _grid(v.min(axis=0), v.max(axis=0), o, dx, max_points, _label(mesh))
    if (n == 0).any():
        return np.empty((0, dim))
    keys = _lattice_crossings(_Surface(v, c), o, dx, first, n)
    ncol = int(np.prod(n[:-1]))
    b = n[-1] + 1
    col, kt = keys // b, keys % b
    # per column: rank r of each crossing, m crossings; counted from the top, crossing
    # q = m - 1 - r closes an inside interval when q is even (it opens at the one below)
    ncross = np.bincount(col, minlength=ncol)
    r = np.arange(len(keys)) - (np.cumsum(ncross) - ncross)[col]
    q = ncross[col] - 1 - r
    end = np.flatnonzero(q % 2 == 0)
    stop = kt[end]
    start = np.where(r[end] > 0, kt[np.maximum(end - 1, 0)], 0)
    length = stop - start
    tot = int(length.sum())
    k = np.arange(tot, dtype=np.int64) - np.repeat(np.cumsum(length) - length, length) + np.repeat(start, length)
    flat = np.sort(k * ncol + np.repeat(col[end], length))
    return _positions(flat, first, n, o, dx)


class _Distance:
    """Squared point-cell distances (3-D: triangles, 2-D: segments) for (cell, point) pairs."""

    def __init__(self, vertices: np.ndarray, cells: np.ndarray):
        k = vertices[cells]
        a, e0 = k[:, 0], k[:, 1] - k[:, 0]
        d00 = (e0 * e0).sum(axis=1)
        if vertices.shape[1] == 3:
            e1 = k[:, 2] - k[:, 0]
            nrm = np.cross(e0, e1)
            d01, d11 = (e0 * e1).sum(axis=1), (e1 * e1).sum(axis=1)
            d22 = ((e1 - e0) ** 2).sum(axis=1)
            nn = (nrm * nrm).sum(axis=1)
            self.plane = np.hstack([a, nrm, nn[:, None]])  # gathered for every pair
            self.rest = np.hstack([e0, e1, d00[:, None], d01[:, None], d11[:, None], d22[:, None]])
        else:
            self.plane = np.hstack([a, e0, d00[:, None]])
        self.dim = vertices.shape[1]

    def __call__(self, e: np.ndarray, p: np.ndarray, r2: float) -> tuple[np.ndarray, np.ndarray]:
        """Pairs within sqrt(r2): a mask over the pairs and the squared distances of those kept."""
        t = self.plane[e]
        ap = p - t[:, : self.dim]
        if self.dim == 2:
            d20 = ap[:, 0] * t[:, 2] + ap[:, 1] * t[:, 3]
            pp = ap[:, 0] * ap[:, 0] + ap[:, 1] * ap[:, 1]
            u = np.clip(d20 / t[:, 4], 0.0, 1.0)
            d2 = pp - 2 * u * d20 + u * u * t[:, 4]
            return d2 <= r2, d2
        s = ap[:, 0] * t[:, 3] + ap[:, 1] * t[:, 4] + ap[:, 2] * t[:, 5]
        nn = t[:, 6]
        keep = (s * s <= r2 * nn * (1 + 1e-12)) | (nn == 0)  # the plane is not farther than r
        ap, s, nn = ap[keep], s[keep], nn[keep]
        t = self.rest[e[keep]]
        x, y, z = ap[:, 0], ap[:, 1], ap[:, 2]
        d00, d01, d11, d22 = t[:, 6], t[:, 7], t[:, 8], t[:, 9]
        d20 = x * t[:, 0] + y * t[:, 1] + z * t[:, 2]
        d21 = x * t[:, 3] + y * t[:, 4] + z * t[:, 5]
        pp = x * x + y * y + z * z
        with np.errstate(invalid="ignore", divide="ignore"):
            v = (d11 * d20 - d01 * d21) / nn
            w = (d00 * d21 - d01 * d20) / nn
            over = (v >= 0) & (w >= 0) & (v + w <= 1) & (nn > 0)  # foot of the normal on the face
            u = np.clip(d20 / d00, 0.0, 1.0)
            d2 = pp - 2 * u * d20 + u * u * d00  # edge a-b
            u = np.clip(d21 / d11, 0.0, 1.0)
            d2 = np.minimum(d2, pp - 2 * u * d21 + u * u * d11)  # edge a-c
            bc = d21 - d20 - d01 + d00  # (p - b) . (c - b)
            u = np.clip(bc / d22, 0.0, 1.0)
            d2 = np.minimum(d2, pp - 2 * d20 + d00 - 2 * u * bc + u * u * d22)  # edge b-c
            d2 = np.where(over, s * s / nn, d2)
        near = d2 <= r2
        keep[keep] = near
        return keep, d2[near]


def wall_layers(mesh, dx, origin, layers, side: str = "inside", dim: int = 3, *, max_points: float = 5e7) -> np.ndarray:
    """Lattice points within ``layers * dx`` of a closed surface, on one side of it.

    Parameters
    ----------
    mesh : str, os.PathLike or meshio.Mesh
        Closed surface, see :func:`read_surface`.
    dx : float
        Lattice spacing (> 0).
    origin : sequence of float, length dim
        Lattice anchor: points are ``origin + (i + 0.5) * dx`` on each axis.
    layers : float
        Wall thickness in lattice spacings (> 0); a point is kept when its exact distance
        to the surface is at most ``layers * dx``.
    side : {"inside", "outside"}
        "inside": the mesh is a solid obstacle and the wall fills its skin under the
        surface. "outside": the mesh bounds the fluid and the wall surrounds it.
    dim : {3, 2}
    max_points : float, optional
        Largest number of lattice points the bounding box grown by ``layers * dx`` may hold.

    Returns
    -------
    ndarray, float64, shape (k, dim)
        Positions in lattice order (axis 0 fastest).

    Raises
    ------
    ValueError
        As :func:`fill`, and for a bad ``layers`` or ``side``.
    """
    dim, dx, o = _prepare(dx, origin, dim)
    if side not in ("inside", "outside"):
        raise ValueError(f"side: expected 'inside' or 'outside', got {side!r}")
    try:
        lay = float(layers)
    except (TypeError, ValueError):
        lay = float("nan")
    if not (np.isfinite(lay) and lay > 0):
        raise ValueError(f"layers: expected a finite number of lattice spacings > 0, got {layers!r}")
    v, c = read_surface(mesh, dim)
    reach = lay * dx
    first, n = _grid(v.min(axis=0) - reach, v.max(axis=0) + reach, o, dx, max_points, _label(mesh))
    if (n == 0).any():
        return np.empty((0, dim))
    surf = _Surface(v, c)
    lo = np.maximum(_first_at_least(surf.lo - reach, o, dx), first)
    hi = np.minimum(_last_at_most(surf.hi + reach, o, dx), first + n - 1)
    r2 = reach * reach
    dist = _Distance(v, c)
    near = np.zeros(int(np.prod(n)), dtype=bool)  # a point is kept iff its minimum distance <= reach
    for e, idx in _box_pairs(lo, hi - lo + 1):
        keep, _ = dist(e, _coord(idx, o, dx), r2)
        near[_flat(idx[keep], first, n)] = True
    flat = np.flatnonzero(near)
    keys = _lattice_crossings(surf, o, dx, first, n)
    ins = _inside_flat(keys, flat, n)
    flat = flat[ins] if side == "inside" else flat[~ins]
    return _positions(flat, first, n, o, dx)
