"""Sheet diagnostics for impinging jets, and the theory they are checked against.

Conventions (physics.md §5): the impingement point is the probe centre (the origin in the
built-in scene); azimuth φ is measured in the sheet plane from the downstream axis; the
sheet's azimuthal distribution is the normalised outward mass flux through a sphere of
radius r, ``h r / R_j² = 2π (dṁ/dφ) / ṁ_out``, counted from the crossings the engine records
(``crossings.npy``), not from kernel-interpolated fields.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._core import CROSSING_COLUMNS, POST_IMPINGEMENT
from ..kind import Kind

# CROSSING_COLUMNS: the columns of ``crossings.npy`` (one row per outward crossing of a probe
# sphere); POST_IMPINGEMENT: the particle flag bit of fluid past the impingement point. Both
# are the engine's own definitions (src/io.rs, src/particles.rs).
_C = {name: i for i, name in enumerate(CROSSING_COLUMNS)}


def hasson_peck(phi, half_angle):
    """Hasson & Peck (1964): h r / R_j² = sin³θ / (1 − cos φ cos θ)² for equal inviscid jets."""
    phi = np.asarray(phi, dtype=float)
    return np.sin(half_angle) ** 3 / (1.0 - np.cos(phi) * np.cos(half_angle)) ** 2


def taylor_rim(phi, weber, half_angle):
    """Taylor (1960)'s closed rim, r / R_j = We sin³θ / (2 (1 − cos φ cos θ)²): where the sheet's
    Taylor–Culick speed sqrt(2σ/(ρh)) equals its speed V, with Hasson & Peck's thickness h;
    We = ρ V² R_j / σ on the jet radius. A thin-sheet law: it holds where r ≫ h."""
    return 0.5 * weber * hasson_peck(phi, half_angle)


def ibrahim_przekwas_beta(half_angle: float) -> float:
    """β of Ibrahim & Przekwas (1991): cos θ = (e^β + 1)/(e^β − 1) / (1 + π²/β²), by bisection."""

    def f(b):
        return (math.exp(b) + 1) / (math.exp(b) - 1) / (1 + math.pi**2 / b**2) - math.cos(half_angle)

    lo, hi = 1e-3, 200.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(lo) * f(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def ibrahim_przekwas(phi, half_angle):
    """Ibrahim & Przekwas (1991): h r / R_j² = β/(e^β − 1) e^{β(1 − |φ|/π)}."""
    b = ibrahim_przekwas_beta(half_angle)
    phi = np.abs(np.asarray(phi, dtype=float))
    return b / (math.exp(b) - 1) * np.exp(b * (1 - phi / math.pi))


def momentum_balance_angle(m1, v1, a1, m2, v2, a2) -> float:
    """Sheet direction ψ from momentum balance (angles of the two jet axes from +x, radians)."""
    return math.atan2(m1 * v1 * math.sin(a1) - m2 * v2 * math.sin(a2), m1 * v1 * math.cos(a1) + m2 * v2 * math.cos(a2))


@dataclass
class Plane:
    """A fitted plane through ``centre`` with unit ``normal``; ``e1`` (in-plane, closest to
    +x: the downstream axis) and ``e2 = normal × e1`` span it."""

    centre: np.ndarray
    normal: np.ndarray
    e1: np.ndarray
    e2: np.ndarray

    def azimuth(self, points):
        """φ of points (relative to ``centre``) in the plane, from e1 toward e2."""
        p = np.asarray(points) - self.centre
        return np.arctan2(p @ self.e2, p @ self.e1)

    def elevation(self, points):
        """Angle of points out of the plane, seen from ``centre``."""
        p = np.asarray(points) - self.centre
        inplane = np.hypot(p @ self.e1, p @ self.e2)
        return np.arctan2(p @ self.normal, inplane)

    def normal_angle_to(self, axis) -> float:
        """Angle (degrees) between the normal and ``axis`` (sign-blind)."""
        axis = np.asarray(axis, float) / np.linalg.norm(axis)
        return math.degrees(math.acos(min(1.0, abs(float(self.normal @ axis)))))


def fit_plane(points, weights=None, centre=None) -> Plane:
    """Least-squares plane of a point set: the normal is the weighted covariance's eigenvector
    of smallest eigenvalue (about ``centre``, or the weighted centroid)."""
    pts = np.asarray(points, dtype=float)
    w = np.ones(len(pts)) if weights is None else np.asarray(weights, dtype=float)
    if len(pts) < 3:
        raise ValueError(f"fit_plane: expected at least 3 points, got {len(pts)}")
    c = np.average(pts, axis=0, weights=w) if centre is None else np.asarray(centre, float)
    d = pts - c
    cov = (d * w[:, None]).T @ d / w.sum()
    vals, vecs = np.linalg.eigh(cov)
    n = vecs[:, 0]
    # Orient the normal toward +y (then +z, +x), so directions are comparable between runs.
    for axis in (1, 2, 0):
        if abs(n[axis]) > 1e-9:
            n = n if n[axis] > 0 else -n
            break
    return plane_from_normal(c, n, fallback_e1=vecs[:, 2])


def plane_from_normal(centre, normal, fallback_e1=(0.0, 0.0, 1.0)) -> Plane:
    """The :class:`Plane` through ``centre`` with unit ``normal``: e1 the projection of +x on
    it (``fallback_e1`` when the normal is along x)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    x = np.array([1.0, 0.0, 0.0])
    e1 = x - (x @ n) * n
    if np.linalg.norm(e1) < 1e-9:
        e1 = np.asarray(fallback_e1, dtype=float)
    e1 = e1 / np.linalg.norm(e1)
    return Plane(np.asarray(centre, float), n, e1, np.cross(n, e1))


