"""The drops of a spray, from particle arrays.

A drop is a connected component of the liquid particles: two particles belong to the same drop
when a chain of particles links them, each link shorter than the link length (by default
``DEFAULT_LINK_OVER_DX`` times the particle spacing Δx). :func:`components` labels the
particles, :func:`drops` sums each component (particle count, volume, volume-equivalent
diameter, volume-weighted centroid and velocity), and :func:`statistics`, :func:`histogram`,
:func:`fit_rosin_rammler` and :func:`fit_gamma` describe the drop-size distribution.

Conventions: units are SI (m, m³, m/s); the dimension is ``positions.shape[1]``, 2 or 3; a
particle's volume is its mass over its density (in the engine's initial lattice, Δx^dim). In
2-D a "volume" is an area per unit depth (m²) and its equivalent diameter is a circle's,
(4A/π)^(1/2); in 3-D it is a sphere's, (6V/π)^(1/3). Drops resolved by only a few particles
have meaningless sizes, so the statistics count only drops of at least ``min_particles``
particles (14 by default: a sphere of D = 3Δx holds π/6·3³ ≈ 14 particles). Domains are not
periodic: a drop split by a periodic boundary counts as two.
"""

from __future__ import annotations

import json
import math
import numbers
import tomllib
from pathlib import Path

import numpy as np
from scipy import optimize, stats
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree
from scipy.special import digamma

from .._core import POST_IMPINGEMENT
from ..io import read_frames
from ..kind import Kind
from .jets import Plane, bin_average, taylor_rim

__all__ = [
    "DEFAULT_LINK_OVER_DX",
    "DROP_COLUMNS",
    "LIGAMENT_ELONGATION",
    "analyse_closed_sheet",
    "analyse_run",
    "components",
    "drops",
    "fit_gamma",
    "fit_rosin_rammler",
    "frame_drops",
    "histogram",
    "link_closure",
    "sheet_edge",
    "statistics",
    "velocity_by_size",
]

# The default link length, in particle spacings Δx. Particles of one liquid body sit about Δx
# apart (weakly compressible: compressed or stretched by a few %, more in thinning ligaments
# and at free surfaces where the arrangement is disordered); on a lattice the next neighbours
# are the diagonals at √2 Δx = 1.41 Δx and √3 Δx = 1.73 Δx. 1.5 Δx links face neighbours even
# stretched by 50 % and face-diagonal ones stretched by up to 6 % (18 links per particle in a
# cubic lattice, 8 in a square one: a well-connected graph), and separates two bodies as soon
# as their nearest particles are more than 1.5 Δx apart, a gap of 0.5 Δx beyond the normal
# spacing. The SPH kernel support, 2h = 2.6 Δx at h/Δx = 1.3, would be too long: drops that have
# separated but still sit within one kernel support of each other (a gap up to 1.6 Δx) would
# count as one. A larger link merges near-contact drops and dense clusters (fewer, larger
# drops) and makes the pair search slower (pairs grow as link^dim); a smaller one, near or
# below 1.1 Δx, breaks stretched ligaments and disordered surfaces into spurious small drops.
DEFAULT_LINK_OVER_DX = 1.5

# A drop is a ligament when its elongation (see :func:`drops`) is at least this: a rod at least
# 2.6 diameters long.
LIGAMENT_ELONGATION = 3.0


# --------------------------------------------------------------------------------- checks


def _finite_array(name, value, ndim):
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: cannot be read as an array of numbers") from None
    if a.ndim != ndim:
        raise ValueError(f"{name}: has {a.ndim} dimensions, shape {a.shape}; expected {ndim}")
    bad = int(np.count_nonzero(~np.isfinite(a)))
    if bad:
        raise ValueError(f"{name}: {bad} non-finite values; expected finite numbers")
    return a


def _positions(positions):
    p = _finite_array("positions", positions, 2)
    if p.shape[1] not in (2, 3):
        raise ValueError(f"positions: shape {p.shape}; expected (N, 2) or (N, 3)")
    return p


def _positive(name, value, n=None, per="drop"):
    a = _finite_array(name, value, 1)
    if n is not None and len(a) != n:
        raise ValueError(f"{name}: length {len(a)}; expected {n}, one per {per}")
    bad = int(np.count_nonzero(a <= 0))
    if bad:
        raise ValueError(f"{name}: {bad} non-positive values; expected positive numbers")
    return a


