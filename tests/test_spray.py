"""sphjet.analysis.spray: drops from particle arrays, drop-size statistics and fits."""

import math

import numpy as np
import pytest
from scipy import stats
from sphjet.analysis import spray
from sphjet.analysis.jets import Plane, hasson_peck, taylor_rim
from sphjet.analysis.spray import DEFAULT_LINK_OVER_DX, components, drops, fit_gamma, fit_rosin_rammler, histogram

LINK = DEFAULT_LINK_OVER_DX  # dx = 1 unless a test says otherwise


def lattice(centre, reach, inside):
    """Integer lattice points p (spacing 1) within ``reach`` of ``centre`` with inside(p)."""
    centre = np.asarray(centre, dtype=float)
    axes = [np.arange(math.floor(c - reach), math.ceil(c + reach) + 1) for c in centre]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(centre)).astype(float)
    return g[inside(g)]


def ball(centre, r):
    """Lattice sphere (3-D) or disc (2-D): the points within r of centre."""
    c = np.asarray(centre, dtype=float)
    return lattice(c, r, lambda g: np.sum((g - c) ** 2, axis=1) <= r * r)


def capsule(a, b, r):
    """Lattice capsule: the points within r of the segment ab (a cylinder with hemispherical caps)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ab = b - a

    def inside(g):
        t = np.clip((g - a) @ ab / (ab @ ab), 0.0, 1.0)
        return np.sum((g - a - t[:, None] * ab) ** 2, axis=1) <= r * r

    return lattice((a + b) / 2, np.linalg.norm(ab) / 2 + r, inside)


def sphere_d(v):
    return (6 * v / math.pi) ** (1 / 3)


def shuffled(rng, *arrays):
    """The arrays concatenated, plus the shape index of each row, in a random particle order."""
    p = np.concatenate(arrays)
    which = np.repeat(np.arange(len(arrays)), [len(a) for a in arrays])
    o = rng.permutation(len(p))
    return p[o], which[o]


def union_find_labels(points, link):
    """O(N²) reference: union-find over all pairs closer than link, labels ordered like components()."""
    n = len(points)
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    d2 = np.sum((points[:, None, :] - points[None, :, :]) ** 2, axis=-1)
    for i, j in zip(*np.nonzero(np.triu(d2 < link * link, 1)), strict=True):
        ri, rj = root(int(i)), root(int(j))
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    roots = [root(i) for i in range(n)]
    members = {}
    for i, r in enumerate(roots):
        members.setdefault(r, []).append(i)
    groups = sorted(members.values(), key=lambda m: (-len(m), m[0]))
    labels = np.empty(n, dtype=int)
    for k, m in enumerate(groups):
        labels[m] = k
    return labels


# ----------------------------------------------------------------------------------- drops


def test_lattice_spheres_and_capsule_3d():
    rng = np.random.default_rng(1)
    # Off-lattice centres; centres at least r1 + r2 + 3 apart, so the gaps are over 2 dx.
    shapes = [
        (ball([0.3, 0.1, 0.7], 4), (0.3, 0.1, 0.7), 4 / 3 * math.pi * 4**3),
        (ball([20.2, 0.6, 0.4], 6), (20.2, 0.6, 0.4), 4 / 3 * math.pi * 6**3),
        (ball([0.5, 25.5, 0.2], 9), (0.5, 25.5, 0.2), 4 / 3 * math.pi * 9**3),
        # tilted capsule, radius 3, axis length 20: a ligament
        (capsule([30.1, 20.3, 3.2], [45.1, 33.3, 9.2], 3), (37.6, 26.8, 6.2), math.pi * 9 * 20 + 4 / 3 * math.pi * 27),
    ]
    p, which = shuffled(rng, *[s[0] for s in shapes])
    d = drops(p, np.ones(len(p)), LINK)

    assert len(d["volume"]) == 4
    assert np.all(np.diff(d["volume"]) <= 0), "largest volume first"
    assert d["n_particles"].dtype.kind == "i"
    labels = components(p, LINK)
    for k in range(4):
        members = labels == d["label"][k]
        shape = np.unique(which[members])
        assert len(shape) == 1, "a drop holds particles of one shape only"
        pts, centre, volume = shapes[shape[0]]
        assert d["n_particles"][k] == len(pts) == np.count_nonzero(members)
        assert d["volume"][k] == len(pts)
        assert d["diameter"][k] == pytest.approx(sphere_d(len(pts)), rel=1e-12)
        assert d["diameter"][k] == pytest.approx(sphere_d(volume), rel=0.02)
        np.testing.assert_allclose(d["centroid"][k], pts.mean(axis=0), atol=1e-9)
        assert np.linalg.norm(d["centroid"][k] - centre) < 0.5
    # the largest is the radius-9 sphere (3071 particles), then the capsule, then r = 6, r = 4
    assert list(d["n_particles"]) == sorted(len(s[0]) for s in shapes)[::-1]


def test_particle_volumes_scale_with_dx():
    dx = 2e-5  # SI: 20 µm spacing, volumes dx³
    pts = ball([0.2, 0.4, 0.1], 6) * dx + np.array([1.5, -0.2, 0.03])
    d = drops(pts, np.full(len(pts), dx**3), LINK * dx)
    assert len(d["volume"]) == 1
    assert d["volume"][0] == pytest.approx(len(pts) * dx**3, rel=1e-12)
    assert d["diameter"][0] == pytest.approx(12 * dx, rel=0.02)
    np.testing.assert_allclose(d["centroid"][0], pts.mean(axis=0), rtol=0, atol=1e-12)


def test_touching_spheres_merge_separated_ones_do_not():
    a = ball([0, 0, 0], 4)
    touching = ball([9, 0, 0], 4)  # nearest particles 1 dx apart (x = 4 and x = 5)
    apart = ball([10, 0, 0], 4)  # nearest particles 2 dx apart (x = 4 and x = 6)
    p = np.concatenate([a, touching])
    d = drops(p, np.ones(len(p)), LINK)
    assert list(d["n_particles"]) == [2 * len(a)]
    p = np.concatenate([a, apart])
    d = drops(p, np.ones(len(p)), LINK)
    assert list(d["n_particles"]) == [len(a), len(a)]


def test_drops_ordered_by_volume_not_particle_count():
    big, small = ball([0, 0, 0], 5), ball([20, 0, 0], 3)
    p = np.concatenate([big, small])
    vol = np.concatenate([np.ones(len(big)), np.full(len(small), 10.0)])  # the smaller body holds more
    d = drops(p, vol, LINK)
    np.testing.assert_array_equal(d["n_particles"], [len(small), len(big)])
    np.testing.assert_array_equal(d["label"], [1, 0])  # components() orders by particle count
    np.testing.assert_allclose(d["volume"], [10.0 * len(small), len(big)])


def test_isolated_particle_is_its_own_drop():
    p = np.concatenate([ball([0, 0, 0], 4), [[0.0, 0.0, 6.0]]])  # 2 dx above the top particle
    d = drops(p, np.ones(len(p)), LINK)
    assert list(d["n_particles"]) == [len(p) - 1, 1]
    assert d["volume"][1] == 1.0
    np.testing.assert_array_equal(d["centroid"][1], [0.0, 0.0, 6.0])
    assert components(p, LINK)[-1] == 1


def test_rigid_velocities_recovered_exactly():
    rng = np.random.default_rng(2)
    p, which = shuffled(rng, ball([0, 0, 0], 4), ball([15, 0, 0], 5), ball([0, 15, 0], 3))
    u_shape = np.array([[1.25, -3.5, 0.1], [-7.0, 0.3, 2.2], [0.0, 0.0, -9.81]])
    u = u_shape[which]
    vol = rng.uniform(0.8, 1.2, len(p))  # unequal particle volumes: the weighting matters
    d = drops(p, vol, LINK, velocities=u)
    labels = components(p, LINK)
    for k in range(3):
        shape = which[labels == d["label"][k]][0]
        np.testing.assert_array_equal(d["velocity"][k], u_shape[shape])
    # with non-uniform velocities, the volume-weighted mean
    u2 = rng.normal(size=p.shape)
    d2 = drops(p, vol, LINK, velocities=u2)
    for k in range(3):
        m = labels == d2["label"][k]
        mean_u = (vol[m, None] * u2[m]).sum(0) / vol[m].sum()
        np.testing.assert_allclose(d2["velocity"][k], mean_u, rtol=1e-12, atol=1e-12)
        mean_p = (vol[m, None] * p[m]).sum(0) / vol[m].sum()
        np.testing.assert_allclose(d2["centroid"][k], mean_p, rtol=1e-12, atol=1e-12)
    assert "velocity" not in drops(p, vol, LINK)


def test_lattice_discs_2d():
    rng = np.random.default_rng(3)
    radii = [5, 8, 12]
    centres = [(0.3, 0.6), (20.1, 0.2), (0.4, 30.7)]
    p, which = shuffled(rng, *[ball(c, r) for c, r in zip(centres, radii, strict=True)])
    d = drops(p, np.ones(len(p)), LINK)
    assert d["centroid"].shape == (3, 2)
    labels = components(p, LINK)
    for k in range(3):
        shape = which[labels == d["label"][k]][0]
        assert d["diameter"][k] == pytest.approx(math.sqrt(4 * d["volume"][k] / math.pi), rel=1e-12)
        assert d["diameter"][k] == pytest.approx(2 * radii[shape], rel=0.02)
        assert np.linalg.norm(d["centroid"][k] - centres[shape]) < 0.5
    assert list(d["diameter"]) == sorted(d["diameter"], reverse=True)


def test_default_link_tolerates_disorder_and_stretch():
    # one body, jittered by 5 % of dx and stretched 4 % along x: still one drop
    rng = np.random.default_rng(4)
    pts = ball([0, 0, 0], 6) * [1.04, 1.0, 0.98] + rng.uniform(-0.05, 0.05, (len(ball([0, 0, 0], 6)), 3))
    assert list(drops(pts, np.ones(len(pts)), LINK)["n_particles"]) == [len(pts)]


# ------------------------------------------------------------------------------ components


@pytest.mark.parametrize("dim", [2, 3])
def test_components_matches_union_find(dim):
    rng = np.random.default_rng(10 + dim)
    pts = rng.uniform(0, 10, (300, dim))
    link = 0.5 if dim == 2 else 1.2  # singletons, many equal-size pairs (ties), clusters of tens
    ref = union_find_labels(pts, link)
    got = components(pts, link)
    assert got.shape == (300,) and got.dtype.kind == "i"
    assert 10 < ref.max() < 290
    np.testing.assert_array_equal(got, ref)


def test_components_order_and_ties():
    small = ball([30, 0, 0], 2)
    big = ball([0, 0, 0], 4)
    other = ball([0, 30, 0], 2)  # same size as small
    p = np.concatenate([small, big, other])
    labels = components(p, LINK)
    np.testing.assert_array_equal(labels[len(small) : len(small) + len(big)], 0)
    np.testing.assert_array_equal(labels[: len(small)], 1)  # tie with `other`: lower particle index
    np.testing.assert_array_equal(labels[len(small) + len(big) :], 2)


def test_link_is_strict():
    p = np.array([[0.0, 0.0], [1.0, 0.0]])
    assert list(components(p, 1.0)) == [0, 1]
    assert list(components(p, 1.0 + 1e-9)) == [0, 0]


def test_empty_input():
    assert components(np.zeros((0, 3)), 1.0).shape == (0,)
    d = drops(np.zeros((0, 2)), np.zeros(0), 1.0, velocities=np.zeros((0, 2)))
    assert d["volume"].shape == (0,) and d["centroid"].shape == (0, 2) and d["velocity"].shape == (0, 2)


# ------------------------------------------------------------------------------ statistics


def test_statistics_hand_computed():
    # resolved: D = 3, 1, 2 with volumes 2, 1, 1; unresolved: D = 0.5 holding 10
    d = [3.0, 1.0, 0.5, 2.0]
    v = [2.0, 1.0, 10.0, 1.0]
    n = [40, 20, 5, 14]
    s = spray.statistics(d, v, n)
    assert s["count"] == 3 and s["count_unresolved"] == 1
    assert s["D10"] == pytest.approx(2.0)
    assert s["D32"] == pytest.approx(36 / 14)
    # sorted D = 1, 2, 3; cumulative volume fraction C = 0.25, 0.5, 1
    assert s["Dv10"] == pytest.approx(1.0)  # p = 0.1 <= C_1
    assert s["Dv50"] == pytest.approx(2.0)
    assert s["Dv90"] == pytest.approx(2.8)  # 2 + (0.9 - 0.5)/(1 - 0.5)
    assert s["span"] == pytest.approx((2.8 - 1.0) / 2.0)
    assert s["resolved_min_diameter"] == 1.0

    # min_particles = 1 counts the small drop: D = 0.5, 1, 2, 3 with V = 10, 1, 1, 2 (C = 10/14, 11/14, ...)
    s = spray.statistics(d, v, n, min_particles=1)
    assert s["count"] == 4 and s["count_unresolved"] == 0
    assert s["Dv50"] == pytest.approx(0.5) and s["resolved_min_diameter"] == 0.5
    assert s["Dv90"] == pytest.approx(2 + (0.9 - 12 / 14) / (2 / 14))

    # volumes default to pi D^3 / 6: weights 1, 8, 27 (C = 1/36, 9/36, 1); every drop resolved
    s = spray.statistics([1.0, 2.0, 3.0])
    assert s["count"] == 3 and s["count_unresolved"] == 0
    assert s["Dv10"] == pytest.approx(1 + (0.1 - 1 / 36) / (8 / 36))
    assert s["Dv50"] == pytest.approx(2 + (0.5 - 9 / 36) / (27 / 36))


def test_statistics_nothing_resolved():
    s = spray.statistics([1.0, 2.0], [1.0, 1.0], [3, 13])
    assert s["count"] == 0 and s["count_unresolved"] == 2
    for key in ("D10", "D32", "Dv10", "Dv50", "Dv90", "span", "resolved_min_diameter"):
        assert math.isnan(s[key]), key
    s = spray.statistics(np.zeros(0))
    assert s["count"] == 0 and math.isnan(s["Dv50"])


def test_statistics_from_drops():
    p = np.concatenate([ball([0, 0, 0], 4), ball([15, 0, 0], 6), [[40.0, 0.0, 0.0]], ball([40, 10, 0], 1)])
    d = drops(p, np.ones(len(p)), LINK)
    s = spray.statistics(d["diameter"], d["volume"], d["n_particles"])
    assert s["count"] == 2 and s["count_unresolved"] == 2  # the single particle and the 7-particle ball
    assert s["resolved_min_diameter"] == pytest.approx(sphere_d(len(ball([0, 0, 0], 4))))


def test_histogram():
    edges, counts, frac = histogram([1.0, 1.5, 2.5, 3.5], [1.0, 1.0, 2.0, 4.0], bins=[1, 2, 3, 4])
    np.testing.assert_array_equal(edges, [1, 2, 3, 4])
    np.testing.assert_array_equal(counts, [2, 1, 1])
    np.testing.assert_allclose(frac, [0.25, 0.25, 0.5])
    edges, counts, frac = histogram([1.0, 2.0, 3.0], bins=[0, 2.5])  # D = 3 out of range
    np.testing.assert_allclose(frac, [9 / 36])
    edges, counts, frac = histogram(np.linspace(1, 2, 50), bins=7)
    assert len(edges) == 8 and counts.sum() == 50 and frac.sum() == pytest.approx(1.0)


# ------------------------------------------------------------------------------------ fits


def test_fit_gamma():
    rng = np.random.default_rng(20)
    shape, scale = 3.0, 12e-6
    d = rng.gamma(shape, scale, 5000)
    a, s = fit_gamma(d)
    assert a == pytest.approx(shape, rel=0.05)
    assert s == pytest.approx(scale, rel=0.05)
    # weighted ML: integer weights are repetitions, and equal weights are no weights
    w = rng.integers(1, 4, 200)
    a1, s1 = fit_gamma(d[:200], w)
    a2, _, s2 = stats.gamma.fit(np.repeat(d[:200], w), floc=0)
    assert (a1, s1) == pytest.approx((a2, s2), rel=1e-6)
    assert fit_gamma(d[:200], np.full(200, 0.3)) == pytest.approx(fit_gamma(d[:200]), rel=1e-6)


def test_fit_rosin_rammler_equal_volume_parcels():
    # diameters drawn from the RR volume distribution, each standing for the same volume
    rng = np.random.default_rng(21)
    X, q = 50e-6, 2.5
    d = X * rng.weibull(q, 5000)
    x_fit, q_fit = fit_rosin_rammler(d, np.full(5000, 1e-12))
    assert x_fit == pytest.approx(X, rel=0.03)
    assert q_fit == pytest.approx(q, rel=0.10)


def test_fit_rosin_rammler_is_the_least_squares_minimum():
    # a small, noisy sample: the fitted (X, q) minimise the squared misfit of Q(D) to the
    # midpoint volume-cumulative distribution; moving either parameter by 1 % makes it worse
    rng = np.random.default_rng(23)
    d = 40e-6 * rng.weibull(1.8, 60)
    v = rng.uniform(0.5, 2.0, 60) * d**3
    x_fit, q_fit = fit_rosin_rammler(d, v)
    o = np.argsort(d)
    c = (np.cumsum(v[o]) - v[o] / 2) / v.sum()

    def misfit(x, q):
        return np.sum((1 - np.exp(-((d[o] / x) ** q)) - c) ** 2)

    best = misfit(x_fit, q_fit)
    for f in (0.99, 1.01):
        assert misfit(x_fit * f, q_fit) > best
        assert misfit(x_fit, q_fit * f) > best


def test_fit_rosin_rammler_weighted_volumes():
    # diameters log-uniform over [X/20, 4X], volumes = RR volume density / sampling density
    rng = np.random.default_rng(22)
    X, q = 50e-6, 2.5
    d = np.exp(rng.uniform(np.log(X / 20), np.log(4 * X), 5000))
    pdf = q / X * (d / X) ** (q - 1) * np.exp(-((d / X) ** q))
    x_fit, q_fit = fit_rosin_rammler(d, pdf * d)
    assert x_fit == pytest.approx(X, rel=0.03)
    assert q_fit == pytest.approx(q, rel=0.10)
    # and a different distribution gives a different fit
    x_other, _ = fit_rosin_rammler(d, pdf * d * d)
    assert abs(x_other / X - 1) > 0.1


# ------------------------------------------------------------------------------- bad input

P3 = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [5.0, 0.0, 0.0]])
ONES = np.ones(3)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: components(np.zeros((4, 4)), 1.0), "positions"),
        (lambda: components(np.zeros(4), 1.0), "positions"),
        (lambda: components([[0.0, np.nan, 0.0]], 1.0), "positions"),
        (lambda: components([["a", "b"]], 1.0), "positions"),
        (lambda: components(P3, 0.0), "link"),
        (lambda: components(P3, -1.0), "link"),
        (lambda: components(P3, math.inf), "link"),
        (lambda: components(P3, "1.5"), "link"),
        (lambda: drops(P3, np.ones(2), 1.5), "volumes"),
        (lambda: drops(P3, [1.0, 0.0, 1.0], 1.5), "volumes"),
        (lambda: drops(P3, [1.0, np.inf, 1.0], 1.5), "volumes"),
        (lambda: drops(P3, ONES, 0), "link"),
        (lambda: drops(P3, ONES, 1.5, velocities=np.zeros((3, 2))), "velocities"),
        (lambda: drops(P3, ONES, 1.5, velocities=np.full((3, 3), np.nan)), "velocities"),
        (lambda: spray.statistics([1.0, -2.0]), "diameters"),
        (lambda: spray.statistics([[1.0, 2.0]]), "diameters"),
        (lambda: spray.statistics([1.0, 2.0], [1.0]), "volumes"),
        (lambda: spray.statistics([1.0, 2.0], [1.0, 0.0]), "volumes"),
        (lambda: spray.statistics([1.0, 2.0], None, [20]), "n_particles"),
        (lambda: spray.statistics([1.0, 2.0], None, [20, 2.5]), "n_particles"),
        (lambda: spray.statistics([1.0, 2.0], min_particles=-1), "min_particles"),
        (lambda: spray.statistics([1.0, 2.0], min_particles=2.5), "min_particles"),
        (lambda: fit_rosin_rammler([1.0, 2.0], [1.0]), "volumes"),
        (lambda: fit_rosin_rammler([2.0, 2.0], [1.0, 1.0]), "diameters"),
        (lambda: fit_gamma([1.0, 2.0, np.nan]), "diameters"),
        (lambda: fit_gamma([1.0, 2.0], [1.0, -1.0]), "weights"),
        (lambda: fit_gamma([3.0, 3.0, 3.0]), "diameters"),
        (lambda: histogram([1.0, 2.0], bins=-1), "bins"),
        (lambda: histogram([1.0, 0.0]), "diameters"),
    ],
)
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=f"^{name}: "):
        call()


# ------------------------------------------------------------------- the edge of a sheet


def _sheet_plane():
    return Plane(np.zeros(3), np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))


def _lattice(dx, lo, hi):
    axes = [np.arange(a + 0.5 * dx, b, dx) for a, b in zip(lo, hi)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)


def test_sheet_edge_of_a_flat_disk_is_its_radius_in_every_bin():
    dx, r0 = 1e-4, 3e-3
    p = _lattice(dx, (-r0, -dx, -r0), (r0, dx, r0))
    p = p[np.hypot(p[:, 0], p[:, 2]) <= r0]
    edges = np.radians(np.arange(-180, 181, 10))
    r = spray.sheet_edge(p, _sheet_plane(), edges)
    assert r.shape == (36,)
    assert np.all(np.abs(r - r0) <= dx)


def test_sheet_edge_leaves_empty_bins_nan():
    p = np.array([[1e-3, 0.0, 1e-4], [2e-3, 0.0, 0.0]])  # both at φ ≈ 0 (the first at 5.7°)
    r = spray.sheet_edge(p, _sheet_plane(), np.radians([-10.0, 10.0, 20.0]))
    assert r[0] == pytest.approx(2e-3) and np.isnan(r[1])


def test_link_closure_finds_where_a_leaf_turns_into_a_stream():
    # A leaf in the x-z plane (half-width 10 dx, 40 dx long, 2 dx thick) feeding a round
    # stream of radius 3 dx: the sheet ends where the leaf does, at s = 40 dx.
    dx = 1e-4
    leaf = _lattice(dx, (0, -dx, -10 * dx), (40 * dx, dx, 10 * dx))
    leaf = leaf[np.abs(leaf[:, 2]) <= 10 * dx * np.sqrt(np.clip(1 - ((leaf[:, 0] - 20 * dx) / (20 * dx)) ** 2, 0, 1))]
    stream = _lattice(dx, (40 * dx, -3 * dx, -3 * dx), (80 * dx, 3 * dx, 3 * dx))
    stream = stream[np.hypot(stream[:, 1], stream[:, 2]) <= 3 * dx]
    end, w, t, s = spray.link_closure(np.vstack([leaf, stream]), _sheet_plane(), dx)
    assert abs(end - 40 * dx) <= 2 * dx, end / dx
    assert w.max() == pytest.approx(10 * dx, abs=dx) and len(s) == len(w) == len(t) == 40


def test_link_closure_of_an_open_sheet_is_nan():
    dx = 1e-4
    disk = _lattice(dx, (0, -dx, -30 * dx), (30 * dx, dx, 30 * dx))
    disk = disk[np.hypot(disk[:, 0], disk[:, 2]) <= 30 * dx]
    assert np.isnan(spray.link_closure(disk, _sheet_plane(), dx)[0])


def test_taylor_rim_is_where_the_culick_speed_equals_the_sheet_speed():
    theta, we = math.radians(30), 4.0
    assert taylor_rim(0.0, we, theta) == pytest.approx(we * 0.125 / (2 * (1 - math.cos(theta)) ** 2))
    assert taylor_rim(0.0, we, theta) == pytest.approx(13.93, abs=0.01)
    # h/R_j = hasson_peck(φ) / (r/R_j) at the rim; V_TC = V ⇔ 2σ/(ρ h) = V² ⇔ h/R_j = 2/We.
    phi = np.radians([0.0, 30.0, 60.0, 90.0, 150.0])
    h_over_r = hasson_peck(phi, theta) / taylor_rim(phi, we, theta)
    assert np.allclose(h_over_r, 2 / we)


def test_elongation_tells_rods_from_balls_and_discs():
    rod = capsule((0, 0, 0), (30, 0, 0), 3.0)  # length 36, diameter 6: a ligament
    b = ball((100, 0, 0), 6.0)
    disc = lattice((0, 100, 0), 12, lambda g: (np.hypot(g[:, 0], g[:, 2]) <= 12) & (np.abs(g[:, 1] - 100) <= 1))
    single = np.array([[200.0, 200.0, 200.0]])
    p = np.vstack([rod, b, disc, single])
    d = drops(p, np.ones(len(p)), LINK)
    by_size = {int(n): e for n, e in zip(d["n_particles"], d["elongation"])}
    assert by_size[len(rod)] >= spray.LIGAMENT_ELONGATION
    # The solid capsule's second moments: a cylinder (radius a, length c) and two hemispheres.
    a, c = 3.0, 30.0
    axial = math.pi * a**2 * c * c**2 / 12 + 2 * (
        c**2 / 4 * (2 / 3 * math.pi * a**3) + c * math.pi * a**4 / 4 + 2 * math.pi * a**5 / 15
    )
    across = math.pi * a**2 * c * a**2 / 4 + 4 * math.pi * a**5 / 15
    assert by_size[len(rod)] == pytest.approx(math.sqrt(axial / across), rel=0.03)  # 6.64
    assert by_size[len(b)] == pytest.approx(1.0, abs=0.05)
    assert by_size[len(disc)] == pytest.approx(1.0, abs=0.05)
    assert by_size[1] == 1.0


def test_velocity_by_size_splits_equal_counts_and_finds_each_class_direction():
    plane = _sheet_plane()
    d = np.concatenate([np.full(6, 1e-4), np.full(6, 5e-4)])
    u = np.vstack([np.tile([2.0, 0.0, 0.0], (6, 1)), np.tile([0.0, 0.0, 1.0], (6, 1))])
    u[0] = [0.0, 2.0, 0.0]  # one small drop leaves the plane: elevation atan2(1/6, 5/6)
    classes = spray.velocity_by_size(d, u, plane, bins=2)
    assert [c["count"] for c in classes] == [6, 6]
    small, large = classes
    assert small["diameter_max"] == 1e-4 and large["diameter_min"] == 5e-4
    assert small["speed_mean"] == pytest.approx(2.0) and large["speed_mean"] == pytest.approx(1.0)
    assert small["azimuth_deg"] == pytest.approx(0.0, abs=1e-9)
    assert small["elevation_deg"] == pytest.approx(math.degrees(math.atan2(1 / 6, 5 / 6)))
    assert large["azimuth_deg"] == pytest.approx(90.0) and large["elevation_deg"] == pytest.approx(0.0, abs=1e-9)
    assert small["abs_azimuth_mean_deg"] == pytest.approx(0.0) and large["abs_azimuth_mean_deg"] == pytest.approx(90.0)