def select_crossings(crossings, radius, t_min=-np.inf, t_max=np.inf):
    c = np.asarray(crossings)
    sel = (np.isclose(c[:, _C["radius"]], radius)) & (c[:, _C["time"]] >= t_min) & (c[:, _C["time"]] <= t_max)
    return c[sel]


def azimuthal_distribution(crossings, plane: Plane, radius, t_min=-np.inf, t_max=np.inf, bins=36, by="position"):
    """Normalised azimuthal mass flux through the sphere of ``radius``: returns bin centres
    φ (radians) and h r/R_j² = 2π (dṁ/dφ)/ṁ_out in each bin (it integrates to 2π).

    ``by="position"`` takes φ of the crossing point (the issue's measure); ``by="velocity"``
    takes φ of the particle's velocity there. In a free sheet a particle keeps its velocity,
    so the second is the distribution the first tends to as r → ∞ (the far field that thin-
    sheet models such as Hasson & Peck's describe), free of the near-field offset between
    where a particle's straight path starts and the impingement point."""
    c = select_crossings(crossings, radius, t_min, t_max)
    edges = np.linspace(-np.pi, np.pi, bins + 1)
    if len(c) == 0:
        return 0.5 * (edges[1:] + edges[:-1]), np.zeros(bins)
    if by == "position":
        phi = plane.azimuth(c[:, _C["x"] : _C["z"] + 1])
    elif by == "velocity":
        v = c[:, _C["vx"] : _C["vz"] + 1]
        phi = np.arctan2(v @ plane.e2, v @ plane.e1)
    else:
        raise ValueError(f"by: expected 'position' or 'velocity', got {by!r}")
    m = c[:, _C["mass"]]
    hist, _ = np.histogram(phi, bins=edges, weights=m)
    dphi = np.diff(edges)
    return 0.5 * (edges[1:] + edges[:-1]), 2 * np.pi * hist / dphi / m.sum()


def bin_average(f, centres, samples=64):
    """Mean of f over each bin of equal width centred on ``centres``."""
    centres = np.asarray(centres, float)
    width = centres[1] - centres[0]
    offsets = (np.arange(samples) + 0.5) / samples - 0.5
    return np.mean(f(centres[:, None] + width * offsets[None, :]), axis=1)


def mass_flux(crossings, radius, t_min, t_max) -> float:
    """Outward mass flux (kg/s) through the sphere of ``radius`` over [t_min, t_max]."""
    c = select_crossings(crossings, radius, t_min, t_max)
    return float(c[:, _C["mass"]].sum() / (t_max - t_min))


def containing_angle(angles, weights, fraction=0.9) -> float:
    """Smallest a such that |angle| ≤ a holds ``fraction`` of the weight (radians)."""
    a = np.abs(np.asarray(angles, float))
    if len(a) == 0:
        return float("nan")
    order = np.argsort(a)
    cum = np.cumsum(np.asarray(weights, float)[order])
    k = np.searchsorted(cum, fraction * cum[-1])
    return float(a[order][min(k, len(a) - 1)])