def _link(link):
    if isinstance(link, bool) or not isinstance(link, numbers.Real) or not math.isfinite(link) or link <= 0:
        raise ValueError(f"link: {link!r}; expected a positive finite length (e.g. DEFAULT_LINK_OVER_DX * dx)")
    return float(link)


def _diameter(volume, dim):
    volume = np.asarray(volume, dtype=float)
    if dim == 3:
        return np.cbrt(6.0 * volume / np.pi)
    return np.sqrt(4.0 * volume / np.pi)


# ------------------------------------------------------------------------------ components


def _components(p, link):
    """Labels (largest first), particle counts per label, first particle index per label."""
    n = len(p)
    if n == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    tree = cKDTree(p, balanced_tree=False, compact_nodes=False)
    # query_pairs keeps distance <= r; the largest double below link makes it distance < link.
    pairs = tree.query_pairs(np.nextafter(link, 0.0), output_type="ndarray")
    graph = csr_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, raw = connected_components(graph, directed=False)
    _, first, counts = np.unique(raw, return_index=True, return_counts=True)
    order = np.lexsort((first, -counts))  # most particles first, then lowest first index
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[raw], counts[order], first[order]


def components(positions, link):
    """Connected components of particles, two particles linked when closer than ``link``.

    Parameters
    ----------
    positions : (N, dim) array, dim 2 or 3, m.
    link : float, m; typically ``DEFAULT_LINK_OVER_DX * dx``.

    Returns
    -------
    labels : (N,) int array. Label 0 is the component with the most particles (ties: the
        one holding the lowest particle index), then 1, 2, ...
    """
    p = _positions(positions)
    return _components(p, _link(link))[0]


def _elongation(d, v, labels, volume):
    """sqrt(λ1/λ2) of each component's volume-weighted gyration tensor (λ1 ≥ λ2 its two largest
    eigenvalues; ``d`` the particles' offsets from their component's centroid): 1 for a ball
    or a flat disc, 2 L / (√3 D) for a rod of length L and diameter D (3 at L = 2.6 D); 1 for a
    component of one particle."""
    m, dim = len(volume), d.shape[1]
    g = np.empty((m, dim, dim))
    for a in range(dim):
        for b in range(a, dim):
            g[:, a, b] = g[:, b, a] = np.bincount(labels, weights=v * d[:, a] * d[:, b], minlength=m) / volume
    lam = np.linalg.eigvalsh(g)  # ascending
    top, second = lam[:, -1], lam[:, -2]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(second > 1e-12 * np.maximum(top, 1e-300), np.sqrt(top / second), np.where(top > 0, np.inf, 1.0))


def drops(positions, volumes, link, velocities=None):
    """The drops (connected components) of a set of liquid particles, largest volume first.

    Parameters
    ----------
    positions : (N, dim) array, dim 2 or 3, m.
    volumes : (N,) array of particle volumes, m³ (m² per unit depth in 2-D), positive.
    link : float, m; two particles are linked when closer than this.
    velocities : (N, dim) array, m/s, optional.

    Returns
    -------
    dict of arrays, one entry per drop (every component, single particles included), ordered
    by volume, largest first (ties: lower ``label`` first):
    ``n_particles`` (int), ``volume`` (sum of particle volumes), ``diameter``
    (volume-equivalent: (6V/π)^(1/3) in 3-D, (4A/π)^(1/2) in 2-D), ``centroid`` ((n, dim),
    volume-weighted), ``velocity`` ((n, dim), volume-weighted mean; only when
    ``velocities`` is given), ``elongation`` (sqrt(λ1/λ2) of the volume-weighted gyration
    tensor: 1 for a ball or a disc, about 2 L/(√3 D) for a rod of length L and diameter D; a
    ligament is a drop of elongation ≥ ``LIGAMENT_ELONGATION``) and ``label`` (the drop's
    label in :func:`components`).
    """
    p = _positions(positions)
    n, dim = p.shape
    v = _positive("volumes", volumes, n, per="particle")
    link = _link(link)
    u = None
    if velocities is not None:
        u = _finite_array("velocities", velocities, 2)
        if u.shape != p.shape:
            raise ValueError(f"velocities: shape {u.shape}; expected {p.shape}, the shape of positions")

    labels, counts, first = _components(p, link)
    m = len(counts)
    volume = np.bincount(labels, weights=v, minlength=m).astype(float)  # float when N = 0 too

    def weighted_mean(x):
        # Relative to each component's first particle: exact for a uniform field, and no
        # cancellation when coordinates are large compared with the drop.
        ref = x[first]
        dx = x - ref[labels]
        return (
            ref
            + np.stack([np.bincount(labels, weights=v * dx[:, k], minlength=m) for k in range(dim)], 1)
            / (volume[:, None])
        )

    centroid = weighted_mean(p)
    order = np.argsort(-volume, kind="stable")
    out = {
        "n_particles": counts[order],
        "volume": volume[order],
        "diameter": _diameter(volume[order], dim),
        "centroid": centroid[order],
        "elongation": _elongation(p - centroid[labels], v, labels, volume)[order],
    }
    if u is not None:
        out["velocity"] = weighted_mean(u)[order]
    out["label"] = order.astype(np.intp)
    return out


