"""sphjet.geometry: lattice fill and wall layers from closed surface meshes (numpy + meshio only)."""

import meshio
import numpy as np
import pytest
from sphjet import geometry

CUBE_TRIS = np.array(
    [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
     [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]]
)  # fmt: skip
# the same cube with every face split along its other diagonal
CUBE_TRIS_ANTI = np.array(
    [[0, 3, 1], [1, 3, 2], [4, 5, 7], [5, 6, 7], [0, 1, 4], [1, 5, 4],
     [1, 2, 5], [2, 6, 5], [2, 3, 6], [3, 7, 6], [3, 0, 7], [0, 4, 7]]
)  # fmt: skip


def cube(lo, hi, tris=CUBE_TRIS):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    pts = np.array(
        [[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
         [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], dtype=float
    )  # fmt: skip
    return pts, tris.copy()


def icosphere(level):
    t = (1 + 5**0.5) / 2
    v = np.array(
        [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], dtype=float
    )  # fmt: skip
    f = np.array(
        [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    )  # fmt: skip
    v /= np.linalg.norm(v, axis=1)[:, None]
    for _ in range(level):
        e = np.sort(f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        uniq, inv = np.unique(e, axis=0, return_inverse=True)
        mid = v[uniq].mean(axis=1)
        mid /= np.linalg.norm(mid, axis=1)[:, None]
        m = inv.reshape(-1, 3) + len(v)  # midpoints of edges (0,1), (1,2), (2,0)
        v = np.vstack([v, mid])
        a, b, c = f.T
        ab, bc, ca = m.T
        f = np.concatenate([np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]])
    return v, f


def write_stl(path, pts, tris):
    meshio.write(path, meshio.Mesh(pts, [("triangle", tris)]))
    return path


def box_points(lo, hi, origin, dx):
    """Lattice points with integer indices lo <= i < hi per axis, in lattice order."""
    axes = [np.arange(a, b) for a, b in zip(lo, hi)]
    idx = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(lo))
    idx = idx[np.lexsort(idx.T)]  # axis 0 fastest
    return np.asarray(origin) + (idx + 0.5) * dx


def lattice(lo, hi, origin, dx):
    """All lattice points with coordinates in [lo, hi] (per axis), lattice order."""
    origin = np.asarray(origin, float)
    a = np.floor((np.asarray(lo) - origin) / dx).astype(int) - 1
    b = np.ceil((np.asarray(hi) - origin) / dx).astype(int) + 1
    return box_points(a, b, origin, dx)


def volume(pts, tris):
    a, b, c = pts[tris[:, 0]], pts[tris[:, 1]], pts[tris[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0


def winding_number(p, pts, tris):
    """Generalized winding number (solid angles, Van Oosterom-Strackee), O(N M)."""
    a = pts[tris[:, 0]][None] - p[:, None]
    b = pts[tris[:, 1]][None] - p[:, None]
    c = pts[tris[:, 2]][None] - p[:, None]
    la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
    num = np.einsum("nmi,nmi->nm", a, np.cross(b, c))
    den = la * lb * lc + np.einsum("nmi,nmi->nm", a, b) * lc
    den += np.einsum("nmi,nmi->nm", b, c) * la + np.einsum("nmi,nmi->nm", c, a) * lb
    return 2 * np.arctan2(num, den).sum(axis=1) / (4 * np.pi)


def distance(p, pts, tris):
    """Exact point-triangle distances, brute force O(N M): the plane where the foot of the
    normal falls on the face, else the nearest edge."""
    out = np.full(len(p), np.inf)
    for a, b, c in pts[tris]:
        n = np.cross(b - a, c - a)
        foot = np.ones(len(p), dtype=bool)
        for u, v in ((a, b), (b, c), (c, a)):
            foot &= np.cross(v - u, p - u) @ n >= 0
        d = np.where(foot, np.abs((p - a) @ n) / np.linalg.norm(n), np.inf)
        for u, v in ((a, b), (b, c), (c, a)):
            t = np.clip((p - u) @ (v - u) / ((v - u) @ (v - u)), 0, 1)
            d = np.minimum(d, np.linalg.norm(p - u - t[:, None] * (v - u), axis=1))
        out = np.minimum(out, d)
    return out


def assert_lattice_order(pos):
    order = np.lexsort(pos.T)  # last key (last axis) primary, axis 0 fastest
    assert np.array_equal(order, np.arange(len(pos)))


ORIGIN = np.array([0.013, -0.2, 0.7])
DX = 0.1  # not a binary fraction: lattice and mesh coordinates carry rounding


# --------------------------------------------------------------------------- read_surface


def test_read_surface_merges_duplicates_and_splits_quads(tmp_path):
    pts, _ = cube((0, 0, 0), (1, 1, 1))
    quads = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
    # every quad with its own four points: closed only once exact duplicates are merged
    soup = pts[quads.reshape(-1)]
    path = tmp_path / "quads.vtu"
    meshio.write(path, meshio.Mesh(soup, [("quad", np.arange(24).reshape(6, 4))]))
    v, c = geometry.read_surface(path)
    assert v.dtype == np.float64 and v.shape == (8, 3)
    assert c.dtype == np.int64 and c.shape == (12, 3)
    assert geometry.fill(path, 0.25, (0, 0, 0)).shape == (64, 3)


def test_read_surface_2d_drops_z(tmp_path):
    n = 12
    t = 2 * np.pi * np.arange(n) / n
    pts = np.c_[np.cos(t), np.sin(t), np.zeros(n)]
    path = tmp_path / "ring.vtk"
    meshio.write(path, meshio.Mesh(pts, [("line", np.c_[np.arange(n), (np.arange(n) + 1) % n])]))
    v, c = geometry.read_surface(path, dim=2)
    assert v.shape == (n, 2) and c.shape == (n, 2)


# --------------------------------------------------------------------------- fill


@pytest.mark.parametrize("tris", [CUBE_TRIS, CUBE_TRIS_ANTI], ids=["diagonal", "anti-diagonal"])
def test_fill_cube_exact(tmp_path, tris):
    # faces half-way between lattice planes; the faces' diagonals (x - y or x + y constant)
    # pass exactly through lattice columns, each shared by two triangles
    lo, hi = np.array([3, -2, 5]), np.array([13, 8, 17])
    pts, tris = cube(ORIGIN + lo * DX, ORIGIN + hi * DX, tris)
    pos = geometry.fill(write_stl(tmp_path / "cube.stl", pts, tris), DX, ORIGIN)
    assert pos.dtype == np.float64
    assert len(pos) == 10 * 10 * 12
    assert np.array_equal(pos, box_points(lo, hi, ORIGIN, DX))  # same points, lattice order


def test_fill_cube_on_lattice_points_is_half_open():
    # vertices, edges and faces exactly on lattice points and columns: every hit is
    # decided by the perturbation, giving the half-open box lo <= i < hi
    lo, hi = np.array([2, 3, 4]), np.array([9, 7, 12])
    pts, tris = cube(ORIGIN + (lo + 0.5) * DX, ORIGIN + (hi + 0.5) * DX)
    pos = geometry.fill(meshio.Mesh(pts, [("triangle", tris)]), DX, ORIGIN)
    assert np.array_equal(pos, box_points(lo, hi, ORIGIN, DX))


@pytest.mark.parametrize("offset", [0.0, 0.5], ids=["between-points", "on-points"])
def test_fill_meshes_sharing_a_face_tile(offset):
    a, mid, b = np.array([1, 1, 1]), np.array([6, 4, 5]), np.array([11, 9, 8])
    parts = []
    for lo, hi in [(a, [mid[0], b[1], b[2]]), ([mid[0], a[1], a[2]], b)]:
        pts, tris = cube(ORIGIN + (np.array(lo) + offset) * DX, ORIGIN + (np.array(hi) + offset) * DX)
        parts.append(geometry.fill(meshio.Mesh(pts, [("triangle", tris)]), DX, ORIGIN))
    whole = np.concatenate(parts)
    assert len(np.unique(whole, axis=0)) == len(whole)  # no point taken twice
    assert len(whole) == np.prod(b - a)


def test_fill_hollow_cube_parity(tmp_path):
    # two closed surfaces in one mesh, both outward: parity, not winding, makes the cavity
    outer = cube(ORIGIN + 2 * DX, ORIGIN + 14 * DX)
    inner = cube(ORIGIN + 6 * DX, ORIGIN + 9 * DX)
    pts = np.vstack([outer[0], inner[0]])
    tris = np.vstack([outer[1], inner[1] + 8])
    pos = geometry.fill(write_stl(tmp_path / "hollow.stl", pts, tris), DX, ORIGIN)
    full = box_points([2] * 3, [14] * 3, ORIGIN, DX)
    hole = box_points([6] * 3, [9] * 3, ORIGIN, DX)
    assert len(pos) == 12**3 - 3**3
    keep = ~(np.abs(full[:, None] - hole[None]).max(axis=2) < DX / 4).any(axis=1)
    assert np.array_equal(pos, full[keep])


def test_fill_sphere(tmp_path):
    dx, origin = 0.1, np.array([0.0, 0.0, 0.0])
    centre, radius = np.array([0.31, -0.17, 0.26]), 1.23  # 12.3 dx
    v, f = icosphere(3)  # 1280 triangles
    pts = centre + radius * v
    pos = geometry.fill(write_stl(tmp_path / "sphere.stl", pts, f), dx, origin)
    assert_lattice_order(pos)
    r = np.linalg.norm(pos - centre, axis=1)
    assert r.max() < radius  # inside the circumscribed sphere (vertices on it)
    r_eq = (3 * volume(pts, f) / (4 * np.pi)) ** (1 / 3)
    grid = lattice(centre - radius, centre + radius, origin, dx)
    rg = np.linalg.norm(grid - centre, axis=1)
    expected = int((rg < r_eq).sum())
    assert abs(len(pos) - expected) <= 0.01 * expected
    # every lattice point well inside the inscribed sphere is taken
    a, b, c = pts[f[:, 0]], pts[f[:, 1]], pts[f[:, 2]]
    n = np.cross(b - a, c - a)
    r_in = np.min(np.einsum("ij,ij->i", a - centre, n) / np.linalg.norm(n, axis=1))
    assert (rg < r_in - 1e-9).sum() == (r < r_in - 1e-9).sum()


def test_fill_torus(tmp_path):
    dx, origin = 0.1, np.array([0.05, 0.0, -0.03])
    big, small, nu, nv = 1.0, 0.4, 64, 32
    u = 2 * np.pi * np.arange(nu) / nu
    w = 2 * np.pi * np.arange(nv) / nv
    uu, ww = np.meshgrid(u, w, indexing="ij")
    pts = np.c_[
        ((big + small * np.cos(ww)) * np.cos(uu)).ravel(),
        ((big + small * np.cos(ww)) * np.sin(uu)).ravel(),
        (small * np.sin(ww)).ravel(),
    ]
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    p00, p10 = i * nv + j, ((i + 1) % nu) * nv + j
    p01, p11 = i * nv + (j + 1) % nv, ((i + 1) % nu) * nv + (j + 1) % nv
    quads = np.c_[p00.ravel(), p10.ravel(), p11.ravel(), p01.ravel()]
    path = tmp_path / "torus.vtu"
    meshio.write(path, meshio.Mesh(pts, [("quad", quads)]))
    pos = geometry.fill(path, dx, origin)
    ring = np.hypot(np.hypot(pos[:, 0], pos[:, 1]) - big, pos[:, 2])
    assert ring.max() < small * 1.01
    grid = lattice([-1.5, -1.5, -0.5], [1.5, 1.5, 0.5], origin, dx)
    rg = np.hypot(np.hypot(grid[:, 0], grid[:, 1]) - big, grid[:, 2])
    deep = rg < 0.95 * small
    assert deep.sum() == (ring < 0.95 * small).sum()  # all of the tube's core is taken
    expected = (rg < small).sum()
    assert abs(len(pos) - expected) <= 0.02 * expected
    assert not (np.hypot(pos[:, 0], pos[:, 1]) < big - small - 0.01).any()  # the hole stays empty


def circle_2d(n, radius, centre):
    t = 2 * np.pi * np.arange(n) / n
    pts = np.c_[centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t), np.zeros(n)]
    segs = np.c_[np.arange(n), (np.arange(n) + 1) % n]
    return pts, segs


def test_fill_circle_2d(tmp_path):
    dx, origin = 0.05, np.array([0.01, -0.02])
    centre, radius, n = np.array([0.2, 0.3]), 1.0, 200  # 20 dx
    pts, segs = circle_2d(n, radius, centre)
    path = tmp_path / "circle.vtu"
    meshio.write(path, meshio.Mesh(pts, [("line", segs)]))
    pos = geometry.fill(path, dx, origin, dim=2)
    assert pos.shape[1] == 2
    assert_lattice_order(pos)
    assert abs(len(pos) - np.pi * radius**2 / dx**2) <= 0.01 * np.pi * radius**2 / dx**2
    # exact: a convex polygon is the intersection of its edges' half-planes
    grid = lattice(centre - radius, centre + radius, origin, dx)
    a, b = pts[segs[:, 0], :2], pts[segs[:, 1], :2]
    side = (b - a)[None, :, 0] * (grid[:, None, 1] - a[None, :, 1])
    side -= (b - a)[None, :, 1] * (grid[:, None, 0] - a[None, :, 0])
    assert np.array_equal(pos, grid[(side > 0).all(axis=1)])


def test_fill_square_2d_on_lattice_points_is_half_open():
    dx, origin = 0.1, np.array([0.3, -0.7])
    lo, hi = np.array([2, -3]), np.array([9, 4])
    c0, c1 = origin + (lo + 0.5) * dx, origin + (hi + 0.5) * dx
    pts = np.array([[c0[0], c0[1]], [c1[0], c0[1]], [c1[0], c1[1]], [c0[0], c1[1]]])
    mesh = meshio.Mesh(pts, [("line", np.array([[0, 1], [1, 2], [2, 3], [3, 0]]))])
    assert np.array_equal(geometry.fill(mesh, dx, origin, dim=2), box_points(lo, hi, origin, dx))


# --------------------------------------------------------------------------- inside


def random_closed_mesh(rng):
    v, f = icosphere(2)  # 320 triangles, star-shaped after radial noise: still closed and simple
    v = v * rng.uniform(0.7, 1.3, size=(len(v), 1))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return v @ q.T + rng.normal(size=3), f


def test_inside_matches_winding_number():
    rng = np.random.default_rng(7)
    pts, tris = random_closed_mesh(rng)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    p = rng.uniform(lo - 0.1, hi + 0.1, size=(3000, 3))
    # columns through every vertex and through edge points: the ray hits vertices and edges
    z = rng.uniform(lo[2] - 0.1, hi[2] + 0.1, size=len(pts))
    at_vertex = np.c_[pts[:, :2], z]
    a, b = pts[tris[:, 0]], pts[tris[:, 1]]
    at_edge = np.c_[(a[:, :2] + b[:, :2]) / 2, rng.uniform(lo[2], hi[2], size=len(a))]
    p = np.vstack([p, at_vertex, at_edge])
    got = geometry.inside(p, pts, tris)
    ref = np.abs(winding_number(p, pts, tris)) > 0.5
    assert got.sum() > 500
    assert np.array_equal(got, ref)
    assert np.array_equal(geometry.inside(p, pts, tris[:, ::-1]), ref)  # orientation-free


def test_inside_vertices_within_ulps_of_lattice_columns():
    # vertices snapped onto lattice columns then nudged by a few ulps: the float orientation
    # test alone gets whole columns wrong here (tested: 3 of these 20 meshes), the exact
    # fallback none; lattice points on the surface itself (vertical faces) are left out
    dx, origin = 0.1, np.array([0.013, -0.2, 0.7])
    for seed in range(20):
        rng = np.random.default_rng(seed)
        v, f = icosphere(1)
        pts = v * rng.uniform(0.8, 1.2, (len(v), 1))
        i = np.round((pts[:, :2] - origin[:2]) / dx - 0.5)
        pts[:, :2] = origin[:2] + (i + 0.5) * dx
        pts[:, :2] += rng.integers(-3, 4, size=pts[:, :2].shape) * np.spacing(pts[:, :2])
        grid = lattice(pts.min(axis=0), pts.max(axis=0), origin, dx)
        got = geometry.inside(grid, pts, f)
        on_column = (np.abs(grid[:, None, :2] - pts[None, :, :2]).max(axis=2) < 1e-9).any(axis=1)
        p, got = grid[on_column], got[on_column]
        off = distance(p, pts, f) > 1e-9
        ref = np.abs(winding_number(p, pts, f)) > 0.5
        assert np.array_equal(got[off], ref[off]), seed


def test_inside_2d_matches_winding_number():
    rng = np.random.default_rng(3)
    n = 60
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.5, 1.5, n)
    pts = np.c_[r * np.cos(t), r * np.sin(t)]
    segs = np.c_[np.arange(n), (np.arange(n) + 1) % n]
    p = np.vstack([rng.uniform(-1.6, 1.6, size=(4000, 2)), np.c_[pts[:, 0], rng.uniform(-1.6, 1.6, n)]])
    d1 = pts[segs[:, 0]][None] - p[:, None]
    d2 = pts[segs[:, 1]][None] - p[:, None]
    ang = np.arctan2(d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0], (d1 * d2).sum(axis=2))
    ref = np.abs(ang.sum(axis=1) / (2 * np.pi)) > 0.5
    assert np.array_equal(geometry.inside(p, pts, segs), ref)


def test_inside_lattice_matches_fill():
    v, f = icosphere(2)
    pts = 0.55 * v + 0.02
    grid = lattice(pts.min(axis=0), pts.max(axis=0), ORIGIN, DX)
    mask = geometry.inside(grid, pts, f)
    assert np.array_equal(grid[mask], geometry.fill(meshio.Mesh(pts, [("triangle", f)]), DX, ORIGIN))


# --------------------------------------------------------------------------- wall_layers


def test_wall_layers_cube_inside(tmp_path):
    n = 10
    pts, tris = cube(ORIGIN + 2 * DX, ORIGIN + (2 + n) * DX)
    path = write_stl(tmp_path / "block.stl", pts, tris)
    pos = geometry.wall_layers(path, DX, ORIGIN, 3, side="inside")
    assert len(pos) == n**3 - (n - 6) ** 3
    full = box_points([2] * 3, [2 + n] * 3, ORIGIN, DX)
    idx = np.rint((full - ORIGIN) / DX - 0.5).astype(int) - 2
    skin = ((idx < 3) | (idx >= n - 3)).any(axis=1)
    assert np.array_equal(pos, full[skin])


def test_wall_layers_cube_outside(tmp_path):
    n = 6
    lo, hi = ORIGIN + 2 * DX, ORIGIN + (2 + n) * DX
    pts, tris = cube(lo, hi)
    pos = geometry.wall_layers(write_stl(tmp_path / "tank.stl", pts, tris), DX, ORIGIN, 3, side="outside")
    assert_lattice_order(pos)
    grid = lattice(lo - 4 * DX, hi + 4 * DX, ORIGIN, DX)
    gap = np.maximum(np.maximum(lo - grid, grid - hi), 0)  # Euclidean distance to a solid box
    dist = np.linalg.norm(gap, axis=1)
    expected = grid[(dist > 0) & (dist <= 3 * DX)]
    assert np.array_equal(pos, expected)
    # the box formula: 6 face slabs, 12 edge bars and 8 corner blocks, 3 dx thick
    edge = sum(1 for i in range(3) for j in range(3) if (i + 0.5) ** 2 + (j + 0.5) ** 2 <= 9)
    cube_ = [(i + 0.5) ** 2 + (j + 0.5) ** 2 + (k + 0.5) ** 2 for i in range(3) for j in range(3) for k in range(3)]
    corner = sum(1 for r in cube_ if r <= 9)
    assert len(expected) == 6 * 3 * n * n + 12 * n * edge + 8 * corner


def test_wall_layers_random_mesh_brute_force():
    rng = np.random.default_rng(11)
    v, f = icosphere(1)  # 80 triangles of all orientations
    pts = v * rng.uniform(0.7, 1.3, size=(len(v), 1))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    pts = pts @ q.T + rng.normal(size=3)
    dx, origin, layers = 0.15, rng.normal(size=3), 2
    mesh = meshio.Mesh(pts, [("triangle", f)])
    grid = lattice(pts.min(axis=0) - layers * dx, pts.max(axis=0) + layers * dx, origin, dx)
    d = distance(grid, pts, f)
    assert np.abs(d - layers * dx).min() > 1e-9  # no ties at the threshold
    ins = np.abs(winding_number(grid, pts, f)) > 0.5
    near = d <= layers * dx
    assert np.array_equal(geometry.wall_layers(mesh, dx, origin, layers, "inside"), grid[near & ins])
    assert np.array_equal(geometry.wall_layers(mesh, dx, origin, layers, "outside"), grid[near & ~ins])
    assert np.array_equal(geometry.fill(mesh, dx, origin), grid[ins])


def test_wall_layers_square_2d():
    dx, origin, n = 0.1, np.array([0.0, 0.0]), 12
    c0, c1 = origin + 1 * dx, origin + (1 + n) * dx
    pts = np.array([[c0[0], c0[1]], [c1[0], c0[1]], [c1[0], c1[1]], [c0[0], c1[1]]])
    mesh = meshio.Mesh(pts, [("line", np.array([[0, 1], [1, 2], [2, 3], [3, 0]]))])
    assert len(geometry.wall_layers(mesh, dx, origin, 3, "inside", dim=2)) == n**2 - (n - 6) ** 2
    corner = sum(1 for i in range(3) for j in range(3) if (i + 0.5) ** 2 + (j + 0.5) ** 2 <= 9)
    assert len(geometry.wall_layers(mesh, dx, origin, 3, "outside", dim=2)) == 4 * 3 * n + 4 * corner


# --------------------------------------------------------------------------- errors


def test_open_mesh_rejected(tmp_path):
    pts, tris = cube((0, 0, 0), (1, 1, 1))
    path = write_stl(tmp_path / "open.stl", pts, tris[2:])  # bottom face missing
    with pytest.raises(ValueError, match=r"open\.stl: the surface is not closed: 4 edges belong to one triangle only"):
        geometry.fill(path, 0.1, (0, 0, 0))
    with pytest.raises(ValueError, match=r"open\.stl: the surface is not closed"):
        geometry.wall_layers(path, 0.1, (0, 0, 0), 2)


def test_open_polyline_rejected(tmp_path):
    pts, segs = circle_2d(10, 1.0, (0, 0))
    path = tmp_path / "arc.vtu"
    meshio.write(path, meshio.Mesh(pts, [("line", segs[:-1])]))
    with pytest.raises(ValueError, match=r"arc\.vtu: the curve is not closed: 2 vertices belong to one segment only"):
        geometry.fill(path, 0.1, (0, 0), dim=2)


def test_missing_file_rejected(tmp_path):
    with pytest.raises(ValueError, match=r"nothere\.stl: no such file"):
        geometry.fill(tmp_path / "nothere.stl", 0.1, (0, 0, 0))


def test_unreadable_and_wrong_cells_rejected(tmp_path):
    bad = tmp_path / "junk.stl"
    bad.write_text("solid junk\n this is not an stl file\n")
    with pytest.raises(ValueError, match=r"junk\.stl: cannot be read by meshio"):
        geometry.read_surface(bad)
    pts, segs = circle_2d(8, 1.0, (0, 0))
    lines = tmp_path / "lines.vtu"
    meshio.write(lines, meshio.Mesh(pts, [("line", segs)]))
    with pytest.raises(ValueError, match=r"lines\.vtu: no triangle or quad cells \(found: line\)"):
        geometry.read_surface(lines)
    tilted = tmp_path / "tilted.vtu"
    meshio.write(tilted, meshio.Mesh(pts + [0, 0, 0.5], [("line", segs)]))
    with pytest.raises(ValueError, match=r"tilted\.vtu: points have z up to 0\.5"):
        geometry.read_surface(tilted, dim=2)
    nan = meshio.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]]), [("triangle", np.array([[0, 1, 2]]))])
    with pytest.raises(ValueError, match=r"mesh: 1 points have non-finite coordinates"):
        geometry.read_surface(nan)