def spray_angles(crossings, plane: Plane, radius, t_min=-np.inf, t_max=np.inf, fraction=0.9):
    """Spray angles (degrees) in the paper's two views, as full angles holding ``fraction`` of
    the outward mass flux through the sphere of ``radius``: ``sheet`` seen face-on (looking
    along the sheet normal, y: spread in φ) and ``edge`` seen edge-on (looking along z, the
    normal of the jets' plane: spread out of the sheet plane)."""
    c = select_crossings(crossings, radius, t_min, t_max)
    pts = c[:, _C["x"] : _C["z"] + 1]
    m = c[:, _C["mass"]]
    return {
        "sheet_view_deg": 2 * math.degrees(containing_angle(plane.azimuth(pts), m, fraction)),
        "edge_view_deg": 2 * math.degrees(containing_angle(plane.elevation(pts), m, fraction)),
    }


def sheet_speed(crossings, r_min, r_max, t_min=-np.inf, t_max=np.inf) -> float:
    """Mass-weighted mean speed of post-impingement particles crossing radii in [r_min, r_max]."""
    c = np.asarray(crossings)
    r = c[:, _C["radius"]]
    t = c[:, _C["time"]]
    sel = (r >= r_min) & (r <= r_max) & (t >= t_min) & (t <= t_max)
    v = np.linalg.norm(c[sel][:, _C["vx"] : _C["vz"] + 1], axis=1)
    m = c[sel][:, _C["mass"]]
    return float(np.sum(m * v) / np.sum(m)) if m.sum() > 0 else float("nan")


def thickness(points, masses, rho0, plane: Plane, r_edges, phi_edges, min_particles=10):
    """Sheet thickness h(r, φ) = (Σ m/ρ0) / (r Δr Δφ) in sectors of the plane; NaN where a
    sector holds fewer than ``min_particles``."""
    p = np.asarray(points) - plane.centre
    r = np.hypot(p @ plane.e1, p @ plane.e2)
    phi = plane.azimuth(points)
    m, _, _ = np.histogram2d(r, phi, bins=[r_edges, phi_edges], weights=masses)
    n, _, _ = np.histogram2d(r, phi, bins=[r_edges, phi_edges])
    rc = 0.5 * (r_edges[1:] + r_edges[:-1])
    area = rc[:, None] * np.diff(r_edges)[:, None] * np.diff(phi_edges)[None, :]
    h = m / rho0 / area
    h[n < min_particles] = np.nan
    return h


def breakup_distance(points, plane: Plane, dx, r_min, r_max, half_width=math.radians(15)) -> float:
    """First radius beyond ``r_min`` along the downstream axis (|φ| ≤ half_width) at which a
    ring of width 2 dx holds no particle: where the sheet has broken. NaN if unbroken to r_max."""
    p = np.asarray(points) - plane.centre
    r = np.hypot(p @ plane.e1, p @ plane.e2)
    phi = plane.azimuth(points)
    near = np.abs(phi) <= half_width
    edges = np.arange(r_min, r_max + 2 * dx, 2 * dx)
    counts, _ = np.histogram(r[near], bins=edges)
    empty = np.nonzero(counts == 0)[0]
    return float(edges[empty[0]]) if len(empty) else float("nan")


def load_run(out_dir, frame=None):
    """(summary dict, crossings array, last frame as a meshio.Mesh) of a run's output folder.
    Both are the full flow's for a run with symmetry planes (the engine records every crossing
    with its mirror images; the frame is unfolded by :func:`sphjet.io.read_last_frame`).
    ``frame``: the last frame already read, returned as it is instead of read again."""
    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    crossings = np.load(out_dir / "crossings.npy")
    if frame is None:
        from ..io import read_last_frame

        frame = read_last_frame(out_dir)
    return summary, crossings, frame