# --------------------------------------------------------------------------- sheet edge


def _xz_plane(centre):
    """The sheet plane of two equal jets in the x-y plane aimed along +x: normal +y, e1 = +x,
    e2 = +z, through ``centre``."""
    return Plane(np.asarray(centre, float), np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))


def _in_plane(points, plane):
    """(s, w, t): the coordinates of points along the plane's e1 and e2 and its normal."""
    p = _positions(points) - np.asarray(plane.centre, dtype=float)
    return p @ plane.e1, p @ plane.e2, p @ plane.normal


def sheet_edge(points, plane, phi_edges):
    """The edge r(φ) of a sheet: in each azimuth bin of the sheet plane (``phi_edges``,
    radians, from ``plane.e1`` toward ``plane.e2``), the largest in-plane distance from
    ``plane.centre`` of the given particles (the outer side of the rim); NaN where a bin is
    empty. ``plane`` is a :class:`sphjet.analysis.jets.Plane`."""
    s, w, _ = _in_plane(points, plane)
    edges = np.asarray(phi_edges, dtype=float)
    r = np.hypot(s, w)
    k = np.digitize(np.arctan2(w, s), edges) - 1
    out = np.full(len(edges) - 1, np.nan)
    inside = (k >= 0) & (k < len(out))
    np.fmax.at(out, k[inside], r[inside])
    return out