def test_bad_arguments_rejected(tmp_path):
    path = write_stl(tmp_path / "c.stl", *cube((0, 0, 0), (1, 1, 1)))
    with pytest.raises(ValueError, match=r"side: expected 'inside' or 'outside', got 'middle'"):
        geometry.wall_layers(path, 0.1, (0, 0, 0), 3, side="middle")
    for dx in (0, -0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match=r"dx: expected a finite lattice spacing > 0"):
            geometry.fill(path, dx, (0, 0, 0))
        with pytest.raises(ValueError, match=r"dx: expected a finite lattice spacing > 0"):
            geometry.wall_layers(path, dx, (0, 0, 0), 3)
    with pytest.raises(ValueError, match=r"origin: expected 3 finite coordinates"):
        geometry.fill(path, 0.1, (0, 0))
    with pytest.raises(ValueError, match=r"layers: expected"):
        geometry.wall_layers(path, 0.1, (0, 0, 0), 0)
    with pytest.raises(ValueError, match=r"c\.stl: the bounding box needs .* max_points=1e\+03"):
        geometry.fill(path, 0.01, (0, 0, 0), max_points=1e3)
    with pytest.raises(ValueError, match=r"origin: the mesh lies .* lattice spacings from it"):
        geometry.fill(path, 0.1, (1e30, 0, 0))
    with pytest.raises(ValueError, match=r"max_points: expected a number of lattice points > 0"):
        geometry.fill(path, 0.1, (0, 0, 0), max_points=0)
    with pytest.raises(ValueError, match=r"dim: expected 2 or 3"):
        geometry.fill(path, 0.1, (0, 0, 0), dim=4)