def analyse(out_dir, diameter=None, half_angle=math.radians(30), window=None, radii_d=(3, 4, 5, 6, 8), frame=None):
    """All sheet diagnostics of a jets run: plane, flux distribution against Hasson & Peck and
    Ibrahim & Przekwas, outward flux against inflow, sheet speed, spray angles, mass balance,
    breakup distance. ``window`` = (t_min, t_max) for the flux averages (default: the last
    40 % of the run); ``frame``: the run's last frame, when the caller has read it already."""
    summary, crossings, frame = load_run(out_dir, frame)
    nozzles = summary["nozzles"]
    d = diameter or nozzles[0]["diameter"]
    t_end = summary["time"]
    t_min, t_max = window or (0.6 * t_end, t_end)
    kind = frame.point_data["kind"].ravel()
    flags = frame.point_data["flags"].ravel()
    x = frame.points
    m = frame.point_data["mass"].ravel()
    r = np.linalg.norm(x, axis=1)
    sheet = (kind == Kind.FLUID) & (flags & POST_IMPINGEMENT > 0) & (r >= 3 * d) & (r <= 8 * d)
    result = {"window": [t_min, t_max], "diameter": d}
    if sheet.sum() < 3:
        result["error"] = "no sheet yet: fewer than 3 post-impingement particles at 3 d to 8 d"
        return result
    plane = fit_plane(x[sheet], m[sheet], centre=np.zeros(3))
    result["sheet_normal"] = plane.normal.tolist()
    result["sheet_normal_angle_to_y_deg"] = plane.normal_angle_to([0, 1, 0])
    result["sheet_direction_deg"] = math.degrees(math.atan2(-plane.normal[0], plane.normal[1])) if abs(plane.normal[1]) > 1e-12 else 90.0
    inflow = sum(n["mass_flux"] for n in nozzles)
    result["inflow_kg_s"] = inflow
    if all("direction" in n for n in nozzles):
        # The sheet direction momentum balance predicts: the summed jet momentum flux.
        p = sum(n["mass_flux"] * n["speed"] * np.asarray(n["direction"], float) for n in nozzles)
        result["momentum_direction_deg"] = math.degrees(math.atan2(p[1], p[0]))
        result["sheet_direction_error_deg"] = abs(result["sheet_direction_deg"] - result["momentum_direction_deg"])
    radii = sorted(set(crossings[:, _C["radius"]].tolist())) if len(crossings) else []
    per_radius = []
    for rad in radii:
        phi, dist = azimuthal_distribution(crossings, plane, rad, t_min, t_max, bins=36)
        # The theories averaged over each bin, as the counted distribution is.
        hp = bin_average(lambda p: hasson_peck(p, half_angle), phi)
        ip = bin_average(lambda p: ibrahim_przekwas(p, half_angle), phi)
        close = np.abs(phi) <= math.radians(30)
        _, dist_v = azimuthal_distribution(crossings, plane, rad, t_min, t_max, bins=36, by="velocity")
        entry = {
            "radius": rad,
            "radius_over_d": rad / d,
            "outflux_kg_s": mass_flux(crossings, rad, t_min, t_max),
            "outflux_over_inflow": mass_flux(crossings, rad, t_min, t_max) / inflow,
            "phi_deg": np.degrees(phi).tolist(),
            "h_r_over_Rj2": dist.tolist(),
            "hasson_peck": hp.tolist(),
            "ibrahim_przekwas": ip.tolist(),
            "max_rel_dev_hasson_peck_30deg": float(np.max(np.abs(dist[close] / hp[close] - 1))),
            # The same with φ of the crossing velocity: the far-field distribution (see
            # azimuthal_distribution); a diagnostic beside the measure, not instead of it.
            "h_r_over_Rj2_by_velocity": dist_v.tolist(),
            "max_rel_dev_hasson_peck_30deg_by_velocity": float(np.max(np.abs(dist_v[close] / hp[close] - 1))),
            "spray": spray_angles(crossings, plane, rad, t_min, t_max),
        }
        per_radius.append(entry)
    result["radii"] = per_radius
    result["sheet_speed"] = sheet_speed(crossings, 3 * d, 8 * d, t_min, t_max)
    result["sheet_speed_over_jet_speed"] = result["sheet_speed"] / nozzles[0]["speed"]
    result["mass_balance"] = summary["diagnostics"]["mass_balance"]
    result["mass_held"] = summary["diagnostics"]["mass_held"]
    fluid = kind == Kind.FLUID
    result["breakup_distance"] = breakup_distance(x[fluid & (flags & POST_IMPINGEMENT > 0)], plane, summary["dx"], 2 * d, 0.9 * np.max(r[fluid]))
    return result