def link_closure(points, plane, dx):
    """Where a closed sheet ends: the distance along ``plane.e1`` at which its two rims meet.

    The particles are cut into slabs 2 dx thick across e1 (s ≥ 0). In each slab the sheet's
    half-width w (largest |coordinate along e2|) and half-thickness t (largest |coordinate
    along the normal|) are taken. The sheet starts at the first slab where w > 1.2 t (a
    cross-section wider in the plane than across it, by more than a slab's noise) and ends at
    the first slab after it where w ≤ t: there the cross-section is no longer a sheet in this
    plane (a merged stream, or the next link of a fluid chain, which lies across it). Returns
    (s_end, w(s), t(s), slab centres), s_end NaN when there is no sheet or it never narrows so
    (an open rim, or a sheet that leaves the particles given)."""
    s, w, t = _in_plane(points, plane)
    keep = s >= 0
    s, w, t = s[keep], np.abs(w[keep]), np.abs(t[keep])
    if len(s) == 0:
        return math.nan, np.zeros(0), np.zeros(0), np.zeros(0)
    width = 2.0 * dx
    k = (s // width).astype(np.intp)
    n = int(k.max()) + 1
    half_w = np.full(n, np.nan)
    half_t = np.full(n, np.nan)
    np.fmax.at(half_w, k, w)
    np.fmax.at(half_t, k, t)
    centres = (np.arange(n) + 0.5) * width
    wide = np.flatnonzero(half_w > 1.2 * half_t)
    if len(wide) == 0:
        return math.nan, half_w, half_t, centres
    start = int(wide[0])
    past = np.flatnonzero(half_w[start:] <= half_t[start:])
    end = float(centres[start + past[0]]) if len(past) else math.nan
    return end, half_w, half_t, centres


# ------------------------------------------------------------------------------ statistics


def _drop_volumes(d, volumes):
    """Drop volumes as given, or spheres' πD³/6 (3-D drops) when None."""
    if volumes is None:
        return np.pi / 6.0 * d**3
    return _positive("volumes", volumes, len(d))


def _volume_cdf(d, v, midpoint=False):
    """Sorted diameters and the cumulative volume fraction at each (see statistics)."""
    o = np.argsort(d, kind="stable")
    d, v = d[o], v[o]
    c = np.cumsum(v)
    total = c[-1]
    if midpoint:
        c = c - 0.5 * v
    return d, c / total


def statistics(diameters, volumes=None, n_particles=None, min_particles=14):
    """Drop-size statistics over the resolved drops (``n_particles >= min_particles``).

    Parameters
    ----------
    diameters : (n,) array of drop diameters, m, positive (e.g. ``drops(...)["diameter"]``).
    volumes : (n,) array of drop volumes, optional; by default πD³/6 (3-D drops). In 2-D pass
        the drops' areas.
    n_particles : (n,) int array, optional; None counts every drop as resolved.
    min_particles : int, the fewest particles of a resolved drop (14 ≈ D = 3Δx in 3-D).

    Returns
    -------
    dict: ``count`` and ``count_unresolved`` (numbers of drops), ``D10`` (arithmetic mean
    diameter), ``D32`` (Sauter mean, ΣD³/ΣD²), ``Dv10``, ``Dv50``, ``Dv90``, ``span``
    ((Dv90 − Dv10)/Dv50) and ``resolved_min_diameter``; the diameters are NaN when no drop is
    resolved.

    Notes
    -----
    Dv_p is the diameter below which the fraction p of the resolved volume lies. Sort the
    resolved drops by diameter, D_1 ≤ … ≤ D_n, and let C_i = (V_1 + … + V_i)/ΣV be the
    volume fraction in drops up to and including drop i (so C_n = 1); Dv_p linearly
    interpolates D against C at p (``np.interp(p, C, D)``), and is D_1 when p ≤ C_1.
    """
    d = _positive("diameters", diameters)
    v = _drop_volumes(d, volumes)
    if isinstance(min_particles, bool) or not isinstance(min_particles, numbers.Integral) or min_particles < 0:
        raise ValueError(f"min_particles: {min_particles!r}; expected a non-negative integer")
    if n_particles is None:
        resolved = np.ones(len(d), dtype=bool)
    else:
        k = _finite_array("n_particles", n_particles, 1)
        if len(k) != len(d):
            raise ValueError(f"n_particles: length {len(k)}; expected {len(d)}, one per drop")
        if np.any(k < 1) or np.any(k != np.round(k)):
            raise ValueError("n_particles: expected positive integers")
        resolved = k >= min_particles
    d, v = d[resolved], v[resolved]
    out = {"count": len(d), "count_unresolved": int(np.count_nonzero(~resolved))}
    nan = float("nan")
    if len(d) == 0:
        out.update(D10=nan, D32=nan, Dv10=nan, Dv50=nan, Dv90=nan, span=nan, resolved_min_diameter=nan)
        return out
    ds, c = _volume_cdf(d, v)
    dv10, dv50, dv90 = (float(x) for x in np.interp([0.1, 0.5, 0.9], c, ds))
    out.update(
        D10=float(np.mean(d)),
        D32=float(np.sum(d**3) / np.sum(d**2)),
        Dv10=dv10,
        Dv50=dv50,
        Dv90=dv90,
        span=(dv90 - dv10) / dv50,
        resolved_min_diameter=float(ds[0]),
    )
    return out


def histogram(diameters, volumes=None, bins=20):
    """Number and volume histograms of drop diameters.

    Parameters
    ----------
    diameters : (n,) array, m, positive.
    volumes : (n,) array, optional; by default πD³/6 (3-D drops). In 2-D pass the areas.
    bins : int, sequence of edges or a string, as for ``np.histogram``.

    Returns
    -------
    edges : (nbins + 1,) array; counts : (nbins,) int array, drops per bin;
    volume_fraction : (nbins,) array, each bin's share of the total volume of all the drops
    (so it sums to less than 1 when given edges leave drops out).
    """
    d = _positive("diameters", diameters)
    v = _drop_volumes(d, volumes)
    try:
        counts, edges = np.histogram(d, bins=bins)
    except (TypeError, ValueError) as e:
        raise ValueError(f"bins: {e}; expected a positive int, increasing edges or a numpy bin rule") from None
    vol, _ = np.histogram(d, bins=edges, weights=v)
    total = np.sum(v)
    return edges, counts, vol / total if total > 0 else vol


# ------------------------------------------------------------------------------------ fits


def fit_rosin_rammler(diameters, volumes):
    """Fit the Rosin–Rammler volume distribution Q(D) = 1 − exp(−(D/X)^q).

    Least squares on the volume-cumulative distribution: minimises Σ_i (Q(D_i) − C_i)² over
    the drops sorted by diameter, with midpoint plotting positions
    C_i = (V_1 + … + V_(i−1) + V_i/2)/ΣV (unbiased for many drops; all in (0, 1)), started from
    the straight-line fit of ln(−ln(1 − C)) against ln D.

    Parameters
    ----------
    diameters : (n,) array, m, positive; at least two distinct values.
    volumes : (n,) array of drop volumes (any positive weights), same length.

    Returns
    -------
    X : float, the characteristic diameter (Q(X) = 1 − 1/e ≈ 0.632), m.
    q : float, the spread exponent (larger is narrower).
    """
    d = _positive("diameters", diameters)
    v = _positive("volumes", volumes, len(d))
    if len(np.unique(d)) < 2:
        raise ValueError("diameters: fewer than two distinct values; expected a spread of sizes to fit")
    ds, c = _volume_cdf(d, v, midpoint=True)
    lnd = np.log(ds)
    y = np.log(-np.log1p(-c))
    q0, b = np.polyfit(lnd, y, 1)
    if not (np.isfinite(q0) and q0 > 0):
        q0, b = 1.0, -np.log(np.median(ds))
    lnx0 = -b / q0

    def residual(theta):
        lnx, lnq = theta
        with np.errstate(over="ignore"):  # trial steps far out: z = inf gives Q = 1, fine
            z = np.exp(np.exp(lnq) * (lnd - lnx))
        return -np.expm1(-z) - c

    fit = optimize.least_squares(residual, [lnx0, math.log(q0)], method="lm", xtol=1e-12, ftol=1e-12)
    lnx, lnq = fit.x
    return float(math.exp(lnx)), float(math.exp(lnq))


def fit_gamma(diameters, weights=None):
    """Fit a gamma distribution to the drop-number diameters, by maximum likelihood.

    The location is fixed at 0: pdf(D) = D^(a−1) e^(−D/s) / (Γ(a) s^a).

    Parameters
    ----------
    diameters : (n,) array, m, positive; at least two distinct values.
    weights : (n,) array of positive weights (e.g. multiplicities), optional. Unweighted is
        ``scipy.stats.gamma.fit(diameters, floc=0)``; weighted maximises Σ w log pdf, which
        for integer weights equals the fit to the diameters repeated w times.

    Returns
    -------
    shape : float, a; scale : float, s, m (mean a·s).
    """
    d = _positive("diameters", diameters)
    if len(np.unique(d)) < 2:
        raise ValueError("diameters: fewer than two distinct values; expected a spread of sizes to fit")
    if weights is None:
        shape, _, scale = stats.gamma.fit(d, floc=0)
        return float(shape), float(scale)
    w = _positive("weights", weights, len(d))
    w = w / np.sum(w)
    mean = float(np.sum(w * d))
    s = math.log(mean) - float(np.sum(w * np.log(d)))  # > 0 for distinct diameters (Jensen)
    if not s > 0:
        raise ValueError("diameters: too close to equal for a gamma fit; expected a spread of sizes")
    # The ML shape solves ln a − ψ(a) = s; 1/(2a) < ln a − ψ(a) < 1/a brackets it in (1/2s, 1/s).
    shape = optimize.brentq(lambda a: math.log(a) - digamma(a) - s, 0.49 / s, 1.01 / s, rtol=1e-13)
    return float(shape), mean / shape


#: Columns of drops.npy: one row per drop per output frame (post-impingement liquid only);
#: ``intact`` is 1 for the intact sheet, the drop that holds the particle nearest the
#: impingement point.
DROP_COLUMNS = ("time", "n_particles", "volume", "diameter", "x", "y", "z", "vx", "vy", "vz", "intact", "elongation")


def post_impingement(frame):
    """The mask of a frame's fluid particles past the impingement (flag ``POST_IMPINGEMENT``)."""
    pd_ = frame.point_data
    return (pd_["kind"].ravel() == Kind.FLUID) & ((pd_["flags"].ravel() & POST_IMPINGEMENT) > 0)


def _sheet_of(x, labels, centre):
    """(mask of the component holding the particle nearest ``centre``, each particle's
    distance from it, that component's label)."""
    r = np.linalg.norm(x - np.asarray(centre, dtype=float), axis=1)
    sheet_label = labels[np.argmin(r)]
    return labels == sheet_label, r, sheet_label


def intact_sheet(frame, link, centre):
    """The positions of a frame's intact sheet: the linked post-impingement particles that
    hold the one nearest ``centre`` (as :func:`analyse_run` takes it); none without such
    particles."""
    keep = post_impingement(frame)
    if not keep.any():
        return np.zeros((0, 3))
    x = np.asarray(frame.points, dtype=float)[keep]
    on_sheet, _, _ = _sheet_of(x, components(x, link), centre)
    return x[on_sheet]


def _frame_drops(frame, link, centre):
    """:func:`frame_drops`, and the intact sheet's particle positions as a fourth item."""
    pd_ = frame.point_data
    keep = post_impingement(frame)
    if not keep.any():
        return None, None, math.nan, None
    x = np.asarray(frame.points, dtype=float)[keep]
    vol = pd_["mass"].ravel()[keep] / pd_["density"].ravel()[keep]
    v = np.asarray(pd_["velocity"], dtype=float).reshape(len(keep), -1)[keep]
    labels = components(x, link)
    d = drops(x, vol, link, velocities=v)
    on_sheet, r, sheet_label = _sheet_of(x, labels, centre)
    intact = int(np.flatnonzero(d["label"] == sheet_label)[0])
    return d, intact, float(r[on_sheet].max()), x[on_sheet]


def frame_drops(frame, link, centre):
    """The drops of one output frame (a ``meshio.Mesh`` of a run): its post-impingement fluid
    particles, volumes m/ρ. Returns (drops dict, index of the intact sheet, breakup length: the
    largest distance from ``centre`` of an intact-sheet particle), or (None, None, nan) when the
    frame holds no post-impingement liquid."""
    return _frame_drops(frame, link, centre)[:3]


def analyse_run(out_dir, link_over_dx=DEFAULT_LINK_OVER_DX, min_particles=14, window=None, plane=None, frames=None):
    """The spray of a jets run's output folder, over its frames: (summary dict, drops.npy rows).

    The summary holds the link length, the window (default: the last 40 % of the run, as the
    jets diagnostics), the breakup length of the intact sheet (mean, spread, per frame), the
    intact sheet's edge r(φ) in ``plane`` (a :class:`sphjet.analysis.jets.Plane`; default the
    x-z plane through the probe centre, e1 = +x: the built-in jets' sheet) in 10° bins, mean
    and spread over the window, the ligaments (resolved drops of elongation ≥
    ``LIGAMENT_ELONGATION``) per frame, and the size statistics of the other drops pooled over
    the window's frames (:func:`statistics`), with Rosin–Rammler and gamma fits and the drops'
    speed and direction by size class (:func:`velocity_by_size`) when at least 10 drops are
    resolved. The drop sizes are in units the resolution sets: a drop of a few Δx is
    resolution, not physics (``resolved_min_diameter`` and ``dx`` are given to compare).
    ``frames``: the run's (time, mesh) pairs when the caller has read them (default: read
    from ``out_dir`` by :func:`sphjet.io.read_frames`)."""
    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    scene = tomllib.loads((out_dir / "scene.toml").read_text())
    dx = float(summary["dx"])
    link = link_over_dx * dx
    centre = scene["probes"]["centre"]
    if plane is None:
        plane = _xz_plane(centre)
    phi_edges = np.radians(np.arange(-180.0, 180.1, 10.0))
    t_end = float(summary["time"])
    t_min, t_max = window or (0.6 * t_end, t_end)
    rows, breakup, edges, ligaments = [], [], [], []
    pooled = {"diameter": [], "volume": [], "n_particles": [], "velocity": []}
    for t, frame in read_frames(out_dir) if frames is None else frames:
        d, intact, length, sheet = _frame_drops(frame, link, centre)
        if d is None:
            continue
        n = len(d["volume"])
        flag = np.zeros(n)
        flag[intact] = 1.0
        rows.append(
            np.column_stack(
                [np.full(n, t), d["n_particles"], d["volume"], d["diameter"], d["centroid"], d["velocity"], flag, d["elongation"]]
            )
        )
        if t_min <= t <= t_max * (1 + 1e-12):
            breakup.append((t, length))
            edges.append(sheet_edge(sheet, plane, phi_edges))
            others = np.arange(n) != intact
            ligaments.append(int(np.count_nonzero(others & (d["n_particles"] >= min_particles) & (d["elongation"] >= LIGAMENT_ELONGATION))))
            for k, parts in pooled.items():
                parts.append(d[k][others])
    table = np.vstack(rows) if rows else np.zeros((0, len(DROP_COLUMNS)))
    result = {
        "link": link,
        "link_over_dx": link_over_dx,
        "dx": dx,
        "min_particles": min_particles,
        "window": [t_min, t_max],
        "frames_in_window": len(breakup),
        "columns": list(DROP_COLUMNS),
    }
    if breakup:
        lengths = np.array([b[1] for b in breakup])
        result["breakup_length"] = {
            "mean": float(lengths.mean()),
            "std": float(lengths.std()),
            "per_frame": [[float(t), float(b)] for t, b in breakup],
        }
        r = np.array(edges)
        seen = np.isfinite(r).any(axis=0)
        with np.errstate(invalid="ignore"):
            mean = np.where(seen, np.nanmean(np.where(seen, r, 0.0), axis=0), np.nan)
            std = np.where(seen, np.nanstd(np.where(seen, r, 0.0), axis=0), np.nan)
        result["edge"] = {
            "plane_normal": np.asarray(plane.normal, float).tolist(),
            "phi_deg": np.degrees(0.5 * (phi_edges[1:] + phi_edges[:-1])).tolist(),
            "radius_mean": [None if not math.isfinite(x) else float(x) for x in mean],
            "radius_std": [None if not math.isfinite(x) else float(x) for x in std],
        }
        result["ligaments"] = {"elongation_at_least": LIGAMENT_ELONGATION, "per_frame": float(np.mean(ligaments))}
        diam, vol, cnt, vel = (np.concatenate(pooled[k]) for k in ("diameter", "volume", "n_particles", "velocity"))
        stats_ = statistics(diam, vol, cnt, min_particles=min_particles) if len(diam) else statistics(np.zeros(0))
        # NaN (no resolved drop) as null, as summary.json writes non-finite values.
        result["drops"] = {
            k: (None if isinstance(v, float) and math.isnan(v) else v if isinstance(v, float) else int(v))
            for k, v in stats_.items()
        }
        result["drops"]["per_frame"] = float(len(diam)) / len(breakup)
        resolved = cnt >= min_particles
        if resolved.sum() >= 10 and np.ptp(diam[resolved]) > 0:
            x_rr, q_rr = fit_rosin_rammler(diam[resolved], vol[resolved])
            result["drops"]["rosin_rammler"] = {"X": float(x_rr), "q": float(q_rr)}
            shape, scale = fit_gamma(diam[resolved])
            result["drops"]["gamma"] = {"shape": shape, "scale": scale}
            result["drops"]["by_size"] = velocity_by_size(diam[resolved], vel[resolved], plane)
    return result, table


def velocity_by_size(diameters, velocities, plane, bins=5):
    """Drop speed and direction against size: the drops split into ``bins`` classes of equal
    count by diameter; per class the diameter range, the count, the mean speed and the mean
    direction of the velocity, as its azimuth in ``plane`` (from e1 toward e2) and its
    elevation out of it (degrees; means of unit vectors' components, so opposite directions
    cancel), and the mean |azimuth| of the drops' velocities (the spread)."""
    d = np.asarray(diameters, dtype=float)
    u = np.asarray(velocities, dtype=float)
    order = np.argsort(d, kind="stable")
    out = []
    for part in np.array_split(order, min(bins, len(d))):
        speed = np.linalg.norm(u[part], axis=1)
        unit = u[part] / np.where(speed > 0, speed, 1.0)[:, None]
        m = unit.mean(axis=0)
        a1, a2, an = float(m @ plane.e1), float(m @ plane.e2), float(m @ plane.normal)
        out.append(
            {
                "diameter_min": float(d[part].min()),
                "diameter_max": float(d[part].max()),
                "count": int(len(part)),
                "speed_mean": float(speed.mean()),
                "azimuth_deg": math.degrees(math.atan2(a2, a1)),
                "elevation_deg": math.degrees(math.atan2(an, math.hypot(a1, a2))),
                # The spread: the mean |azimuth| of the drops' own velocities.
                "abs_azimuth_mean_deg": float(np.degrees(np.abs(np.arctan2(u[part] @ plane.e2, u[part] @ plane.e1))).mean()),
            }
        )
    return out


def analyse_closed_sheet(out_dir, window=None, phi_step_deg=10.0, half_angle=None, frames=None):
    """A closed-rim sheet of a run of two equal jets (``closed-rim-jets``) against Taylor's rim.

    In each frame of the window (default: the last 40 % of the run), the intact sheet (as in
    :func:`frame_drops`) is cut where its rims meet (:func:`link_closure`, in the plane normal
    to the jets' plane and through their bisector: normal +y, e1 = +x, e2 = +z), and the edge
    of the part upstream of that point is taken in φ bins (:func:`sheet_edge`). Returns the
    closure distance per frame (NaN where the sheet did not close) and its mean and spread over
    the closed frames, the sheet's widest in-plane extent upstream of that point (the first
    link's width, 2 max w) over the closed frames, and the mean edge per bin of the closed
    frames, all over the jet radius and beside :func:`sphjet.analysis.jets.taylor_rim`
    (averaged over each bin). ``half_angle``
    (radians) defaults to half the angle between the first two nozzles' directions;
    ``frames`` are the run's (time, mesh) pairs, as for :func:`analyse_run`.
    """
    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    scene = tomllib.loads((out_dir / "scene.toml").read_text())
    dx = float(summary["dx"])
    r_j = 0.5 * float(summary["nozzles"][0]["diameter"])
    weber = float(scene["weber"])
    if half_angle is None:
        a, b = (np.asarray(n["direction"], float) for n in summary["nozzles"][:2])
        half_angle = 0.5 * math.acos(float(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0)))
    centre = np.asarray(scene["probes"]["centre"], dtype=float)
    plane = _xz_plane(centre)
    t_end = float(summary["time"])
    t_min, t_max = window or (0.6 * t_end, t_end)
    edges = np.radians(np.arange(-90.0, 90.0 + 0.5 * phi_step_deg, phi_step_deg))
    link = DEFAULT_LINK_OVER_DX * dx
    closures, outlines, widths = [], [], []
    for t, frame in read_frames(out_dir) if frames is None else frames:
        if not t_min <= t <= t_max * (1 + 1e-12):
            continue
        sheet = _frame_drops(frame, link, centre)[3]
        if sheet is None:
            continue
        end, half_w, _, slabs = link_closure(sheet, plane, dx)
        closures.append((float(t), end))
        if math.isfinite(end):  # an open or broken sheet has no closed outline to compare
            outlines.append(sheet_edge(sheet[(sheet - centre) @ plane.e1 <= end], plane, edges))
            widths.append(2.0 * float(np.nanmax(half_w[slabs <= end])))
    phi = 0.5 * (edges[1:] + edges[:-1])
    ends = np.array([c[1] for c in closures])
    finite = ends[np.isfinite(ends)]
    widths = np.array(widths)
    edge = np.nanmean(np.array(outlines), axis=0) if outlines else np.full(len(phi), np.nan)
    taylor = bin_average(lambda p: taylor_rim(p, weber, half_angle), phi)
    return {
        "weber": weber,
        "half_angle_deg": math.degrees(half_angle),
        "dx": dx,
        "jet_radius": r_j,
        "jet_radius_over_dx": r_j / dx,
        "window": [t_min, t_max],
        "frames": len(closures),
        "closure_per_frame": closures,
        "closure_over_Rj": {"mean": float(finite.mean() / r_j) if len(finite) else None,
                            "std": float(finite.std() / r_j) if len(finite) else None,
                            "frames_closed": int(len(finite))},
        "link_width_over_Rj": {"mean": float(widths.mean() / r_j) if len(widths) else None,
                               "std": float(widths.std() / r_j) if len(widths) else None},
        "taylor_closure_over_Rj": float(taylor_rim(0.0, weber, half_angle)),
        "phi_deg": np.degrees(phi).tolist(),
        "edge_over_Rj": [None if not math.isfinite(v) else float(v) for v in edge / r_j],
        "taylor_over_Rj": taylor.tolist(),
    }
